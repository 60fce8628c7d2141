"""The metrics of a trial: the figures of Sec. IV.D (Fig. 9) that the paper's claims are judged on.

Conventions: times are the trial's clock (the trajectory starts at t = 0 and ends at t_f, eq. 22);
end-point errors are norms over the controlled position rows (``meta.task_rows`` below 3): x and y
in the paper's experiment (Sec. IV.C), x, y, z for the 3-D servicers; the base attitude is the yaw for
a planar task, roll-pitch-yaw otherwise; the tip deflection is the norm over every appendage (or
panel) column; an empty selection (e.g. a trial interrupted before t_f) gives NaN rather than an error.

A NaN metric is *undefined*, not a number: :meth:`TrialMetrics.as_json_dict` writes it as ``null``, the tables of
:mod:`spacebot.analysis.formatting` as "n/a", :func:`undefined_metric_reasons` says why, and a claim of
:mod:`spacebot.analysis.claims` that reads one is ``None`` (neither held nor failed).
"""

from __future__ import annotations

import importlib
import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from spacebot.analysis._arrays import as_2d, max_norm, rms_norm
from spacebot.analysis.identification import estimator_delay
from spacebot.errors import SpacebotError
from spacebot.sim.trial import Trial

DEFAULT_T_F_S = 3.0
"""t_f of the paper (Sec. IV.C), used when the trial's meta does not say."""
DEFAULT_MODE_FREQUENCY_HZ = 0.8
"""The appendage mode of the paper's robot, used when the trial's meta does not say."""
ESTIMATOR_SETTLE_S = 0.1
"""The estimator's start-up transient, left out of its error metrics."""
ESTIMATOR_MAX_DELAY_S = 0.2
"""The largest estimator lag searched by the cross-correlation."""
MOVE_MARGIN_S = 0.5
"""The move's window runs past t_f by this much (0 ≤ t ≤ t_f + 0.5 s): the deflection the move leaves as it stops."""
LAST_HOLD_S = 2.0
"""Length of the final window of :attr:`TrialMetrics.goal_max_distance_last_2s_m` [s]."""


@dataclass(frozen=True)
class TrialMetrics:
    """Figures of one trial that carry the claims of Sec. IV.D (units in the names).

    Attributes:
        velocity_rms_error_during_mps: RMS over t < t_f of |ẋ_e − ẋ_e^d| (x, y; x, y, z in 3-D), Fig. 9(c).
        velocity_rms_error_after_mps: the same over t ≥ t_f.
        position_max_error_during_m: max over t ≤ t_f of |x_e − x_e^d| (x, y), Fig. 9(e).
        position_oscillation_after_m: RMS over t ≥ t_f of x_e minus its mean there (x, y).
        goal_max_distance_after_m: max over t ≥ t_f of |x_e − goal|, goal = x_e^d at the end.
        final_goal_error_m: |x_e − goal| at the last sample.
        arm_rate_rms_after_radps: RMS over t ≥ t_f of the norm of φ̇_m, Fig. 9(a).
        residual_tip_rms_m: RMS of the tip deflection (the norm over all panels) over the last window, Fig. 9(b).
        residual_tip_peak_m: max |tip deflection| over the last window.
        base_attitude_oscillation_rad: RMS over the last window of the base yaw (roll, pitch, yaw in 3-D:
            the norm) minus its centred moving average one appendage period long (which removes the
            drift), Fig. 9(f).
        estimator_rms_error_radps: RMS of φ̇_f_est − φ̇_f (eq. 19) after the first 0.1 s, Fig. 9(d), in the
            controller's model's coordinates (:attr:`~spacebot.sim.trial.Trial.phidot_f_model`: on the beam
            plant the chain's root spring moment's rate over K_f).
        estimator_delay_s: lag in [0, 0.2] s maximising the correlation of φ̇_f_est with φ̇_f.
        duration_s: length of the record, t[-1] − t[0].
        momentum_drift_linear_kgmps: max over the record of |p − p(0)|, the total linear momentum
            (zero gravity, no external force: conserved; a check of the integrator).
        momentum_drift_angular_kgm2ps: the same for the angular momentum about the centre of mass.
        tip_rms_during_move_m: RMS of the tip deflection (the norm over all panels) over the move,
            0 ≤ t ≤ t_f + 0.5 s: what the move excites while it lasts.
        tip_peak_during_move_m: max of the tip deflection over the same window.
        joint_travel_rad: the arm's joint travel, ∫ Σ_j |φ̇_m,j| dt over the whole record (trapezoidal
            rule): the sum over the arm joints of each joint's path length.
        joint_travel_after_rad: the same from t_f on: what the arm travels once the end point holds.
        mechanical_work_j: ∫ Σ_j |τ_m,j φ̇_m,j| dt over the whole record: the work the servos did.
        joint_rate_peak_radps: max over the record and the arm joints of |φ̇_m,j| (what a rate limit sees).
        goal_max_distance_last_2s_m: max over the last 2 s of the record of |x_e − goal|.
    """

    velocity_rms_error_during_mps: float
    velocity_rms_error_after_mps: float
    position_max_error_during_m: float
    position_oscillation_after_m: float
    goal_max_distance_after_m: float
    final_goal_error_m: float
    arm_rate_rms_after_radps: float
    residual_tip_rms_m: float
    residual_tip_peak_m: float
    base_attitude_oscillation_rad: float
    estimator_rms_error_radps: float
    estimator_delay_s: float
    duration_s: float
    momentum_drift_linear_kgmps: float
    momentum_drift_angular_kgm2ps: float
    tip_rms_during_move_m: float
    tip_peak_during_move_m: float
    joint_travel_rad: float
    joint_travel_after_rad: float
    mechanical_work_j: float
    joint_rate_peak_radps: float
    goal_max_distance_last_2s_m: float

    def as_dict(self) -> dict[str, float]:
        """The metrics as a plain ``{name: value}`` dict (e.g. for JSON)."""
        return {k: float(v) for k, v in asdict(self).items()}

    def as_json_dict(self) -> dict[str, float | None]:
        """The metrics for strict JSON (``json.dumps(..., allow_nan=False)``): a non-finite one is ``None``."""
        return {k: (v if math.isfinite(v) else None) for k, v in self.as_dict().items()}

    def undefined(self) -> tuple[str, ...]:
        """Names of the metrics that are undefined (NaN) for this trial, in field order."""
        return tuple(k for k, v in self.as_dict().items() if math.isnan(v))


def trial_t_f(trial: Trial) -> float:
    """t_f of the trial: ``meta.config.trajectory.duration_s``, else 3 s (Sec. IV.C)."""
    config = trial.meta.config
    return DEFAULT_T_F_S if config is None else config.trajectory.duration_s


def trial_position_rows(trial: Trial) -> list[int]:
    """The controlled position rows of the end point: ``meta.task_rows`` below 3, else x and y."""
    return [r for r in trial.meta.task_rows if r < 3] or [0, 1]


def trial_attitude_axes(trial: Trial) -> list[int]:
    """Base attitude columns measured: yaw (2) for a planar x-y task, roll, pitch, yaw otherwise."""
    return [2] if set(trial_position_rows(trial)) <= {0, 1} else [0, 1, 2]


def trial_mode_frequency_hz(trial: Trial) -> float:
    """The appendage mode frequency: ``meta.mode_frequency_hz``, else (not recorded or not finite) 0.8 Hz."""
    f_hz = trial.meta.mode_frequency_hz
    return f_hz if f_hz is not None and math.isfinite(f_hz) else DEFAULT_MODE_FREQUENCY_HZ


def joint_travel(t: np.ndarray, rates: np.ndarray) -> float:
    """∫ Σ_j |rate_j| dt by the trapezoidal rule: the summed path length of the joints [rad]; NaN if empty."""
    t = np.asarray(t, dtype=float)
    rates = as_2d(rates)
    if len(t) < 2:
        return math.nan
    speed = np.sum(np.abs(rates), axis=1)
    return float(np.sum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t)))


def mechanical_work(t: np.ndarray, rates: np.ndarray, torques: np.ndarray) -> float:
    """∫ Σ_j |τ_j φ̇_j| dt by the trapezoidal rule: the work the arm's servos did, whichever way it flowed [J];
    NaN if empty."""
    t = np.asarray(t, dtype=float)
    if len(t) < 2:
        return math.nan
    power = np.sum(np.abs(as_2d(rates) * as_2d(torques)), axis=1)
    return float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))


def _centred_moving_average_residual(signal: np.ndarray, n: int) -> tuple[np.ndarray, int]:
    """signal − its centred moving average over n (odd) samples, where the window fits.

    Returns the residual for samples h .. N−1−h (h = n // 2) and h.
    """
    h = n // 2
    if len(signal) < n:
        return np.empty(0), h
    c = np.concatenate(([0.0], np.cumsum(signal)))
    ma = (c[n:] - c[:-n]) / n  # ma[j] is centred on sample j + h
    return signal[h : len(signal) - h] - ma, h


def base_attitude_oscillation(
    t: np.ndarray, yaw: np.ndarray, *, mode_frequency_hz: float, window_s: float = 3.0
) -> float:
    """RMS of the yaw minus its centred moving average one appendage period long (Fig. 9f).

    A moving average over exactly one period cancels the mode and follows a linear drift (the air
    bearing's, Sec. IV.D), so the residual is the attitude vibration. It is evaluated over the last
    ``window_s`` of the samples where the centred window fits (they end half a period before the
    record). NaN if the record is shorter than one period.
    """
    t = np.asarray(t, dtype=float)
    yaw = np.unwrap(np.asarray(yaw, dtype=float))
    if len(t) < 2 or mode_frequency_hz <= 0:
        return math.nan
    dt = float(t[1] - t[0])
    n = 2 * round(0.5 / (mode_frequency_hz * dt)) + 1
    residual, h = _centred_moving_average_residual(yaw, n)
    if residual.size == 0:
        return math.nan
    t_res = t[h : len(t) - h]
    keep = t_res >= t_res[-1] - window_s - 1e-9
    return rms_norm(residual[keep])


def trial_metrics(
    trial: Trial,
    *,
    t_f: float | None = None,
    mode_frequency_hz: float | None = None,
    window_s: float = 3.0,
) -> TrialMetrics:
    """The :class:`TrialMetrics` of a :class:`spacebot.sim.trial.Trial` (Sec. IV.D, Fig. 9).

    Args:
        trial: the trial log.
        t_f: end of the end-point motion (eq. 22) [s]; default: the trial's meta, else 3 s.
        mode_frequency_hz: the appendage mode, for the drift removal of the base attitude;
            default: ``meta.mode_frequency_hz``, else 0.8 Hz.
        window_s: length of the final window of the residual-vibration metrics [s].
    """
    t_f = trial_t_f(trial) if t_f is None else float(t_f)
    f_mode = trial_mode_frequency_hz(trial) if mode_frequency_hz is None else float(mode_frequency_hz)
    t = np.asarray(trial.t, dtype=float)
    if t.ndim != 1 or len(t) < 2:
        raise SpacebotError(f"a trial needs at least 2 samples to be measured, got t of shape {t.shape}")
    if window_s <= 0:
        raise SpacebotError(f"window_s must be > 0, got {window_s}")

    during, during_incl, after = t < t_f, t <= t_f, t >= t_f
    last = t >= t[-1] - window_s - 1e-9
    move = (t >= 0.0) & (t <= t_f + MOVE_MARGIN_S + 1e-9)
    last_hold = t >= t[-1] - LAST_HOLD_S - 1e-9
    settled = t >= t[0] + ESTIMATOR_SETTLE_S

    rows = trial_position_rows(trial)
    x_e = np.asarray(trial.x_e, dtype=float)[:, rows]
    x_des = np.asarray(trial.x_e_des, dtype=float)[:, rows]
    v_err = np.asarray(trial.xdot_e, dtype=float)[:, rows] - np.asarray(trial.xdot_e_des, dtype=float)[:, rows]
    attitude = np.asarray(trial.base_attitude, dtype=float)
    attitude_osc = [
        base_attitude_oscillation(t, attitude[:, axis], mode_frequency_hz=f_mode, window_s=window_s)
        for axis in trial_attitude_axes(trial)
    ]
    goal = x_des[-1]
    x_after = x_e[after]
    oscillation = rms_norm(x_after - x_after.mean(axis=0)) if len(x_after) else math.nan

    phidot_f = as_2d(trial.phidot_f_model)  # in the model's coordinates, as the estimate is
    phidot_f_est = as_2d(trial.phidot_f_est_model)
    momentum = np.asarray(trial.momentum, dtype=float)
    drift = np.abs(momentum - momentum[0]).max(axis=0)
    tip = as_2d(trial.tip_deflection)
    phidot_m = as_2d(trial.phidot_m)
    return TrialMetrics(
        velocity_rms_error_during_mps=rms_norm(v_err[during]),
        velocity_rms_error_after_mps=rms_norm(v_err[after]),
        position_max_error_during_m=max_norm((x_e - x_des)[during_incl]),
        position_oscillation_after_m=oscillation,
        goal_max_distance_after_m=max_norm(x_after - goal),
        final_goal_error_m=float(np.linalg.norm(x_e[-1] - goal)),
        arm_rate_rms_after_radps=rms_norm(phidot_m[after]),
        residual_tip_rms_m=rms_norm(tip[last]),
        residual_tip_peak_m=max_norm(tip[last]),
        base_attitude_oscillation_rad=float(np.sqrt(np.sum(np.square(attitude_osc)))),
        estimator_rms_error_radps=rms_norm((phidot_f_est - phidot_f)[settled]),
        estimator_delay_s=estimator_delay(
            t[settled], phidot_f[settled], phidot_f_est[settled], max_delay_s=ESTIMATOR_MAX_DELAY_S
        ),
        duration_s=float(t[-1] - t[0]),
        momentum_drift_linear_kgmps=drift[:3].max(initial=0.0),
        momentum_drift_angular_kgm2ps=drift[3:].max(initial=0.0),
        tip_rms_during_move_m=rms_norm(tip[move]),
        tip_peak_during_move_m=max_norm(tip[move]),
        joint_travel_rad=joint_travel(t, phidot_m),
        joint_travel_after_rad=joint_travel(t[after], phidot_m[after]),
        mechanical_work_j=mechanical_work(t, phidot_m, as_2d(trial.tau_m)),
        joint_rate_peak_radps=float(np.max(np.abs(phidot_m))) if phidot_m.size else math.nan,
        goal_max_distance_last_2s_m=max_norm(x_e[last_hold] - goal),
    )


_AFTER_T_F = (
    "velocity_rms_error_after_mps",
    "position_oscillation_after_m",
    "goal_max_distance_after_m",
    "arm_rate_rms_after_radps",
)
_DURING_T_F = ("velocity_rms_error_during_mps", "position_max_error_during_m")


def undefined_metric_reasons(
    trial: Trial, metrics: TrialMetrics, *, t_f: float | None = None, mode_frequency_hz: float | None = None
) -> dict[str, str]:
    """Why each undefined (NaN) metric of ``metrics`` (computed from ``trial``) is undefined.

    Returns ``{metric name: reason}`` for the names of :meth:`TrialMetrics.undefined`; ``t_f`` and
    ``mode_frequency_hz`` as given to :func:`trial_metrics`.
    """
    t_f = trial_t_f(trial) if t_f is None else float(t_f)
    f_mode = trial_mode_frequency_hz(trial) if mode_frequency_hz is None else float(mode_frequency_hz)
    t = np.asarray(trial.t, dtype=float)
    t0, t_end = (float(t[0]), float(t[-1])) if len(t) else (0.0, 0.0)
    n_settled = int(np.count_nonzero(t >= t0 + ESTIMATOR_SETTLE_S))
    reasons: dict[str, str] = {}
    for name in metrics.undefined():
        if name in (*_AFTER_T_F, "joint_travel_after_rad") and t_end < t_f:
            why = (
                f"the trial ends at t = {t_end:g} s, before t_f = {t_f:g} s (the end of the motion, eq. 22): "
                "there is no sample after t_f; run it longer than t_f"
            )
        elif name in _DURING_T_F and t_f <= t0:
            why = f"t_f = {t_f:g} s leaves no sample during the motion"
        elif name == "base_attitude_oscillation_rad" and f_mode > 0 and t_end - t0 < 1.0 / f_mode:
            why = (
                f"the record ({t_end - t0:g} s) is shorter than one appendage period "
                f"(1 / {f_mode:g} Hz = {1.0 / f_mode:g} s), over which the drift is removed"
            )
        elif name.startswith("estimator_") and n_settled < (3 if name == "estimator_delay_s" else 1):
            why = (
                f"the record has {n_settled} sample(s) after the estimator's {ESTIMATOR_SETTLE_S:g} s start-up "
                "(which is left out), too few to measure it"
            )
        elif name == "estimator_delay_s":
            why = "the virtual-joint rate or its estimate (eq. 19) is constant: there is nothing to correlate"
        else:
            why = "its samples are not finite or its time window is empty"
        reasons[name] = why
    return reasons


def ended_before_t_f(metrics: TrialMetrics) -> bool:
    """Whether the trial of ``metrics`` has no sample at or after t_f (it ended before the motion did): every
    after-t_f metric is then undefined, and no claim about the experiment can be evaluated."""
    return all(math.isnan(getattr(metrics, name)) for name in _AFTER_T_F)


def metric_ratio(b: float, a: float) -> float:
    """b / a, with ±inf for a zero denominator and NaN for 0 / 0 or NaN inputs."""
    if math.isnan(a) or math.isnan(b) or (a == 0 and b == 0):
        return math.nan
    if a == 0:
        return math.copysign(math.inf, b)
    return b / a


_MOVED: dict[str, str] = {
    **dict.fromkeys(("damping_ratio_log_decrement", "oscillation_peaks"), "identification"),
    **dict.fromkeys(
        (
            "ARM_MOVING_RADPS",
            "CLAIM_HALVED_RATIO",
            "CLAIM_RATIO_MARGIN",
            "GOAL_HELD_M",
            "REST_TRIAL_OVERRIDES",
            "ClaimResult",
            "claim_mark",
            "claim_results",
            "format_claim",
            "paper_claims",
            "rest_trial_config",
        ),
        "claims",
    ),
    **dict.fromkeys(
        (
            "REFERENCE_KIND",
            "UNDEFINED",
            "comparison_table",
            "experiment_description",
            "format_metric",
            "law_description",
        ),
        "formatting",
    ),
    "TargetResult": "_target",
}
"""Names this module held before the claims, the identification and the formatting had modules of their own, by
the module of :mod:`spacebot.analysis` that holds each now: still importable from here (scripts and notebooks of
earlier releases import them so, and :mod:`spacebot.analysis.gain_map` its ``TargetResult``)."""


def __getattr__(name: str) -> Any:
    """The names of :data:`_MOVED`, from their modules (``from spacebot.analysis.metrics import paper_claims``)."""
    if name in _MOVED:
        return getattr(importlib.import_module(f"spacebot.analysis.{_MOVED[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
