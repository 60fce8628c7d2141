"""The appendage state estimator of Sec. III.D: eq. (19) and a filtered numerical derivative.

φ_f = τ_ft / K_f (eq. 19, damping neglected, τ_ft the F/T reading, see :mod:`spacebot.sim.sensors`)
and φ̇_f is the backward difference of that angle passed through a discrete Butterworth low-pass::

    r[k]   = (φ_f[k] − φ_f[k−1]) / Δt
    φ̇_f[k] = H_lp(z) r[k],   H_lp = b(z⁻¹) / a(z⁻¹)   (bilinear transform, cutoff pre-warped)

The cutoff is the paper's trade-off (Sec. IV.D): a lower cutoff removes more F/T noise and adds
more delay; :meth:`AppendageEstimator.group_delay_s` puts the delay in one number. The offset of
the F/T sensor biases φ_f but not φ̇_f, which is why the paper feeds back φ̇_f only.
"""

from __future__ import annotations

import math

import numpy as np

from spacebot._jit import jit
from spacebot.errors import ParameterError, StateError

ORDERS = (1, 2)
"""The low-pass orders supported: 1 (first-order) and 2 (second-order Butterworth)."""


def _check_cutoff(cutoff_hz: float, control_period_s: float, order: int) -> None:
    if not (math.isfinite(control_period_s) and control_period_s > 0.0):
        raise ParameterError(f"control_period_s must be finite and > 0, got {control_period_s}")
    nyquist_hz = 0.5 / control_period_s
    if not (math.isfinite(cutoff_hz) and 0.0 < cutoff_hz < nyquist_hz):
        raise ParameterError(f"cutoff_hz must be in (0, {nyquist_hz:g}) Hz (the Nyquist frequency), got {cutoff_hz}")
    if isinstance(order, bool) or order not in ORDERS:
        raise ParameterError(f"order must be one of {ORDERS}, got {order!r}")


def low_pass_coefficients(cutoff_hz: float, control_period_s: float, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Discrete Butterworth low-pass (b, a), a[0] = 1, by the bilinear transform with pre-warping.

    With K = tan(π f_c Δt) (the pre-warped analog cutoff times Δt/2):

    - order 1: H(s) = ω_c / (s + ω_c)  →  b = [K, K] / (1 + K), a = [1, (K − 1) / (1 + K)]
    - order 2: H(s) = ω_c² / (s² + √2 ω_c s + ω_c²)
      →  b = [K², 2K², K²] / n, a = [1, 2(K² − 1) / n, (1 − √2 K + K²) / n], n = 1 + √2 K + K²

    The gain is exactly 1 at DC, 1/√2 at f_c and 0 at the Nyquist frequency.
    """
    _check_cutoff(cutoff_hz, control_period_s, order)
    k = math.tan(math.pi * cutoff_hz * control_period_s)
    if order == 1:
        n = 1.0 + k
        return np.array([k / n, k / n]), np.array([1.0, (k - 1.0) / n])
    k2 = k * k
    n = 1.0 + math.sqrt(2.0) * k + k2
    b = np.array([k2, 2.0 * k2, k2]) / n
    a = np.array([1.0, 2.0 * (k2 - 1.0) / n, (1.0 - math.sqrt(2.0) * k + k2) / n])
    return b, a


def _polynomial_delay_samples(c: np.ndarray, w: float) -> float:
    """Group delay in samples of the FIR polynomial Σ c_k z⁻ᵏ at ω = w rad/sample."""
    k = np.arange(c.size)
    e = np.exp(-1j * w * k)
    return float((np.sum(k * c * e) / np.sum(c * e)).real)


class AppendageEstimator:
    """Virtual-joint angle and rate from the F/T torque: eq. (19) plus a filtered derivative.

    One estimate per appendage joint, elementwise. The first :meth:`update` (and the first after
    :meth:`reset`) starts the filter in its steady state for the current angle, so a constant torque
    gives exactly zero rate from the first sample.
    """

    def __init__(
        self,
        stiffness_nm_per_rad: np.ndarray,
        control_period_s: float,
        cutoff_hz: float,
        order: int = 2,
    ) -> None:
        k_f = np.atleast_1d(np.array(stiffness_nm_per_rad, dtype=float))
        if k_f.ndim != 1 or k_f.size == 0 or not np.all(np.isfinite(k_f)) or not np.all(k_f > 0.0):
            raise ParameterError(
                f"stiffness_nm_per_rad must be a non-empty vector of finite values > 0, got {stiffness_nm_per_rad}"
            )
        self.b, self.a = low_pass_coefficients(cutoff_hz, control_period_s, order)
        self.stiffness_nm_per_rad = k_f
        self.control_period_s = float(control_period_s)
        self.cutoff_hz = float(cutoff_hz)
        self.order = order
        self._inv_k = 1.0 / k_f
        self._inv_dt = 1.0 / self.control_period_s
        # the filter's coefficients as filtered_difference takes them (a without its leading 1)
        self._b, self._a = np.array(self.b, dtype=float), np.array(self.a[1:], dtype=float)
        self._phi_prev = np.zeros(k_f.size)  # the last sample's φ_f
        self._started = False  # False: the next sample is the first (zero rate)
        self._state = np.zeros((order, k_f.size))  # transposed direct form II delay line

    def reset(self) -> None:
        """Forget the filter state: the next update starts afresh (zero rate for that sample)."""
        self._started = False
        self._state[:] = 0.0

    def update(self, tau_ft: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One control step: (φ_f, φ̇_f) estimates from the F/T torque τ_ft [N m], each (n_app,).

        φ_f = τ_ft / K_f is eq. (19); φ̇_f is the low-passed backward difference of φ_f.
        """
        tau = np.asarray(tau_ft, dtype=float)
        if tau.shape != self._inv_k.shape:
            raise StateError(f"tau_ft must have shape {self._inv_k.shape} (one per appendage joint), got {tau.shape}")
        phi, phidot = np.empty(len(tau)), np.empty(len(tau))  # numpy's allocation is cheaper than numba's return
        strain_gauge_estimate(
            tau,
            self._inv_k,
            self._phi_prev,
            self._started,
            self._state,
            self._b,
            self._a,
            self._inv_dt,
            phi,
            phidot,
        )
        self._started = True
        return phi, phidot

    def group_delay_s(self, frequency_hz: float) -> float:
        """Group delay [s] of the whole φ̇_f path at ``frequency_hz``: filter plus backward difference.

        −dθ/dω of the discrete transfer function (1 − z⁻¹)/Δt · b(z⁻¹)/a(z⁻¹); the backward difference
        contributes exactly Δt/2. Well below the cutoff this is also the time shift of a sinusoid.
        """
        nyquist_hz = 0.5 / self.control_period_s
        if not (math.isfinite(frequency_hz) and 0.0 <= frequency_hz < nyquist_hz):
            raise ParameterError(f"frequency_hz must be in [0, {nyquist_hz:g}) Hz, got {frequency_hz}")
        w = 2.0 * math.pi * frequency_hz * self.control_period_s
        samples = _polynomial_delay_samples(self.b, w) - _polynomial_delay_samples(self.a, w) + 0.5
        return samples * self.control_period_s


@jit
def filtered_difference(
    phi: np.ndarray, phi_prev: np.ndarray, state: np.ndarray, b: np.ndarray, a: np.ndarray, inv_dt: float
) -> np.ndarray:
    """One sample of the low-passed backward difference (φ − φ_prev) / Δt, elementwise.

    The filter b(z⁻¹) / a(z⁻¹) of order 1 or 2 (``a`` without its leading 1) runs in transposed
    direct form II; ``state`` (order × n) is updated in place. φ_prev = φ gives zero rate, the
    steady state of a constant input (the first sample).
    """
    y = np.empty(len(phi))
    for i in range(len(phi)):
        r = (phi[i] - phi_prev[i]) * inv_dt
        y[i] = b[0] * r + state[0, i]
        if len(a) == 1:
            state[0, i] = b[1] * r - a[0] * y[i]
        else:
            state[0, i] = b[1] * r - a[0] * y[i] + state[1, i]
            state[1, i] = b[2] * r - a[1] * y[i]
    return y


@jit
def strain_gauge_estimate(
    tau_ft: np.ndarray,
    inv_k: np.ndarray,
    phi_prev: np.ndarray,
    started: bool,
    state: np.ndarray,
    b: np.ndarray,
    a: np.ndarray,
    inv_dt: float,
    phi: np.ndarray,
    phidot: np.ndarray,
) -> None:
    """One sample of :class:`AppendageEstimator`: writes φ_f = τ_ft / K_f (eq. 19) into ``phi`` and its
    filtered rate into ``phidot``.

    ``phi_prev`` (the last sample's φ_f, overwritten with this one's) and the filter ``state`` are
    updated in place; without ``started`` this is the first sample, and its rate is zero.
    """
    for i in range(len(phi)):
        phi[i] = tau_ft[i] * inv_k[i]  # eq. (19)
    if not started:
        phi_prev[:] = phi
    phidot[:] = filtered_difference(phi, phi_prev, state, b, a, inv_dt)
    phi_prev[:] = phi
