"""The metrics of Sec. IV.D on synthetic trials whose answers are known in closed form."""

from __future__ import annotations

import math
from dataclasses import fields, replace

import numpy as np
import pytest

from spacebot.analysis.claims import (
    ARM_MOVING_RADPS,
    CLAIM_RATIO_MARGIN,
    claim_results,
    format_claim,
    paper_claims,
    rest_trial_config,
)
from spacebot.analysis.formatting import comparison_table, metrics_table
from spacebot.analysis.identification import damping_ratio_log_decrement, estimator_delay
from spacebot.analysis.metrics import (
    TrialMetrics,
    base_attitude_oscillation,
    ended_before_t_f,
    joint_travel,
    mechanical_work,
    trial_metrics,
)
from spacebot.errors import SpacebotError
from spacebot.sim.meta import TrialMeta
from spacebot.sim.trial import Trial
from tests.conftest import (
    DT,
    F_MODE,
    T_F,
    N,
    damped,
    rigid_trial,
    simultaneous_trial,
    synthetic_meta,
    synthetic_trial,
)


@pytest.mark.parametrize("zeta", [0.01, 0.05, 0.2])
def test_log_decrement_recovers_damping_ratio(zeta: float) -> None:
    t = np.arange(N) * DT
    w = 2 * math.pi * F_MODE
    x = np.exp(-zeta * w * t) * np.cos(w * math.sqrt(1 - zeta**2) * t)
    assert damping_ratio_log_decrement(t, x) == pytest.approx(zeta, rel=0.01)


def test_log_decrement_tolerates_a_little_noise() -> None:
    rng = np.random.default_rng(3)
    t = np.arange(N) * DT
    x = damped(t, 0.03) + 1e-4 * rng.standard_normal(N)
    assert damping_ratio_log_decrement(t, x) == pytest.approx(0.03, rel=0.05)


def test_log_decrement_raises_on_overdamped_signal() -> None:
    t = np.arange(N) * DT
    w = 2 * math.pi * F_MODE
    x = (1 + w * t) * np.exp(-w * t)  # critically damped: no oscillation
    with pytest.raises(SpacebotError, match="overdamped"):
        damping_ratio_log_decrement(t, x)
    s1, s2 = -1.5 * w + w * math.sqrt(1.25), -1.5 * w - w * math.sqrt(1.25)  # ζ = 1.5
    with pytest.raises(SpacebotError, match="peak"):
        damping_ratio_log_decrement(t, np.exp(s1 * t) - 0.5 * np.exp(s2 * t))


def test_residual_tip_rms_of_a_sinusoid() -> None:
    base = rigid_trial()
    t = base.t
    amplitude = 0.012
    tip = amplitude * np.sin(2 * math.pi * 1.0 * t)[:, None]
    m = trial_metrics(replace(base, tip_deflection=tip))
    assert m.residual_tip_rms_m == pytest.approx(amplitude / math.sqrt(2), rel=0.01)
    assert m.residual_tip_peak_m == pytest.approx(amplitude, rel=1e-3)


def test_base_attitude_oscillation_removes_drift_keeps_vibration() -> None:
    t = np.arange(N) * DT
    ramp = 0.05 + 0.01 * t
    assert base_attitude_oscillation(t, ramp, mode_frequency_hz=F_MODE) == pytest.approx(0.0, abs=1e-12)
    amplitude = 0.004
    vibrating = ramp + amplitude * np.sin(2 * math.pi * F_MODE * t + 0.3)
    got = base_attitude_oscillation(t, vibrating, mode_frequency_hz=F_MODE)
    assert got == pytest.approx(amplitude / math.sqrt(2), rel=0.01)
    # the drift alone would dominate a plain RMS about the mean
    assert np.std(vibrating[t >= 7]) > 2 * got


def test_base_attitude_oscillation_unwraps_yaw() -> None:
    t = np.arange(N) * DT
    yaw = np.angle(np.exp(1j * (3.0 + 0.2 * t)))  # wraps through ±π
    assert base_attitude_oscillation(t, yaw, mode_frequency_hz=F_MODE) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("k", [0, 1, 7, 60])
def test_estimator_delay_recovers_a_shift(k: int) -> None:
    rng = np.random.default_rng(k)
    t = np.arange(3000) * DT
    true = damped(t, 0.02) + 0.3 * damped(t, 0.05, f_hz=3.1)
    est = np.concatenate([np.full(k, true[0]), true[: len(t) - k]]) + 0.05 * rng.standard_normal(len(t))
    assert estimator_delay(t, true, est) == pytest.approx(k * DT, abs=1e-12)


def test_trial_metrics_estimator_fields() -> None:
    base = rigid_trial()
    m = trial_metrics(base)
    assert m.estimator_delay_s == pytest.approx(5 * DT)
    biased = replace(base, phidot_f_est=base.phidot_f + 0.01)
    m = trial_metrics(biased)
    assert m.estimator_rms_error_radps == pytest.approx(0.01, rel=1e-9)
    assert m.estimator_delay_s == 0.0


def test_velocity_and_position_metrics_equal_hand_computed_values() -> None:
    base = rigid_trial()
    t = base.t
    during, after = t < T_F, t >= T_F
    xdot_e = base.xdot_e_des.copy()
    xdot_e[during] += [0.01, 0.0, 5.0]  # z is not controlled and must be ignored
    xdot_e[after] += [0.0, -0.02, 5.0]
    goal = base.x_e_des[-1]
    x_e = base.x_e_des + np.array([0.003, 0.004, 1.0])
    a = 2e-3
    x_e[after] = goal + np.column_stack(
        [a * np.cos(2 * math.pi * t[after]), np.zeros(after.sum()), np.ones(after.sum())]
    )
    phidot_m = np.zeros((N, 3))
    phidot_m[after] = [0.003, 0.004, 0.0]
    m = trial_metrics(replace(base, xdot_e=xdot_e, x_e=x_e, phidot_m=phidot_m))
    assert m.velocity_rms_error_during_mps == pytest.approx(0.01, rel=1e-12)
    assert m.velocity_rms_error_after_mps == pytest.approx(0.02, rel=1e-12)
    assert m.position_max_error_during_m == pytest.approx(0.005, rel=1e-12)
    assert m.position_oscillation_after_m == pytest.approx(a / math.sqrt(2), rel=1e-3)
    assert m.goal_max_distance_after_m == pytest.approx(a, rel=1e-12)
    assert m.final_goal_error_m == pytest.approx(a, rel=1e-9)
    assert m.arm_rate_rms_after_radps == pytest.approx(0.005, rel=1e-12)
    assert m.duration_s == pytest.approx(10.0)


def test_t_f_and_mode_frequency_come_from_meta_with_fallbacks() -> None:
    base = rigid_trial()
    from_meta = trial_metrics(base)
    assert trial_metrics(replace(base, meta=TrialMeta())) == from_meta  # the fallbacks are the paper's 3 s, 0.8 Hz
    moved = trial_metrics(replace(base, meta=synthetic_meta(5.0, None)))
    assert moved == trial_metrics(base, t_f=5.0)
    assert moved.velocity_rms_error_after_mps != from_meta.velocity_rms_error_after_mps
    other = trial_metrics(base, mode_frequency_hz=2.0)
    assert other.base_attitude_oscillation_rad != from_meta.base_attitude_oscillation_rad


def test_interrupted_trial_gives_nan_after_t_f() -> None:
    short = synthetic_trial(
        position_amplitude_m=1e-3, tip_amplitude_m=0.01, tip_zeta=0.01, yaw_amplitude_rad=0.0,
        arm_rate_after_radps=0.0, n=1000,
    )  # fmt: skip
    m = trial_metrics(short)
    assert math.isnan(m.velocity_rms_error_after_mps)
    assert math.isnan(m.goal_max_distance_after_m)
    assert math.isfinite(m.velocity_rms_error_during_mps)
    assert not any(paper_claims(m, m).values())


def rest_trial() -> Trial:
    """The rest trial of (ii): the same end-point errors and appendage, an arm still after t_f."""
    return synthetic_trial(
        position_amplitude_m=5e-4, tip_amplitude_m=0.02, tip_zeta=0.1, yaw_amplitude_rad=0.01, arm_rate_after_radps=0
    )


def test_every_claim_is_na_when_a_trial_ends_before_t_f() -> None:
    """A trial shorter than t_f: its tip and base figures exist (a last window, a period), but no claim
    about the whole motion can be judged on it, whichever of (i), (ii) or the rest trial it is."""
    full = {
        name: trial_metrics(make()) for name, make in (("r", rigid_trial), ("s", simultaneous_trial), ("0", rest_trial))
    }
    short = trial_metrics(
        synthetic_trial(
            position_amplitude_m=5e-4, tip_amplitude_m=0.02, tip_zeta=0.1, yaw_amplitude_rad=0.01,
            arm_rate_after_radps=0.02, n=1000,
        )
    )  # fmt: skip
    assert ended_before_t_f(short) and not ended_before_t_f(full["s"])
    assert math.isfinite(short.residual_tip_rms_m) and math.isfinite(short.base_attitude_oscillation_rad)
    assert all(paper_claims(full["r"], full["s"], full["0"]).values())
    for args in ((short, full["s"], full["0"]), (full["r"], short, full["0"]), (full["r"], full["s"], short)):
        results = claim_results(*args)
        assert [c.holds for c in results] == [None] * len(results), results
        assert all("before t_f" in c.figure for c in results)
        assert all(format_claim(c).startswith("  [n/a] ") for c in results)


def _metrics_with(**values: float) -> TrialMetrics:
    return TrialMetrics(**{**dict.fromkeys(TrialMetrics.__dataclass_fields__, 1.0), **values})


@pytest.mark.parametrize(("ratio", "holds"), [(0.75, True), (0.8, True), (0.85, False), (1.0, False)])
def test_a_smaller_claim_needs_the_margin(ratio: float, holds: bool) -> None:
    """(ii)/(i) = 0.85 is not "smaller": the claims ask for 20 % (CLAIM_RATIO_MARGIN), not a tie in noise."""
    names = ("velocity_rms_error_during_mps", "velocity_rms_error_after_mps", "position_max_error_during_m",
             "position_oscillation_after_m")  # fmt: skip
    rigid = _metrics_with(**dict.fromkeys(names, 2e-3))
    simultaneous = _metrics_with(**dict.fromkeys(names, ratio * 2e-3))
    claims = {c.name: c for c in claim_results(rigid, simultaneous)}
    smaller = [name for name in claims if name.endswith("_smaller")]
    assert len(smaller) == 4 and CLAIM_RATIO_MARGIN == 0.8
    for name in smaller:
        assert claims[name].holds is holds
        assert claims[name].figure == f"(ii)/(i) = {ratio:.3g} ≤ 0.8"


@pytest.mark.parametrize(("ratio", "holds"), [(0.45, True), (0.55, False)])
def test_a_halved_claim_needs_half(ratio: float, holds: bool) -> None:
    rigid = _metrics_with(residual_tip_rms_m=0.01, base_attitude_oscillation_rad=0.01)
    simultaneous = _metrics_with(residual_tip_rms_m=ratio * 0.01, base_attitude_oscillation_rad=ratio * 0.01)
    claims = paper_claims(rigid, simultaneous)
    assert claims["tip_vibration_halved"] is holds and claims["base_attitude_oscillation_halved"] is holds


@pytest.mark.parametrize(
    ("arm_radps", "rest_radps", "holds"),
    [
        (0.02, 0.0, True),  # the arm moves, the rest trial's does not
        (0.02, 0.012, True),  # noise moves the rest arm, (ii)'s moves more than 1 / 0.8 times as fast
        (0.02, 0.018, False),  # (ii)'s arm moves hardly more than on noise alone
        (0.5 * ARM_MOVING_RADPS, 0.0, False),  # below the bar of "moving" at all
    ],
)
def test_the_arm_keeps_moving_against_the_rest_trial(arm_radps: float, rest_radps: float, holds: bool) -> None:
    rigid = _metrics_with(arm_rate_rms_after_radps=0.0)
    claims = paper_claims(
        rigid, _metrics_with(arm_rate_rms_after_radps=arm_radps), _metrics_with(arm_rate_rms_after_radps=rest_radps)
    )
    assert claims["arm_keeps_moving_after_t_f"] is holds
    # without a rest trial it cannot be judged: n/a, not passed on noise
    assert paper_claims(rigid, _metrics_with(arm_rate_rms_after_radps=arm_radps))["arm_keeps_moving_after_t_f"] is None


def test_the_rest_trial_is_ii_with_the_end_point_at_rest() -> None:
    from spacebot.sim.config import robot_config, with_overrides

    config = with_overrides(robot_config("paper"), {"controller.kind": "rigid", "sensors.seed": 7})
    rest = rest_trial_config(config)
    assert rest.trajectory.distance_m == 0.0 and rest.controller.kind == "simultaneous"
    assert with_overrides(rest, {"trajectory.distance_m": 0.2, "controller.kind": "rigid"}) == config


def test_holds_the_goal_shows_i_beside_ii() -> None:
    claim = next(
        c
        for c in claim_results(
            _metrics_with(goal_max_distance_after_m=2.2e-3), _metrics_with(goal_max_distance_after_m=4e-4)
        )
        if c.name == "end_point_holds_goal_after_t_f"
    )
    assert claim.holds is True and claim.figure == "(ii) 0.4 mm < 1 mm; (i) 2.2 mm"


def test_paper_claims_hold_and_flip_when_swapped() -> None:
    rigid, simultaneous = trial_metrics(rigid_trial()), trial_metrics(simultaneous_trial())
    rest = trial_metrics(rest_trial())
    claims = paper_claims(rigid, simultaneous, rest)
    assert claims and all(claims.values()), claims
    swapped = paper_claims(simultaneous, rigid, rest)
    assert set(swapped) == set(claims)
    assert not any(swapped.values()), swapped


def test_as_dict_lists_every_metric_as_a_float() -> None:
    d = trial_metrics(rigid_trial()).as_dict()
    assert list(d) == [f.name for f in fields(TrialMetrics)]
    assert all(isinstance(v, float) for v in d.values())


def _rows(table: str) -> dict[str, list[str]]:
    """A table's rows by their label (``residual_tip_rms [mm]``), the cells after it."""
    rows = {}
    for line in table.splitlines()[2:]:
        label, _, rest = line.partition("]")
        rows[label + "]"] = rest.split()
    return rows


def test_the_comparison_table_shows_mm_degrees_and_ratios_where_they_mean_something() -> None:
    """Known values: 3 and 1.5 mm of residual tip vibration (ratio 0.5), 0.01 rad of base attitude (0.573°), and the
    metrics whose ratio means nothing (the arm after t_f, the estimator, the momentum round-off) without one."""
    rigid = _metrics_with(residual_tip_rms_m=3e-3, base_attitude_oscillation_rad=0.01, arm_rate_rms_after_radps=1e-5)
    simultaneous = _metrics_with(
        residual_tip_rms_m=1.5e-3, base_attitude_oscillation_rad=0.01, arm_rate_rms_after_radps=0.2
    )
    table = comparison_table(rigid, simultaneous)
    assert table.splitlines()[0].split() == ["metric", "(i)", "rigid", "(ii)", "simultaneous", "(ii)/(i)"]
    rows = _rows(table)
    assert rows["residual_tip_rms [mm]"] == ["3", "1.5", "0.5"]
    assert rows["base_attitude_oscillation [deg]"] == ["0.573", "0.573", "1"]
    assert rows["arm_rate_rms_after [rad/s]"] == ["1e-05", "0.2"]  # no ratio of (ii)'s motion to (i)'s noise
    for name in ("estimator_delay [ms]", "momentum_drift_linear [kg m/s]", "joint_travel_after [deg]"):
        assert len(rows[name]) == 2, name
    assert not any(label.startswith("duration") for label in rows)  # each trial's own line says how long it ran
    assert len(rows) == len(fields(TrialMetrics)) - 1


def test_momentum_drift_is_the_largest_departure() -> None:
    base = simultaneous_trial()
    momentum = np.zeros_like(base.momentum)
    momentum[:, 0] = 1.0 + 1e-7 * np.sin(base.t)  # linear: drifts by at most 1e-7
    momentum[:, 5] = -2.0 + 3e-8 * base.t / base.t[-1]  # angular: drifts by 3e-8 at the end
    m = trial_metrics(replace(base, momentum=momentum))
    assert m.momentum_drift_linear_kgmps == pytest.approx(1e-7, rel=1e-3)
    assert m.momentum_drift_angular_kgm2ps == pytest.approx(3e-8, rel=1e-6)


def test_tip_during_the_move_reads_0_to_t_f_plus_half_a_second() -> None:
    """A 2 Hz sinusoid over the move (7 whole periods in 0 … t_f + 0.5 = 3.5 s): RMS A/√2, peak A; ten times
    larger after the window, which must not count."""
    base = rigid_trial()
    t = base.t
    amplitude = 0.004
    tip = np.where(t <= T_F + 0.5, amplitude, 10 * amplitude) * np.sin(2 * math.pi * 2.0 * t)
    m = trial_metrics(replace(base, tip_deflection=tip[:, None]))
    assert m.tip_rms_during_move_m == pytest.approx(amplitude / math.sqrt(2), rel=1e-3)
    assert m.tip_peak_during_move_m == pytest.approx(amplitude, rel=1e-4)
    assert m.residual_tip_peak_m == pytest.approx(10 * amplitude, rel=1e-4)  # the last 3 s see the large part
    # several panels: the norm over them, as for the residual figures
    two = trial_metrics(replace(base, tip_deflection=np.column_stack([0.6 * tip, 0.8 * tip])))
    assert two.tip_rms_during_move_m == pytest.approx(m.tip_rms_during_move_m, rel=1e-12)


def test_joint_travel_of_a_ramp_and_of_a_sinusoid() -> None:
    t = np.arange(N) * DT  # 10 s
    ramp = np.tile([0.3, -0.5, 0.2], (N, 1))  # φ_m = φ_0 + r t: each joint travels |r| × 10 s
    assert joint_travel(t, ramp) == pytest.approx(10.0, rel=1e-12)
    w = 2 * math.pi * 0.5  # φ = A sin(ω t): 4 A of travel per period, 5 periods
    assert joint_travel(t, 0.1 * w * np.cos(w * t)) == pytest.approx(5 * 4 * 0.1, rel=1e-5)
    m = trial_metrics(replace(rigid_trial(), phidot_m=ramp))
    assert m.joint_travel_rad == pytest.approx(10.0, rel=1e-12)
    assert m.joint_rate_peak_radps == 0.5  # the largest |φ̇_m,j| over joints and time
    assert m.joint_travel_after_rad == pytest.approx(7.0, rel=1e-12)  # from t_f = 3 s on: |r| × 7 s


def test_mechanical_work_of_a_constant_power_and_of_a_spring() -> None:
    """∫ Σ |τ φ̇| dt: a joint at a constant rate against a constant torque does τ φ̇ T; a joint swinging on a
    spring, τ = −k φ, puts in and takes back k A² ω |sin cos| each instant: 2 k A² per period, whichever way."""
    t = np.arange(N) * DT  # 10 s
    rate, torque = np.tile([0.2, 0.0, -0.1], (N, 1)), np.tile([1.5, 3.0, 2.0], (N, 1))
    assert mechanical_work(t, rate, torque) == pytest.approx((0.3 + 0.2) * 10.0, rel=1e-12)
    w, A, k = 2 * math.pi * 0.5, 0.1, 4.0
    phi = A * np.sin(w * t)
    assert mechanical_work(t, A * w * np.cos(w * t), -k * phi) == pytest.approx(5 * 2 * k * A**2, rel=1e-4)
    m = trial_metrics(replace(rigid_trial(), phidot_m=rate, tau_m=torque))
    assert m.mechanical_work_j == pytest.approx(5.0, rel=1e-12)


def test_goal_distance_over_the_last_2_s() -> None:
    base = rigid_trial()
    t = base.t
    goal = base.x_e_des[-1]
    x_e = base.x_e_des.copy()
    after = t >= T_F
    decay = 1e-3 * np.exp(-(t[after] - T_F))
    x_e[after] = goal + np.column_stack([decay, np.zeros(after.sum()), np.full(after.sum(), 0.5)])  # z not controlled
    m = trial_metrics(replace(base, x_e=x_e))
    assert m.goal_max_distance_last_2s_m == pytest.approx(1e-3 * math.exp(-(t[-1] - 2.0 - T_F)), rel=1e-9)
    assert m.goal_max_distance_after_m == pytest.approx(1e-3, rel=1e-12)


def test_the_metrics_table_has_a_column_per_trial_and_ratios_to_the_reference() -> None:
    metrics = {
        "(i) rigid": _metrics_with(tip_rms_during_move_m=4e-3),
        "(ii) simultaneous": _metrics_with(tip_rms_during_move_m=2e-3),
        "suppression": _metrics_with(tip_rms_during_move_m=1e-3),
    }
    table = metrics_table(metrics, "(i) rigid")
    header = table.splitlines()[0].split()
    assert header == ["metric", "(i)", "rigid", "(ii)", "simultaneous", "suppression", "(ii)/(i)", "suppression/(i)"]
    assert _rows(table)["tip_rms_during_move [mm]"] == ["4", "2", "1", "0.5", "0.25"]
    # without the reference there is no ratio
    assert metrics_table({"suppression": metrics["suppression"]}).splitlines()[0].split() == ["metric", "suppression"]
    with pytest.raises(SpacebotError, match="at least one trial"):
        metrics_table({})


def test_the_law_is_named_beside_the_plant() -> None:
    """The line `compare`, `trial`, Fig. 9 and metrics.json carry names the law with what decides it."""
    from spacebot.analysis.formatting import law_description
    from spacebot.sim.config import robot_config, with_overrides

    experiment = robot_config("paper")
    assert law_description(experiment) == (
        "eq. (18), authority null space (k_a = 4, gated), eq. (17) on the previous command, D_c = 5, D_q = 1, "
        "φ̇_f from eq. (19) at 2 Hz"
    )
    paper = with_overrides(
        experiment,
        {
            "controller.null_space": "paper",
            "controller.rate_reference": "measured",
            "controller.position_gain_per_s": 2,
        },
    )
    assert law_description(paper) == (
        "eq. (18), the paper's null space, eq. (17) on the measured rate, D_c = 5, D_q = 1, φ̇_f from eq. (19) at "
        "2 Hz, end-point position feedback K_p = 2 /s"
    )
    assert law_description(with_overrides(experiment, {"controller.kind": "rigid"})) == "eq. (25) on the rigid model"


def test_the_names_that_moved_out_of_metrics_are_still_importable_from_it() -> None:
    """Scripts and notebooks of earlier releases import the claims, the identification and the formatting from
    ``spacebot.analysis.metrics``: each name is the one of its new module."""
    from spacebot.analysis import claims, formatting, identification, metrics

    assert metrics.paper_claims is claims.paper_claims and metrics.rest_trial_config is claims.rest_trial_config
    assert metrics.damping_ratio_log_decrement is identification.damping_ratio_log_decrement
    assert metrics.experiment_description is formatting.experiment_description
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = metrics.nope  # type: ignore[attr-defined]
