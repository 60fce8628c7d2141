"""The paper's claims as numbers: the metrics of a trial and the comparison of Sec. IV.D (Fig. 9).

Conventions: times are the trial's clock (the trajectory starts at t = 0 and ends at t_f, eq. 22);
end-point errors are norms over the controlled position rows (``meta.task_rows`` below 3): x and y
in the paper's experiment (Sec. IV.C), x, y, z for the 3-D servicers; the base attitude is the yaw for
a planar task, roll-pitch-yaw otherwise; the tip deflection is the norm over every appendage (or
panel) column; an empty selection (e.g. a trial interrupted before t_f) gives NaN rather than an error.

A NaN metric is *undefined*, not a number: :meth:`TrialMetrics.as_json_dict` writes it as ``null``,
:func:`comparison_table` as "n/a", :func:`undefined_metric_reasons` says why, and a claim of
:func:`paper_claims` that reads one is ``None`` (neither held nor failed).

The claims carry margins (:data:`CLAIM_RATIO_MARGIN`): "smaller" is (ii)/(i) ≤ 0.8, "halved" ≤ 0.5; "the
arm keeps moving after t_f" is judged against a rest trial (:func:`rest_trial_config`); the targets of the
default and the idealised experiment are :data:`DEFAULT_TARGETS` and :data:`IDEAL_TARGETS`; those of the
baselines (``spacebot compare --controllers``) are :data:`BASELINE_TARGETS`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import numpy as np

from spacebot.errors import SpacebotError
from spacebot.model.robot import SpaceRobot
from spacebot.sim.config import TrialConfig, with_overrides
from spacebot.sim.trial import Trial

DEFAULT_T_F_S = 3.0
"""t_f of the paper (Sec. IV.C), used when the trial's meta does not say."""
DEFAULT_MODE_FREQUENCY_HZ = 0.8
"""The appendage mode of the paper's robot, used when the trial's meta does not say."""
ESTIMATOR_SETTLE_S = 0.1
"""The estimator's start-up transient, left out of its error metrics."""
ESTIMATOR_MAX_DELAY_S = 0.2
"""The largest estimator lag searched by the cross-correlation."""
ARM_MOVING_RADPS = 1e-3
"""RMS arm rate above which the arm 'keeps moving' after t_f (Sec. IV.D, Fig. 9a)."""
GOAL_HELD_M = 1e-3
"""Distance from the goal under which the end point 'maintained its position' (Sec. IV.D)."""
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


def _as_2d(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim == 1:
        return a[:, None]
    return a if a.ndim == 2 else a.reshape(a.shape[0], int(np.prod(a.shape[1:])))


def _rms_norm(a: np.ndarray) -> float:
    """RMS over the rows of the row-wise Euclidean norm: sqrt(mean_k |a_k|²); NaN if empty."""
    a = _as_2d(a)
    if a.shape[0] == 0:
        return math.nan
    return float(np.sqrt(np.mean(np.sum(a**2, axis=1))))


def _max_norm(a: np.ndarray) -> float:
    """Max over the rows of the row-wise Euclidean norm; NaN if empty."""
    a = _as_2d(a)
    if a.shape[0] == 0:
        return math.nan
    return float(np.max(np.linalg.norm(a, axis=1)))


def joint_travel(t: np.ndarray, rates: np.ndarray) -> float:
    """∫ Σ_j |rate_j| dt by the trapezoidal rule: the summed path length of the joints [rad]; NaN if empty."""
    t = np.asarray(t, dtype=float)
    rates = _as_2d(rates)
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
    power = np.sum(np.abs(_as_2d(rates) * _as_2d(torques)), axis=1)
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
    return _rms_norm(residual[keep])


def estimator_delay(t: np.ndarray, true: np.ndarray, estimate: np.ndarray, *, max_delay_s: float = 0.2) -> float:
    """The lag τ in [0, max_delay_s] (one-sample resolution) maximising the normalised
    cross-correlation of estimate(t + τ) with true(t): how late the estimator (eq. 19) is.

    NaN if either signal is constant.
    """
    t = np.asarray(t, dtype=float)
    a = _as_2d(true)
    b = _as_2d(estimate)
    if len(t) < 3:
        return math.nan
    dt = float(t[1] - t[0])
    a = a - a.mean(axis=0)
    b = b - b.mean(axis=0)
    m = len(a)
    k_max = min(round(max_delay_s / dt), m - 2)
    best_k, best_c = -1, -math.inf
    for k in range(k_max + 1):
        x, y = a[: m - k], b[k:]
        den = math.sqrt(float(np.sum(x**2)) * float(np.sum(y**2)))
        if den == 0.0:
            continue
        c = float(np.sum(x * y)) / den
        if c > best_c:
            best_k, best_c = k, c
    return math.nan if best_k < 0 else best_k * dt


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
    oscillation = _rms_norm(x_after - x_after.mean(axis=0)) if len(x_after) else math.nan

    phidot_f = _as_2d(trial.phidot_f_model)  # in the model's coordinates, as the estimate is
    phidot_f_est = _as_2d(trial.phidot_f_est_model)
    momentum = np.asarray(trial.momentum, dtype=float)
    drift = np.abs(momentum - momentum[0]).max(axis=0)
    tip = _as_2d(trial.tip_deflection)
    phidot_m = _as_2d(trial.phidot_m)
    return TrialMetrics(
        velocity_rms_error_during_mps=_rms_norm(v_err[during]),
        velocity_rms_error_after_mps=_rms_norm(v_err[after]),
        position_max_error_during_m=_max_norm((x_e - x_des)[during_incl]),
        position_oscillation_after_m=oscillation,
        goal_max_distance_after_m=_max_norm(x_after - goal),
        final_goal_error_m=float(np.linalg.norm(x_e[-1] - goal)),
        arm_rate_rms_after_radps=_rms_norm(phidot_m[after]),
        residual_tip_rms_m=_rms_norm(tip[last]),
        residual_tip_peak_m=_max_norm(tip[last]),
        base_attitude_oscillation_rad=float(np.sqrt(np.sum(np.square(attitude_osc)))),
        estimator_rms_error_radps=_rms_norm((phidot_f_est - phidot_f)[settled]),
        estimator_delay_s=estimator_delay(
            t[settled], phidot_f[settled], phidot_f_est[settled], max_delay_s=ESTIMATOR_MAX_DELAY_S
        ),
        duration_s=float(t[-1] - t[0]),
        momentum_drift_linear_kgmps=drift[:3].max(initial=0.0),
        momentum_drift_angular_kgm2ps=drift[3:].max(initial=0.0),
        tip_rms_during_move_m=_rms_norm(tip[move]),
        tip_peak_during_move_m=_max_norm(tip[move]),
        joint_travel_rad=joint_travel(t, phidot_m),
        joint_travel_after_rad=joint_travel(t[after], phidot_m[after]),
        mechanical_work_j=mechanical_work(t, phidot_m, _as_2d(trial.tau_m)),
        joint_rate_peak_radps=float(np.max(np.abs(phidot_m))) if phidot_m.size else math.nan,
        goal_max_distance_last_2s_m=_max_norm(x_e[last_hold] - goal),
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
        if name in _AFTER_T_F and t_end < t_f:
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


def _parabolic_vertex(y0: float, y1: float, y2: float) -> tuple[float, float]:
    """Offset (in samples, from the middle one) and value of the parabola through three samples."""
    den = y0 - 2.0 * y1 + y2
    if den >= 0.0:  # not a strict maximum: keep the sample
        return 0.0, y1
    offset = 0.5 * (y0 - y2) / den
    return offset, y1 - 0.25 * (y0 - y2) * offset


def oscillation_peaks(
    t: np.ndarray, signal: np.ndarray, *, rel_height: float = 1e-3
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The peaks of |signal|, one per half-cycle (between sign changes), parabolically interpolated.

    Returns (half-cycle index, peak time [s], peak value |x|). Peaks at the ends of the record and
    peaks below ``rel_height`` × the largest one (noise about zero) are left out.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(signal, dtype=float).ravel()
    if x.shape != t.shape:
        raise SpacebotError(f"t and signal must have the same length, got {t.shape} and {x.shape}")
    if len(x) < 3:
        return np.empty(0, dtype=int), np.empty(0), np.empty(0)
    positive = x >= 0.0
    starts = np.concatenate(([0], np.flatnonzero(positive[1:] != positive[:-1]) + 1))
    ends = np.concatenate((starts[1:], [len(x)]))
    dt = float(t[1] - t[0])
    index, times, values = [], [], []
    for j, (s, e) in enumerate(zip(starts, ends, strict=True)):
        sign = 1.0 if positive[s] else -1.0
        i = s + int(np.argmax(sign * x[s:e]))
        if i == 0 or i == len(x) - 1:
            continue
        offset, value = _parabolic_vertex(sign * x[i - 1], sign * x[i], sign * x[i + 1])
        index.append(j)
        times.append(t[i] + offset * dt)
        values.append(value)
    idx, tp, vp = np.array(index, dtype=int), np.array(times), np.array(values)
    if vp.size:
        keep = vp >= rel_height * vp.max()
        idx, tp, vp = idx[keep], tp[keep], vp[keep]
    return idx, tp, vp


def damping_ratio_log_decrement(
    t: np.ndarray, signal: np.ndarray, *, min_peaks: int = 3, rel_height: float = 1e-3
) -> float:
    """Damping ratio ζ of a decaying oscillation about zero from the logarithmic decrement.

    The peaks of |x| (one per half-cycle, parabolically interpolated) are fitted by a weighted least
    squares line ln|x_j| = c − (δ/2) j over the half-cycle index j, so δ = ln(x_k / x_{k+1}) between
    peaks one period apart, and ζ = δ / sqrt(4π² + δ²). Subtract the equilibrium first if the
    oscillation is not about zero.

    Raises:
        SpacebotError: fewer than ``min_peaks`` peaks (an overdamped or too short signal).
    """
    if min_peaks < 2:
        raise SpacebotError(f"min_peaks must be >= 2 to fit a decrement, got {min_peaks}")
    idx, _, peaks = oscillation_peaks(t, signal, rel_height=rel_height)
    if len(peaks) < min_peaks:
        raise SpacebotError(
            f"found {len(peaks)} oscillation peak(s), need at least {min_peaks} for a logarithmic "
            "decrement: the signal is overdamped, too short, or not oscillating about zero "
            "(subtract its equilibrium first)"
        )
    slope, _ = np.polyfit(idx.astype(float), np.log(peaks), 1, w=peaks)
    delta = -2.0 * float(slope)
    return delta / math.sqrt(4.0 * math.pi**2 + delta**2)


# (unit shown, scale from SI) by the suffix of a metric's name; the first match wins.
_DISPLAY_UNITS: tuple[tuple[str, str, float], ...] = (
    ("_mps", "mm/s", 1e3),
    ("_radps", "rad/s", 1.0),
    ("_rad", "deg", 180.0 / math.pi),
    ("_m", "mm", 1e3),
    ("_j", "J", 1.0),
)
_DISPLAY_OVERRIDES: dict[str, tuple[str, float]] = {
    "estimator_delay_s": ("ms", 1e3),
    "duration_s": ("s", 1.0),
    "momentum_drift_linear_kgmps": ("kg m/s", 1.0),
    "momentum_drift_angular_kgm2ps": ("kg m²/s", 1.0),
}


def _display(name: str) -> tuple[str, str, float]:
    """(row label, unit, scale) of a metric in the comparison table."""
    if name in _DISPLAY_OVERRIDES:
        unit, scale = _DISPLAY_OVERRIDES[name]
        return name.rsplit("_", 1)[0], unit, scale
    for suffix, unit, scale in _DISPLAY_UNITS:
        if name.endswith(suffix):
            return name[: -len(suffix)], unit, scale
    return name, "", 1.0


UNDEFINED = "n/a"
"""How an undefined (NaN) metric, ratio or claim is shown in text."""


def format_metric(value: float, spec: str = ".4g") -> str:
    """``value`` formatted with ``spec``, or "n/a" when it is undefined (NaN)."""
    return UNDEFINED if math.isnan(value) else format(value, spec)


def _fmt(value: float) -> str:
    return format_metric(value)


def _ratio(b: float, a: float) -> float:
    """b / a, with ±inf for a zero denominator and NaN for 0 / 0 or NaN inputs."""
    if math.isnan(a) or math.isnan(b) or (a == 0 and b == 0):
        return math.nan
    if a == 0:
        return math.copysign(math.inf, b)
    return b / a


def comparison_table(rigid: TrialMetrics, simultaneous: TrialMetrics) -> str:
    """An aligned text table of every metric: (i) rigid, (ii) simultaneous, and (ii)/(i) (Sec. IV.D).

    An undefined (NaN) metric, and a ratio with one, reads "n/a"."""
    header = ("metric", "(i) rigid", "(ii) simultaneous", "(ii)/(i)")
    rows = []
    for f in fields(TrialMetrics):
        label, unit, scale = _display(f.name)
        a, b = getattr(rigid, f.name), getattr(simultaneous, f.name)
        rows.append((f"{label} [{unit}]", _fmt(a * scale), _fmt(b * scale), _fmt(_ratio(b, a))))
    return _aligned_table(header, rows)


def _aligned_table(header: tuple[str, ...], rows: Sequence[tuple[str, ...]]) -> str:
    """``header``, a rule and ``rows`` as text columns: the first left-aligned, the others right-aligned."""
    widths = [max(len(r[i]) for r in (header, *rows)) for i in range(len(header))]

    def line(r: tuple[str, ...]) -> str:
        return "  ".join([r[0].ljust(widths[0]), *(c.rjust(w) for c, w in zip(r[1:], widths[1:], strict=True))])

    return "\n".join([line(header), "  ".join("-" * w for w in widths), *(line(r) for r in rows)])


REFERENCE_KIND = "rigid"
"""The controller the others are measured against in :func:`controllers_table` and :data:`BASELINE_TARGETS`."""


def controllers_table(metrics_by_kind: Mapping[str, TrialMetrics], reference: str = REFERENCE_KIND) -> str:
    """An aligned text table of every metric (rows) for each controller (columns, in the mapping's order),
    then each other controller's ratio to ``reference`` (``KIND/rigid``) when ``reference`` was run.

    An undefined (NaN) metric, and a ratio with one, reads "n/a"."""
    if not metrics_by_kind:
        raise SpacebotError("controllers_table needs the metrics of at least one controller")
    kinds = list(metrics_by_kind)
    others = [k for k in kinds if k != reference] if reference in metrics_by_kind else []
    header = ("metric", *kinds, *(f"{k}/{reference}" for k in others))
    rows: list[tuple[str, ...]] = []
    for f in fields(TrialMetrics):
        label, unit, scale = _display(f.name)
        values = [getattr(metrics_by_kind[k], f.name) for k in kinds]
        ratios = [
            _ratio(getattr(metrics_by_kind[k], f.name), getattr(metrics_by_kind[reference], f.name)) for k in others
        ]
        rows.append((f"{label} [{unit}]", *(_fmt(v * scale) for v in values), *(_fmt(r) for r in ratios)))
    return _aligned_table(header, rows)


CLAIM_RATIO_MARGIN = 0.8
"""A "smaller" claim of Sec. IV.D needs (ii)/(i) ≤ 0.8: a figure 20 % below (i)'s, not a tie within noise."""
CLAIM_HALVED_RATIO = 0.5
"""A "halved" claim (Fig. 9b, 9f) needs (ii)/(i) ≤ 0.5."""
REST_TRIAL_OVERRIDES: dict[str, Any] = {"controller.kind": "simultaneous", "trajectory.distance_m": 0.0}
"""What turns trial (ii) into its *rest trial*: the same law (eq. 18), plant, sensors and seed, with the end
point commanded to stay where it starts. Its arm moves on sensor noise alone, the floor against which
"the arm keeps moving after t_f" is judged."""


def rest_trial_config(config: TrialConfig) -> TrialConfig:
    """The rest trial of ``config`` (see :data:`REST_TRIAL_OVERRIDES`): same plant, sensors and seed."""
    return with_overrides(config, REST_TRIAL_OVERRIDES)


def ended_before_t_f(metrics: TrialMetrics) -> bool:
    """Whether the trial of ``metrics`` has no sample at or after t_f (it ended before the motion did): every
    after-t_f metric is then undefined, and no claim about the experiment can be evaluated."""
    return all(math.isnan(getattr(metrics, name)) for name in _AFTER_T_F)


@dataclass(frozen=True)
class ClaimResult:
    """One claim of Sec. IV.D, judged.

    Attributes:
        name: the claim (``tip_vibration_halved`` …).
        holds: True (holds), False (fails), None (n/a: a metric it reads is undefined, e.g. a trial that
            ended before t_f, or the rest trial it needs was not run).
        figure: the figures it is judged on and the bar, e.g. ``(ii)/(i) = 0.022 ≤ 0.5``.
    """

    name: str
    holds: bool | None
    figure: str


def _mm(value_m: float) -> str:
    return f"{format_metric(value_m * 1e3, '.3g')} mm"


def _ratio_claim(name: str, metric: str, bar: float, rigid: TrialMetrics, simultaneous: TrialMetrics) -> ClaimResult:
    a, b = getattr(rigid, metric), getattr(simultaneous, metric)
    ratio = _ratio(b, a)
    figure = f"(ii)/(i) = {format_metric(ratio, '.3g')} ≤ {bar:g}"
    return ClaimResult(name, None if math.isnan(a) or math.isnan(b) else bool(ratio <= bar), figure)


def _arm_claim(simultaneous: TrialMetrics, rest: TrialMetrics | None) -> ClaimResult:
    name = "arm_keeps_moving_after_t_f"
    s = simultaneous.arm_rate_rms_after_radps
    if rest is None:
        return ClaimResult(name, None, f"(ii) {format_metric(s, '.3g')} rad/s; no rest trial to judge it against")
    r = rest.arm_rate_rms_after_radps
    ratio = _ratio(r, s)
    figure = (
        f"(ii) {format_metric(s, '.3g')} rad/s > {ARM_MOVING_RADPS:g}, "
        f"rest/(ii) = {format_metric(ratio, '.3g')} ≤ {CLAIM_RATIO_MARGIN:g}"
    )
    if math.isnan(s) or math.isnan(r):
        return ClaimResult(name, None, figure)
    return ClaimResult(name, bool(s > ARM_MOVING_RADPS and r <= CLAIM_RATIO_MARGIN * s), figure)


def _goal_claim(rigid: TrialMetrics, simultaneous: TrialMetrics) -> ClaimResult:
    s, r = simultaneous.goal_max_distance_after_m, rigid.goal_max_distance_after_m
    figure = f"(ii) {_mm(s)} < {_mm(GOAL_HELD_M)}; (i) {_mm(r)}"
    return ClaimResult("end_point_holds_goal_after_t_f", None if math.isnan(s) else bool(s < GOAL_HELD_M), figure)


def claim_results(
    rigid: TrialMetrics, simultaneous: TrialMetrics, rest: TrialMetrics | None = None
) -> tuple[ClaimResult, ...]:
    """The claims of Sec. IV.D (Fig. 9), each with its figures and its bar:

    - (c) the end-point velocity error of (ii) is smaller than (i)'s, during and after t_f;
    - (e) the position error during the motion and the oscillation after it are smaller in (ii);
    - (a) in (ii) the arm keeps moving after t_f — faster than :data:`ARM_MOVING_RADPS` and than in
      the rest trial ``rest`` by the margin (rest ≤ 0.8 × (ii)): with noisy sensors the arm of any
      trial moves a little, so only motion beyond the rest trial's is the null-space suppression — while
      the end point holds the goal (within 1 mm; (i)'s figure is shown beside);
    - (b) the residual tip vibration of (ii) is at most half of (i)'s;
    - (f) the base attitude vibration of (ii) is at most half of (i)'s.

    "Smaller" is (ii)/(i) ≤ :data:`CLAIM_RATIO_MARGIN`, "halved" (ii)/(i) ≤ :data:`CLAIM_HALVED_RATIO`.
    A claim is n/a (``holds`` None) when a metric it reads is undefined (NaN), when any trial it reads
    ended before t_f (:func:`ended_before_t_f`: every claim is about the whole motion), and the arm's
    claim without a rest trial.
    """
    results = [
        _ratio_claim(name, metric, CLAIM_RATIO_MARGIN, rigid, simultaneous)
        for name, metric in (
            ("velocity_error_during_smaller", "velocity_rms_error_during_mps"),
            ("velocity_error_after_smaller", "velocity_rms_error_after_mps"),
            ("position_error_during_smaller", "position_max_error_during_m"),
            ("position_oscillation_after_smaller", "position_oscillation_after_m"),
        )
    ]
    results += [_arm_claim(simultaneous, rest), _goal_claim(rigid, simultaneous)]
    results += [
        _ratio_claim("tip_vibration_halved", "residual_tip_rms_m", CLAIM_HALVED_RATIO, rigid, simultaneous),
        _ratio_claim(
            "base_attitude_oscillation_halved", "base_attitude_oscillation_rad", CLAIM_HALVED_RATIO, rigid, simultaneous
        ),
    ]
    short = [m for m in (rigid, simultaneous, rest) if m is not None and ended_before_t_f(m)]
    if short:
        ends = ", ".join(f"{m.duration_s:g} s" for m in short)
        results = [replace(c, holds=None, figure=f"n/a: a trial ends before t_f ({ends})") for c in results]
    return tuple(results)


def paper_claims(
    rigid: TrialMetrics, simultaneous: TrialMetrics, rest: TrialMetrics | None = None
) -> dict[str, bool | None]:
    """The claims of :func:`claim_results` as ``{claim: True (holds) | False (fails) | None (n/a)}``.

    ``rest`` is the rest trial's metrics (:func:`rest_trial_config`); without it the arm's claim is n/a.
    """
    return {c.name: c.holds for c in claim_results(rigid, simultaneous, rest)}


def claim_mark(holds: bool | None) -> str:
    """A claim as a check box, all five characters wide: "[x]" holds, "[ ]" fails, "[n/a]" cannot be evaluated."""
    return f"[{UNDEFINED}]" if holds is None else f"[{'x' if holds else ' '}]  "


def format_claim(claim: ClaimResult | TargetResult) -> str:
    """One printed line: the check box, the name, the figures and the bar (``[x]   tip_vibration_halved ...``)."""
    return f"  {claim_mark(claim.holds)} {claim.name:36s} {claim.figure}"


@dataclass(frozen=True)
class Target:
    """A bar the default experiment must clear (a design target, beside the paper's claims).

    Attributes:
        name: the target's name (``residual_tip_vibration`` …).
        metric: the :class:`TrialMetrics` field it reads, or ``"penetration"`` (the clearance check).
        bound: the bar: (ii)/(i) ≤ bound (``ratio``), or (ii)'s metric ≤ bound in SI units.
        ratio: whether the figure is (ii)/(i) (True) or (ii)'s own value (False).
    """

    name: str
    metric: str
    bound: float
    ratio: bool = True


@dataclass(frozen=True)
class TargetResult:
    """A :class:`Target` judged: ``holds`` True / False, None when its figure is undefined; ``figure`` as printed."""

    name: str
    holds: bool | None
    figure: str
    value: float
    bound: float


PENETRATION = "penetration"
"""The :attr:`Target.metric` of "no body penetrates another" (judged on the trials' clearances)."""

_COMMON_TARGETS = (
    Target("base_attitude_oscillation", "base_attitude_oscillation_rad", 0.5),
    Target("velocity_error_after_t_f", "velocity_rms_error_after_mps", 0.8),
    Target("goal_within_1_mm_after_t_f", "goal_max_distance_after_m", 1e-3, ratio=False),
    Target("no_penetration", PENETRATION, 0.0, ratio=False),
)
DEFAULT_TARGETS: tuple[Target, ...] = (Target("residual_tip_vibration", "residual_tip_rms_m", 0.3), *_COMMON_TARGETS)
"""The targets of the default experiment (beam plant, realistic servo, lab sensors): residual tip vibration
(ii)/(i) ≤ 0.3, base-attitude oscillation ≤ 0.5, velocity error after t_f ≤ 0.8, (ii) within 1 mm of the goal
after t_f, no penetration."""
IDEAL_TARGETS: tuple[Target, ...] = (Target("residual_tip_vibration", "residual_tip_rms_m", 0.05), *_COMMON_TARGETS)
"""The targets of the idealised experiment (``--ideal``: plant = model, ideal servo and sensors): the tip's
bar is (ii)/(i) ≤ 0.05, the others as in :data:`DEFAULT_TARGETS`."""


def evaluate_targets(
    targets: tuple[Target, ...],
    rigid: TrialMetrics,
    simultaneous: TrialMetrics,
    *,
    penetrating: bool | None = None,
    min_clearance_m: float = math.nan,
) -> tuple[TargetResult, ...]:
    """Each target judged on (i) and (ii); ``penetrating``: whether a body penetrates another in either
    trial (None: not checked, the target is n/a), ``min_clearance_m`` the smallest clearance, shown.
    A trial that ended before t_f makes every target n/a, as it does the claims."""
    short = ended_before_t_f(rigid) or ended_before_t_f(simultaneous)
    results = []
    for target in targets:
        if target.metric == PENETRATION:
            value = min_clearance_m
            holds = None if penetrating is None else not penetrating
            figure = f"min clearance {_mm(value)}, {'penetrates' if penetrating else 'no penetration'}"
        elif target.ratio:
            value = _ratio(getattr(simultaneous, target.metric), getattr(rigid, target.metric))
            holds = None if math.isnan(value) or short else bool(value <= target.bound)
            figure = f"(ii)/(i) = {format_metric(value, '.3g')} ≤ {target.bound:g}"
        else:
            value = getattr(simultaneous, target.metric)
            holds = None if math.isnan(value) or short else bool(value <= target.bound)
            figure = f"(ii) {_mm(value)} ≤ {_mm(target.bound)}"
        results.append(TargetResult(target.name, holds, figure, float(value), target.bound))
    return tuple(results)


def _joints(n: int) -> str:
    return f"{n} virtual joint{'s' if n != 1 else ''}"


def law_description(config: TrialConfig) -> str:
    """The control law of a trial in words, e.g. ``eq. (18), authority null space (gated), eq. (17) on the
    previous command, φ̇_f from eq. (19) at 2 Hz``."""
    c = config.controller
    if c.kind in ("rigid", "shaped"):
        law = "eq. (25) on the rigid model" + (f", the quintic {c.shaper.upper()}-shaped" if c.kind == "shaped" else "")
    else:
        if c.kind == "suppression":
            law = "eq. (17) alone"
        elif c.kind == "reactionless":
            law = "reaction null space (ref. [6]) during the move, then eq. (18)"
        else:
            law = "eq. (18)"
        if c.kind != "suppression":
            if c.null_space == "authority":
                gate = ", gated" if c.authority_gate_radps > 0.0 else ""
                law += f", authority null space (k_a = {c.authority_gain_radps2:g}{gate})"
            else:
                law += ", the paper's null space"
        reference = "the previous command" if c.rate_reference == "command" else "the measured rate"
        law += f", eq. (17) on {reference}, D_c = {c.D_c:g}, D_q = {c.D_q:g}"
        if c.feedback == "true":
            law += ", the true φ̇_f"
        elif config.estimator.kind == "observer":
            law += ", φ̇_f from the modal observer"
        else:
            law += f", φ̇_f from eq. (19) at {config.estimator.cutoff_hz:g} Hz"
    if c.position_gain_per_s > 0.0:
        law += f", end-point position feedback K_p = {c.position_gain_per_s:g} /s"
    return law


def experiment_description(config: TrialConfig, robot: SpaceRobot, law: str = "law") -> str:
    """On which plant a trial runs and under which law, in one line: the plant's appendage, the servo, the
    sensors, the controller's model (``robot``: the robot the controller and the estimator use) and, after
    ``law``, :func:`law_description`, e.g. ``plant: beam (N = 4 virtual joints, ζ = 0.5 %), servo velocity-loop
    20 Hz, sensors lab; control model: 1 virtual joint; law: eq. (18), ...``."""
    model = _joints(robot.n_app)
    if config.plant.appendage == "beam":
        ratio = config.plant.beam_damping_ratio
        zeta = f"{100 * ratio:g} %" if isinstance(ratio, float) else "/".join(f"{100 * z:g}" for z in ratio) + " %"
        plant = f"beam (N = {config.plant.beam_joints} virtual joints, ζ = {zeta})"
    else:
        plant = f"the control model ({model})"
    servo: str = config.servo.model
    if servo == "lag":
        servo = f"lag {config.servo.time_constant_s * 1e3:g} ms"
    elif servo == "velocity-loop":
        servo = f"velocity-loop {config.servo.bandwidth_hz:g} Hz"
    return (
        f"plant: {plant}, servo {servo}, sensors {config.sensors.preset}; control model: {model}; "
        f"{law}: {law_description(config)}"
    )


EVERY_CONTROLLER = "every"
"""The :attr:`BaselineTarget.kind` of a target that every controller run must clear."""


@dataclass(frozen=True)
class BaselineTarget:
    """A bar of the baseline comparison (``spacebot compare --controllers``) on the default experiment.

    Attributes:
        name: the target's name (``reactionless_tip_during_move`` …).
        kind: the controller judged (a ``controller.kind``), or :data:`EVERY_CONTROLLER`.
        metric: the :class:`TrialMetrics` field it reads.
        bound: the bar: ``kind``'s metric / ``reference``'s ≤ bound, or ``kind``'s metric ≤ bound (SI units).
        reference: the controller of the ratio's denominator; None: the bar is on the metric itself.
        needs_position_gain: the target applies only when the end-point position gain K_p
            (``controller.position_gain_per_s``) is > 0; otherwise it is n/a.
        exempt: controllers a :data:`EVERY_CONTROLLER` target leaves out (suppression alone, eq. 17, has no
            end-point task).
    """

    name: str
    kind: str
    metric: str
    bound: float
    reference: str | None = REFERENCE_KIND
    needs_position_gain: bool = False
    exempt: tuple[str, ...] = ()


BASELINE_TARGETS: tuple[BaselineTarget, ...] = (
    BaselineTarget("reactionless_tip_during_move", "reactionless", "tip_rms_during_move_m", 0.6),
    BaselineTarget("shaped_residual_vibration", "shaped", "residual_tip_rms_m", 0.5),
    BaselineTarget(
        "every_controller_ends_within_5_mm",
        EVERY_CONTROLLER,
        "final_goal_error_m",
        5e-3,
        reference=None,
        exempt=("suppression",),
    ),
    BaselineTarget(
        "simultaneous_holds_goal_with_K_p",
        "simultaneous",
        "goal_max_distance_last_2s_m",
        2e-4,
        reference=None,
        needs_position_gain=True,
    ),
    BaselineTarget(
        "simultaneous_residual_with_K_p", "simultaneous", "residual_tip_rms_m", 0.3, needs_position_gain=True
    ),
)
"""The baselines' targets on the default experiment: the reactionless law keeps the RMS tip
deflection during the move (0 to t_f + 0.5 s) ≤ 0.6× the rigid law's; shaping leaves ≤ 0.5× the rigid law's
residual vibration; every controller with an end-point task ends within 5 mm of the goal; with an end-point position gain K_p > 0,
(ii) stays within 0.2 mm of the goal over the last 2 s and its residual tip vibration ≤ 0.3× (i)'s (one target
judged as two lines)."""


def config_position_gain_per_s(config: TrialConfig | None) -> float:
    """The end-point position gain K_p of ``config`` (``controller.position_gain_per_s``) [1/s]; 0 when there is
    no config (a log without one)."""
    return 0.0 if config is None else float(config.controller.position_gain_per_s)


def evaluate_baseline_targets(
    metrics_by_kind: Mapping[str, TrialMetrics],
    *,
    position_gain_per_s: float = 0.0,
    targets: Sequence[BaselineTarget] = BASELINE_TARGETS,
) -> tuple[TargetResult, ...]:
    """Each of ``targets`` judged on the controllers run (``{controller.kind: metrics}``).

    A target is n/a (``holds`` None) when a controller it reads was not run, when a metric it reads is
    undefined, when a trial it reads ended before t_f, or (``needs_position_gain``) when K_p
    (``position_gain_per_s``, :func:`config_position_gain_per_s` of the trials' config) is not > 0.
    """
    results = []
    for target in targets:
        if target.kind == EVERY_CONTROLLER:
            kinds = [k for k in metrics_by_kind if k not in target.exempt]
        else:
            kinds = [target.kind]
        needed = [*kinds, *([target.reference] if target.reference is not None else [])]
        missing = [k for k in needed if k not in metrics_by_kind]
        if target.needs_position_gain and not position_gain_per_s > 0:
            results.append(
                TargetResult(
                    target.name,
                    None,
                    f"n/a: K_p = controller.position_gain_per_s = {position_gain_per_s:g} /s (applies with K_p > 0)",
                    math.nan,
                    target.bound,
                )
            )
            continue
        if missing or not kinds:
            why = f"n/a: {', '.join(missing)} not run" if missing else "n/a: no controller it judges was run"
            results.append(TargetResult(target.name, None, why, math.nan, target.bound))
            continue
        short = any(ended_before_t_f(metrics_by_kind[k]) for k in needed)
        gain = f" (K_p = {position_gain_per_s:g} /s)" if target.needs_position_gain else ""
        if target.reference is not None:
            ref = target.reference
            (kind,) = kinds
            value = _ratio(getattr(metrics_by_kind[kind], target.metric), getattr(metrics_by_kind[ref], target.metric))
            figure = f"{kind}/{ref} = {format_metric(value, '.3g')} ≤ {target.bound:g}{gain}"
        else:
            values = {k: getattr(metrics_by_kind[k], target.metric) for k in kinds}
            worst = max(kinds, key=lambda k: -math.inf if math.isnan(values[k]) else values[k])
            value = math.nan if any(math.isnan(v) for v in values.values()) else values[worst]
            who = f"worst {worst}" if len(kinds) > 1 else worst
            figure = f"{who} {_mm(value)} ≤ {_mm(target.bound)}{gain}"
        holds = None if math.isnan(value) or short else bool(value <= target.bound)
        if short:
            figure = f"n/a: a trial ends before t_f; {figure}"
        results.append(TargetResult(target.name, holds, figure, float(value), target.bound))
    return tuple(results)
