"""Identification from a trial's signals: the lag of the estimator (eq. 19) and the damping ratio of a decaying
oscillation (the logarithmic decrement over its peaks)."""

from __future__ import annotations

import math

import numpy as np

from spacebot.analysis._arrays import as_2d
from spacebot.errors import SpacebotError


def estimator_delay(t: np.ndarray, true: np.ndarray, estimate: np.ndarray, *, max_delay_s: float = 0.2) -> float:
    """The lag τ in [0, max_delay_s] (one-sample resolution) maximising the normalised
    cross-correlation of estimate(t + τ) with true(t): how late the estimator (eq. 19) is.

    NaN if either signal is constant.
    """
    t = np.asarray(t, dtype=float)
    a = as_2d(true)
    b = as_2d(estimate)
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


__all__ = ["damping_ratio_log_decrement", "estimator_delay", "oscillation_peaks"]
