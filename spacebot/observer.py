"""A model-based observer of the appendage modes: a Kalman filter with the F/T offset as a bias state.

The paper's future work asks for "a robust observer"; eq. (19) differentiates the F/T torque and must
low-pass it, paying a delay (about 45 ms at 5 Hz, :meth:`spacebot.estimator.AppendageEstimator.group_delay_s`).
This observer instead runs the modes' own dynamics, the lower row of eq. (6) with eq. (5), i.e. eq. (15)
with the arm's coupling as a known input::

    Ĥ_f φ̈_f = −K_f φ_f − D_f φ̇_f − Ĥ_fm φ̈_m − ĉ_f + w,          w white, E[w wᵀ] = q_w I δ(t)
    ḃ = w_b,                                                     w_b white, E = q_b I δ(t)
    τ_ft[k] = K_f φ_f + D_f φ̇_f + b + v[k],                        v ~ N(0, R)

with state x = [φ_f; φ̇_f; b] (2 n + m for n appendage joints and m channels), b the F/T offset of every
channel (a random walk, so a slowly drifting offset is tracked too) and τ_ft the reading of
:mod:`spacebot.sim.sensors`. By default every joint's torque is read (m = n, the paper's sensor for one
joint); ``measured=`` names a subset, e.g. only the root joint of each panel, which is what a 6-axis
F/T sensor at a panel's root reads of a chain (:func:`spacebot.model.orbit.panel_root_wrenches`): the
other joints are then estimated through the coupled dynamics, whenever the pair is observable. The
generalized torque u = −Ĥ_fm φ̈_m − ĉ_f is held over each control period (zero-order hold) and the model
is discretised exactly: [F G] from expm([[A, B], [0, 0]] Δt), and the process noise by Van Loan's
method, Q = F ∫₀^Δt e^{−As} L Q_c Lᵀ e^{−Aᵀs} ds Fᵀ from one matrix exponential.

:class:`ModalObserver` has the shape of :class:`spacebot.estimator.AppendageEstimator`, so a loop can
swap one for the other: ``update(tau_ft) -> (phi_f, phidot_f)``, plus the optional coupling input
``update(tau_ft, arm_accel=φ̈_m, coupling=Ĥ_fm, c_hat_f=ĉ_f)``. Its φ_f is the offset-free angle (the
bias is estimated), which eq. (19) cannot give.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np
import scipy.linalg

from spacebot.dynamics import coupled_dynamics
from spacebot.errors import ParameterError, StateError
from spacebot.model.robot import SpaceRobot
from spacebot.sim.sensors import ChannelNoise


@dataclass(frozen=True)
class ObserverParams:
    """Noise model and prior of :class:`ModalObserver` (the tuning knobs), all per appendage joint.

    Attributes:
        torque_noise_std_nm: std of the white F/T noise on every reading [N m] (R = std² + quantum²/12).
        torque_quantum_nm: F/T quantisation step [N m] (0: none); adds its uniform variance to R.
        disturbance_nm_per_sqrt_hz: √q_w, density of the white generalized torque that covers what the
            model misses (model error, unmeasured coupling) [N m/√Hz]. Larger: trusts the F/T more,
            tracks faster, passes more noise.
        bias_walk_nm_per_sqrt_s: √q_b, random-walk density of the F/T offset [N m/√s]; 0 holds it constant.
        initial_angle_std_rad, initial_rate_std_radps, initial_bias_std_nm: the prior's std at the first reading.
    """

    torque_noise_std_nm: float = 1.5e-3
    torque_quantum_nm: float = 0.0
    disturbance_nm_per_sqrt_hz: float = 1e-3
    bias_walk_nm_per_sqrt_s: float = 1e-4
    initial_angle_std_rad: float = 0.05
    initial_rate_std_radps: float = 0.3
    initial_bias_std_nm: float = 0.05

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0.0):
                raise ParameterError(f"ObserverParams.{f.name} must be finite and >= 0, got {value!r}")
        if self.torque_noise_std_nm == 0.0 and self.torque_quantum_nm == 0.0:
            raise ParameterError("ObserverParams needs torque_noise_std_nm > 0 or torque_quantum_nm > 0 (R > 0)")
        for name in ("initial_angle_std_rad", "initial_rate_std_radps", "initial_bias_std_nm"):
            if getattr(self, name) == 0.0:
                raise ParameterError(f"ObserverParams.{name} must be > 0 (a prior with zero spread never learns)")

    @classmethod
    def for_sensor(cls, ft_torque: ChannelNoise, **overrides: Any) -> ObserverParams:
        """Measurement noise from an F/T channel of :mod:`spacebot.sim.sensors` (its offset stays unknown)."""
        params = cls(torque_noise_std_nm=ft_torque.std, torque_quantum_nm=ft_torque.quantum)
        return replace(params, **overrides)

    @property
    def measurement_variance_nm2(self) -> float:
        """R per channel: the white noise plus the quantisation's uniform variance q²/12 [N² m²]."""
        return self.torque_noise_std_nm**2 + self.torque_quantum_nm**2 / 12.0


def _vector(name: str, value: Any, n: int | None = None, *, positive: bool = False) -> np.ndarray:
    v = np.atleast_1d(np.asarray(value, dtype=float))
    if v.ndim != 1 or v.size == 0 or (n is not None and v.size != n) or not np.all(np.isfinite(v)):
        size = f"{n} " if n is not None else ""
        raise ParameterError(f"{name} must be a vector of {size}finite values, got {value!r}")
    if positive and not np.all(v > 0.0):
        raise ParameterError(f"{name} must be > 0, got {v.tolist()}")
    if not positive and not np.all(v >= 0.0):
        raise ParameterError(f"{name} must be >= 0, got {v.tolist()}")
    return v


def discretise(
    A: np.ndarray, B: np.ndarray, L: np.ndarray, Qc: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation of ẋ = A x + B u + L w, E[w wᵀ] = Qc δ: (F, G, Q).

    F, G from expm([[A, B], [0, 0]] Δt); Q from Van Loan's expm([[−A, L Qc Lᵀ], [0, Aᵀ]] Δt).
    """
    n, m = A.shape[0], B.shape[1]
    aug = np.zeros((n + m, n + m))
    aug[:n, :n], aug[:n, n:] = A, B
    E = scipy.linalg.expm(aug * dt)
    F, G = E[:n, :n], E[:n, n:]
    vl = np.zeros((2 * n, 2 * n))
    vl[:n, :n], vl[:n, n:], vl[n:, n:] = -A, L @ Qc @ L.T, A.T
    V = scipy.linalg.expm(vl * dt)
    Q = F @ V[:n, n:]
    return F, G, 0.5 * (Q + Q.T)


class ModalObserver:
    """Kalman filter on the virtual-joint modes, with one F/T bias state per channel (see the module docstring).

    Args:
        stiffness_nm_per_rad: K_f, (n,).
        damping_nms_per_rad: D_f, (n,).
        inertia_kg_m2: Ĥ_f, (n, n) symmetric positive definite, or (n,) for a diagonal one.
        control_period_s: Δt between readings.
        params: the noise model and prior.
        coupling: Ĥ_fm (n, n_arm), the default coupling of the arm input (see :meth:`update`).
        measured: indices of the joints whose torque K φ + D φ̇ the F/T channels read (default: all, in order).
    """

    def __init__(
        self,
        stiffness_nm_per_rad: np.ndarray,
        damping_nms_per_rad: np.ndarray,
        inertia_kg_m2: np.ndarray,
        control_period_s: float,
        params: ObserverParams | None = None,
        coupling: np.ndarray | None = None,
        measured: tuple[int, ...] | list[int] | None = None,
    ) -> None:
        k = _vector("stiffness_nm_per_rad", stiffness_nm_per_rad, positive=True)
        n = k.size
        d = _vector("damping_nms_per_rad", damping_nms_per_rad, n)
        if not (math.isfinite(control_period_s) and control_period_s > 0.0):
            raise ParameterError(f"control_period_s must be finite and > 0, got {control_period_s}")
        self.params = params or ObserverParams()
        self.n = n
        self.measured = tuple(range(n)) if measured is None else tuple(int(i) for i in measured)
        if (
            not self.measured
            or len(set(self.measured)) != len(self.measured)
            or not all(0 <= i < n for i in self.measured)
        ):
            raise ParameterError(f"measured must list distinct joint indices in [0, {n}), got {measured!r}")
        m = self.m = len(self.measured)
        self.stiffness_nm_per_rad, self.damping_nms_per_rad = k, d
        self.control_period_s = float(control_period_s)
        self.coupling = None if coupling is None else self._check_coupling(coupling)
        p = self.params
        rows = list(self.measured)
        self.H = np.hstack([np.diag(k)[rows], np.diag(d)[rows], np.eye(m)])  # τ_ft = K φ + D φ̇ + b
        self.R = p.measurement_variance_nm2 * np.eye(m)
        self.P0 = np.diag(
            np.concatenate(
                [
                    np.full(n, p.initial_angle_std_rad**2),
                    np.full(n, p.initial_rate_std_radps**2),
                    np.full(m, p.initial_bias_std_nm**2),
                ]
            )
        )
        self.set_inertia(inertia_kg_m2)
        self.reset()

    @classmethod
    def from_robot(
        cls,
        robot: SpaceRobot,
        control_period_s: float,
        params: ObserverParams | None = None,
        q: np.ndarray | None = None,
        measured: tuple[int, ...] | list[int] | None = None,
    ) -> ModalObserver:
        """An observer with Ĥ_f and Ĥ_fm of ``robot`` (a :class:`spacebot.SpaceRobot`) at ``q`` (default: initial)."""
        q = robot.initial_configuration() if q is None else q
        dyn = coupled_dynamics(robot, q, np.zeros(robot.model.nv))
        return cls(
            robot.stiffness,
            robot.damping,
            dyn.H_hat_f,
            control_period_s,
            params,
            coupling=dyn.H_hat_fm,
            measured=measured,
        )

    def _check_coupling(self, coupling: np.ndarray) -> np.ndarray:
        c = np.atleast_2d(np.asarray(coupling, dtype=float))
        if c.shape[0] != self.n or not np.all(np.isfinite(c)):
            raise StateError(f"coupling Ĥ_fm must have {self.n} finite rows (one per appendage joint), got {c.shape}")
        return c

    def set_inertia(self, inertia_kg_m2: np.ndarray) -> None:
        """Re-discretise for a new Ĥ_f (it changes with the arm's configuration); the estimate is kept."""
        n, m = self.n, self.m
        M = np.array(inertia_kg_m2, dtype=float)  # a copy: the caller's array may be reused
        M = np.diag(_vector("inertia_kg_m2", M, n, positive=True)) if M.ndim <= 1 else M
        if M.shape != (n, n) or not np.all(np.isfinite(M)) or not np.allclose(M, M.T, rtol=1e-10, atol=0.0):
            raise ParameterError(f"inertia_kg_m2 must be a symmetric ({n}, {n}) matrix or ({n},) vector")
        try:
            np.linalg.cholesky(M)
        except np.linalg.LinAlgError:
            raise ParameterError("inertia_kg_m2 (Ĥ_f) must be positive definite") from None
        self.inertia_kg_m2 = M
        Minv = np.linalg.inv(M)
        A = np.zeros((2 * n + m, 2 * n + m))
        A[:n, n : 2 * n] = np.eye(n)
        A[n : 2 * n, :n] = -Minv @ np.diag(self.stiffness_nm_per_rad)
        A[n : 2 * n, n : 2 * n] = -Minv @ np.diag(self.damping_nms_per_rad)
        B = np.zeros((2 * n + m, n))
        B[n : 2 * n] = Minv  # a generalized torque on the modes
        L = np.zeros((2 * n + m, n + m))
        L[n : 2 * n, :n] = Minv
        L[2 * n :, n:] = np.eye(m)
        p = self.params
        Qc = np.diag(
            np.concatenate([np.full(n, p.disturbance_nm_per_sqrt_hz**2), np.full(m, p.bias_walk_nm_per_sqrt_s**2)])
        )
        self.A, self.B = A, B
        self.F, self.G, self.Q = discretise(A, B, L, Qc, self.control_period_s)

    def reset(self) -> None:
        """Back to the prior: the next update is the first reading (no prediction before it)."""
        self.x = np.zeros(2 * self.n + self.m)
        self.P = self.P0.copy()
        self.innovation = np.zeros(self.m)
        self.innovation_covariance = self.R.copy()
        self.nis = math.nan
        self._started = False

    def _input(
        self, arm_accel: np.ndarray | None, coupling: np.ndarray | None, c_hat_f: np.ndarray | None
    ) -> np.ndarray | None:
        u = None
        if arm_accel is not None:
            c = self.coupling if coupling is None else self._check_coupling(coupling)
            if c is None:
                raise ParameterError(
                    "arm_accel needs the coupling Ĥ_fm: pass coupling=..., or build with ModalObserver.from_robot"
                )
            a = np.asarray(arm_accel, dtype=float)
            if a.shape != (c.shape[1],):
                raise StateError(f"arm_accel must have shape ({c.shape[1]},) to match Ĥ_fm, got {a.shape}")
            u = -(c @ a)
        if c_hat_f is not None:
            ch = np.asarray(c_hat_f, dtype=float)
            if ch.shape != (self.n,):
                raise StateError(f"c_hat_f must have shape ({self.n},), got {ch.shape}")
            u = -ch if u is None else u - ch
        return u

    def update(
        self,
        tau_ft: np.ndarray,
        arm_accel: np.ndarray | None = None,
        coupling: np.ndarray | None = None,
        c_hat_f: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """One control step: predict over the last period, correct with the reading; return (φ_f, φ̇_f), each (n,).

        Args:
            tau_ft: the F/T reading τ_ft [N m], one per measured joint (default: every appendage joint).
            arm_accel: φ̈_m over the period that ended with this reading (held constant over it), e.g. the
                ideal servo's (φ̇_m^d[k−1] − φ̇_m[k−1]) / Δt; ``None``: the coupling is left to the noise w.
            coupling: Ĥ_fm for this step (default: the one given at construction).
            c_hat_f: ĉ_f over the period (velocity terms; ``None``: zero).

        On the first call (and the first after :meth:`reset`) there is no period before, so only the
        correction is made and the inputs are ignored.
        """
        y = np.asarray(tau_ft, dtype=float)
        if y.shape != (self.m,):
            raise StateError(f"tau_ft must have shape ({self.m},) (one per measured joint), got {y.shape}")
        u = self._input(arm_accel, coupling, c_hat_f)
        x, P = self.x, self.P
        if self._started:
            x = self.F @ x
            if u is not None:
                x = x + self.G @ u
            P = self.F @ P @ self.F.T + self.Q
        self._started = True
        H = self.H
        nu = y - H @ x
        S = H @ P @ H.T + self.R
        PHt = P @ H.T
        gain = np.linalg.solve(S, PHt.T).T
        x = x + gain @ nu
        IKH = np.eye(self.x.size) - gain @ H
        P = IKH @ P @ IKH.T + gain @ self.R @ gain.T  # Joseph form: stays symmetric positive definite
        self.x, self.P = x, 0.5 * (P + P.T)
        self.innovation, self.innovation_covariance = nu, S
        self.nis = float(nu @ np.linalg.solve(S, nu))
        n = self.n
        return x[:n].copy(), x[n : 2 * n].copy()

    @property
    def phi_f(self) -> np.ndarray:
        """Current estimate of φ_f [rad] (offset-free)."""
        return self.x[: self.n].copy()

    @property
    def phidot_f(self) -> np.ndarray:
        """Current estimate of φ̇_f [rad/s]."""
        return self.x[self.n : 2 * self.n].copy()

    @property
    def bias_nm(self) -> np.ndarray:
        """Current estimate of the F/T offset of every channel [N m], (m,)."""
        return self.x[2 * self.n :].copy()

    @property
    def std(self) -> np.ndarray:
        """Standard deviations of the state estimate [φ_f; φ̇_f; b], from the covariance."""
        return np.sqrt(np.diag(self.P))
