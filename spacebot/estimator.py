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
from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np
from scipy import signal

from spacebot.config_fields import Validated, num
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
    """Discrete Butterworth low-pass (b, a), a[0] = 1: ``scipy.signal.butter`` at the sampling rate 1/Δt,
    i.e. the bilinear transform with the cutoff pre-warped.

    With K = tan(π f_c Δt) (the pre-warped analog cutoff times Δt/2) the coefficients are

    - order 1: H(s) = ω_c / (s + ω_c)  →  b = [K, K] / (1 + K), a = [1, (K − 1) / (1 + K)]
    - order 2: H(s) = ω_c² / (s² + √2 ω_c s + ω_c²)
      →  b = [K², 2K², K²] / n, a = [1, 2(K² − 1) / n, (1 − √2 K + K²) / n], n = 1 + √2 K + K²

    The gain is exactly 1 at DC, 1/√2 at f_c and 0 at the Nyquist frequency.
    """
    _check_cutoff(cutoff_hz, control_period_s, order)
    b, a = signal.butter(order, cutoff_hz, btype="low", fs=1.0 / control_period_s)
    return np.asarray(b, dtype=float), np.asarray(a, dtype=float)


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
        self._b_col, self._a_col = self.b[:, np.newaxis], self.a[:, np.newaxis]  # for low_pass_step
        self.stiffness_nm_per_rad = k_f
        self.control_period_s = float(control_period_s)
        self.cutoff_hz = float(cutoff_hz)
        self.order = order
        self._phi_prev = np.zeros(k_f.size)  # the last sample's φ_f
        self._started = False  # False: the next sample is the first (zero rate)
        # the filter's delay line (transposed direct form II), one row per order and a last row of zeros
        self._z = np.zeros((order + 1, k_f.size))

    def reset(self) -> None:
        """Forget the filter state: the next update starts afresh (zero rate for that sample)."""
        self._started = False
        self._z[:] = 0.0

    def update(self, tau_ft: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One control step: (φ_f, φ̇_f) estimates from the F/T torque τ_ft [N m], each (n_app,).

        φ_f = τ_ft / K_f is eq. (19); φ̇_f is the low-passed backward difference of φ_f
        (:func:`low_pass_step`). The first sample's difference is zero, the steady state of a
        constant input.
        """
        tau = np.asarray(tau_ft, dtype=float)
        if tau.shape != self.stiffness_nm_per_rad.shape:
            raise StateError(
                f"tau_ft must have shape {self.stiffness_nm_per_rad.shape} (one per appendage joint), got {tau.shape}"
            )
        phi = tau / self.stiffness_nm_per_rad  # eq. (19)
        rate = (phi - self._phi_prev) / self.control_period_s if self._started else np.zeros_like(phi)
        self._phi_prev, self._started = phi, True
        return phi.copy(), low_pass_step(self._b_col, self._a_col, self._z, rate)

    def state(self) -> np.ndarray:
        """What the next update builds on, flat: the last φ_f (n), then the filter's delay line (order × n)."""
        return np.concatenate([self._phi_prev, self._z[:-1].ravel()])

    def set_state(self, state: np.ndarray) -> None:
        """Set :meth:`state` (as if updates had run before: the next one differences against it)."""
        n = self.stiffness_nm_per_rad.size
        state = np.asarray(state, dtype=float)
        if state.shape != (n * (self.order + 1),):
            raise StateError(f"the estimator's state has {n * (self.order + 1)} values, got {state.shape}")
        self._phi_prev = state[:n].copy()
        self._z[:-1] = state[n:].reshape(self.order, n)
        self._started = True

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


def low_pass_step(b: np.ndarray, a: np.ndarray, z: np.ndarray, x: np.ndarray) -> np.ndarray:
    """One sample y of the filter b(z⁻¹) / a(z⁻¹) (a[0] = 1) for the input x, elementwise, in transposed
    direct form II (the form of ``scipy.signal.lfilter``)::

        y = b_0 x + z_0,    z_i ← b_(i+1) x − a_(i+1) y + z_(i+1)

    ``b``, ``a``: the coefficients as (order + 1) × 1 columns, so that each row scales the whole input;
    ``z`` is the delay line, (order + 1) × n with a last row of zeros, updated in place.
    """
    y = b[0] * x + z[0]
    z[:-1] = b[1:] * x - a[1:] * y + z[1:]
    return y


EstimatorKind = Literal["eq19", "observer"]
"""The appendage state estimator of a trial: eq. (19) or the model-based observer."""


@dataclass(frozen=True)
class EstimatorConfig(Validated):
    """The appendage state estimator: eq. (19) or the model-based observer (:mod:`spacebot.observer`)."""

    SECTION: ClassVar[str] = "estimator"

    kind: EstimatorKind = "eq19"
    """``eq19``: φ_f = τ_ft / K_f and a filtered derivative, for the joints the F/T sensors read (every
    joint of the paper's appendage; the root joint of each panel chain, the others fed back as zero);
    ``observer``: a Kalman filter on all appendage joints from the same readings, with the F/T offset
    as a bias state."""
    cutoff_hz: float = num(
        5.0,
        0.0,
        lo_open=True,
        doc="low-pass cutoff of the φ̇_f differentiator [Hz], below the Nyquist frequency 1 / (2 control_period_s)",
    )
    observer_disturbance_nm_per_sqrt_hz: float = num(
        2e-3,
        0.0,
        doc="the observer's √q_w, white generalized torque covering model error [N m/√Hz] "
        "(ObserverParams.disturbance_nm_per_sqrt_hz): larger trusts the F/T more and the model less",
    )
    """2e-3 in the closed loop of the paper's robot: below 1e-3 a 20 % lighter appendage model makes
    the loop oscillate, above 5e-3 the lab F/T noise passes (φ̇_f error above eq. 19's)."""
    order: int = num(2, 1, 2, doc="order of the low-pass filter (1 or 2)")
