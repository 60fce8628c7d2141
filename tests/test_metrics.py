"""The metrics of Sec. IV.D on synthetic trials whose answers are known in closed form."""

from __future__ import annotations

import math
from dataclasses import fields, replace

import numpy as np
import pytest

from spacebot.analysis.metrics import (
    TrialMetrics,
    base_attitude_oscillation,
    comparison_table,
    damping_ratio_log_decrement,
    estimator_delay,
    paper_claims,
    trial_metrics,
)
from spacebot.errors import SpacebotError
from spacebot.sim.meta import TrialMeta
from spacebot.sim.trajectory import QuinticProfile
from spacebot.sim.trial import Trial
from tests.conftest import synthetic_meta, synthetic_trial_log

DT = 0.002
N = 5001  # 10 s at 2 ms
F_MODE = 0.8
T_F = 3.0
L_F = 0.3


def damped(t: np.ndarray, zeta: float, f_hz: float = F_MODE) -> np.ndarray:
    """x = e^{−ζωt} sin(ω_d t): zero at t = 0, unit initial slope scale."""
    w = 2 * math.pi * f_hz
    return np.exp(-zeta * w * t) * np.sin(w * math.sqrt(1 - zeta**2) * t)


def synthetic_trial(
    *,
    position_amplitude_m: float,
    tip_amplitude_m: float,
    tip_zeta: float,
    yaw_amplitude_rad: float,
    arm_rate_after_radps: float,
    estimator_lag_samples: int = 5,
    n: int = N,
    meta: TrialMeta | None = None,
) -> Trial:
    """A trial with every field filled: x_e = x_e^d + a decaying oscillation, a damped tip, a drifting
    and vibrating base, an arm that moves during the motion (and after t_f at the given rate)."""
    t = np.arange(n) * DT
    profile = QuinticProfile(distance_m=0.2, duration_s=T_F)
    start = np.array([0.3, 0.1, 0.0])
    x_des = profile.position(t, start)
    xdot_des = profile.velocity(t)
    w = 2 * math.pi * F_MODE
    err = position_amplitude_m * np.exp(-0.1 * t) * np.sin(w * t)
    derr = position_amplitude_m * np.exp(-0.1 * t) * (w * np.cos(w * t) - 0.1 * np.sin(w * t))
    x_e = x_des + np.column_stack([err, 0.5 * err, np.zeros(n)])
    xdot_e = xdot_des + np.column_stack([derr, 0.5 * derr, np.zeros(n)])

    tip = tip_amplitude_m * damped(t, tip_zeta)
    phi_f = (tip / L_F)[:, None]
    phidot_f = np.gradient(phi_f[:, 0], DT)[:, None]
    lag = estimator_lag_samples
    phidot_f_est = np.concatenate([np.zeros(lag), phidot_f[: n - lag, 0]])[:, None]

    yaw = 0.002 * t + yaw_amplitude_rad * damped(t, tip_zeta)
    base_attitude = np.column_stack([np.zeros(n), np.zeros(n), yaw])

    moving = np.clip(t / T_F, 0, 1)
    phi_m = np.radians([90.0, -45.0, -45.0]) + np.outer(moving, [0.3, -0.5, 0.2])
    phidot_m = np.outer((t < T_F) / T_F, [0.3, -0.5, 0.2])
    after = t >= T_F
    phidot_m[after, 2] = arm_rate_after_radps * math.sqrt(2) * np.sin(w * t[after])
    phi_m[:, 2] += np.cumsum(phidot_m[:, 2] * after) * DT
    return synthetic_trial_log(
        t,
        x_e=x_e,
        x_e_des=x_des,
        xdot_e=xdot_e,
        xdot_e_des=xdot_des,
        phi_m=phi_m,
        phidot_m=phidot_m,
        phi_f=phi_f,
        phidot_f=phidot_f,
        phi_f_est=phi_f.copy(),
        phidot_f_est=phidot_f_est,
        tau_ft=0.556 * phi_f,
        tip_deflection=tip[:, None],
        base_attitude=base_attitude,
        qdot_m_cmd=phidot_m.copy(),
        meta=synthetic_meta(T_F, F_MODE) if meta is None else meta,
    )


def rigid_trial() -> Trial:
    """Experiment (i): larger end-point errors, a lightly damped appendage, the arm stops at t_f."""
    return synthetic_trial(
        position_amplitude_m=5e-3, tip_amplitude_m=0.02, tip_zeta=0.005, yaw_amplitude_rad=0.01, arm_rate_after_radps=0
    )


def simultaneous_trial() -> Trial:
    """Experiment (ii): smaller errors, a well damped appendage, the arm keeps moving after t_f."""
    return synthetic_trial(
        position_amplitude_m=5e-4, tip_amplitude_m=0.02, tip_zeta=0.1, yaw_amplitude_rad=0.01, arm_rate_after_radps=0.02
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


def test_paper_claims_hold_and_flip_when_swapped() -> None:
    rigid, simultaneous = trial_metrics(rigid_trial()), trial_metrics(simultaneous_trial())
    claims = paper_claims(rigid, simultaneous)
    assert claims and all(claims.values()), claims
    swapped = paper_claims(simultaneous, rigid)
    assert set(swapped) == set(claims)
    assert not any(swapped.values()), swapped


def test_as_dict_and_table_list_every_metric_with_ratios() -> None:
    rigid, simultaneous = trial_metrics(rigid_trial()), trial_metrics(simultaneous_trial())
    d = rigid.as_dict()
    assert list(d) == [f.name for f in fields(TrialMetrics)]
    assert all(isinstance(v, float) for v in d.values())
    table = comparison_table(rigid, simultaneous)
    lines = table.splitlines()
    assert "(i) rigid" in lines[0] and "(ii) simultaneous" in lines[0] and "(ii)/(i)" in lines[0]
    assert len(lines) == 2 + len(d)
    assert len({len(line) for line in lines}) == 1  # aligned
    for name, line in zip(d, lines[2:], strict=True):
        stem = name.rsplit("_", 1)[0]
        assert line.startswith(stem), (stem, line)
        a, b = getattr(rigid, name), getattr(simultaneous, name)
        ratio = b / a if a != 0 else (math.inf if b > 0 else math.nan)
        assert line.split()[-1] == ("n/a" if math.isnan(ratio) else f"{ratio:.4g}")
    row = next(line for line in lines if line.startswith("position_max_error_during"))
    assert "[mm]" in row and f"{rigid.position_max_error_during_m * 1e3:.4g}" in row
    assert "[deg]" in next(line for line in lines if line.startswith("base_attitude_oscillation"))
    assert "[mm/s]" in next(line for line in lines if line.startswith("velocity_rms_error_during"))


def test_momentum_drift_is_the_largest_departure() -> None:
    base = simultaneous_trial()
    momentum = np.zeros_like(base.momentum)
    momentum[:, 0] = 1.0 + 1e-7 * np.sin(base.t)  # linear: drifts by at most 1e-7
    momentum[:, 5] = -2.0 + 3e-8 * base.t / base.t[-1]  # angular: drifts by 3e-8 at the end
    m = trial_metrics(replace(base, momentum=momentum))
    assert m.momentum_drift_linear_kgmps == pytest.approx(1e-7, rel=1e-3)
    assert m.momentum_drift_angular_kgm2ps == pytest.approx(3e-8, rel=1e-6)
