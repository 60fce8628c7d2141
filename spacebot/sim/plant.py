"""The simulated air-floating robot: full nonlinear free-floating dynamics from Pinocchio.

No gravity acts, and no external wrench unless the air bearing's drift is switched on (a constant
world-frame force and torque on the base, :class:`~spacebot.sim.config.PlantConfig`); the appendage's
passive joint carries the spring-damper torque of eq. (5), τ_f = −K_f φ_f − D_f φ̇_f. The manipulator
is velocity-commanded. The ``ideal`` and ``lag`` servos are realised as a *prescribed joint
acceleration*: the base and appendage accelerations follow from eq. (4), and the torque the servos
need is computed. The ``velocity-loop`` servo drives the joints by torque, τ_m = sat(K_P e + K_I ∫e)
with e = φ̇_m^d − φ̇_m, on a plant whose arm joints carry the motor's rotor inertia (Pinocchio's
``armature``); the accelerations are Pinocchio's forward dynamics (ABA), and ∫e is plant state.

The state is integrated with classical RK4 on the configuration manifold (``pin.integrate``), aligned
with the control period so that the piecewise-constant command is smooth inside every step, in Lawson's
integrating-factor form (:class:`LinearFlow`). Plain RK4 damps a lightly damped mode by about (ωh)⁵/144 of
its own (a 77 Hz mode, one step per 2 ms: 0.6 %, more than a steel strip's own damping). So the appendage's
fast modes on a fixed base, M_c φ̈_f = −K φ_f − D φ̇_f restricted to the modes RK4 would damp wrongly, are
integrated exactly by their matrix exponential, and RK4 integrates what remains (the slow modes, the coupling
with the base and the arm, the nonlinear terms): each mode keeps its physical damping, with one RK4 step per
control period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin
import scipy.linalg

from spacebot.model.robot import SpaceRobot, index_slice
from spacebot.sim.plant_config import PlantConfig, ServoConfig


class StepResult(NamedTuple):
    """What one control period did: the servo torques (RK4-weighted mean over the period) [N m]."""

    tau_m: np.ndarray


def solve_spd(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A⁻¹ b for a symmetric positive-definite A, by Cholesky (``scipy.linalg.cho_factor``, ``cho_solve``).

    LinAlgError when A is not positive definite, or A or b holds a non-finite value (a state gone
    non-finite inside the period, which the loop reports as a divergence).
    """
    if not (np.isfinite(A).all() and np.isfinite(b).all()):
        raise np.linalg.LinAlgError("the system is not finite, so the matrix is not positive definite")
    return scipy.linalg.cho_solve(scipy.linalg.cho_factor(A), b)


def free_accelerations(
    model: pin.Model,
    data: pin.Data,
    q: np.ndarray,
    v: np.ndarray,
    H_ff: np.ndarray,
    free: np.ndarray | slice,
    tau_free: np.ndarray,
    known: np.ndarray | slice,
    a_known: np.ndarray,
) -> np.ndarray:
    """Eq. (4) with known accelerations ``a_known`` on the joints ``known`` and known torques ``tau_free``
    on the joints ``free``: the full acceleration a, whose free part solves

        H_ff a_f = τ_f − (c_f + H_fk a_k),

    the bracket being the free joints' torques of RNEA(q, v, a) with a_f = 0. ``H_ff``: the free
    joints' block of H = CRBA(q).
    """
    a = np.zeros(model.nv)
    a[known] = a_known
    a[free] = solve_spd(H_ff, tau_free - pin.rnea(model, data, q, v, a)[free])
    return a


def _block(idx: np.ndarray | slice) -> tuple[slice, slice] | tuple[np.ndarray, ...]:
    """The index of the square block of H on the joints ``idx`` (a view where ``idx`` is a slice)."""
    return (idx, idx) if isinstance(idx, slice) else np.ix_(idx, idx)


def nominal_arm_inertia(robot: SpaceRobot, q: np.ndarray | None = None) -> np.ndarray:
    """The inertia each arm joint moves [kg m²]: the arm diagonal of Ĥ (eq. 7: the base free, the other
    joints held) at ``q`` (the initial configuration by default), armature included when the model has it.

    It is the J of the velocity loop's design (:func:`velocity_loop_gains`): what joint i accelerates
    against when its servo acts and the other servos hold their joints.
    """
    q = robot.initial_configuration() if q is None else q
    H = pin.crba(robot.model, robot.model.createData(), q)
    H = np.triu(H) + np.triu(H, 1).T
    nb, r = robot.n_base, robot.joint_v
    H_bc = H[:nb, r]
    H_hat = H[np.ix_(r, r)] - H_bc.T @ np.linalg.solve(H[:nb, :nb], H_bc)  # eq. (7)
    return np.diag(H_hat)[: robot.n_arm].copy()


def velocity_loop_gains(servo: ServoConfig, inertia_kg_m2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K_P [N m s/rad], K_I [N m/rad]) of the PI velocity loop on joints of inertia J = ``inertia_kg_m2``.

    A joint J φ̈ = K_P e + K_I ∫e, e = φ̇^d − φ̇, has the closed loop φ̇ / φ̇^d = (K_P s + K_I) / (J s² +
    K_P s + K_I); its poles are placed at the natural frequency ω = 2π ``bandwidth_hz`` with the damping
    ratio ζ = ``loop_damping_ratio``: K_P = 2 ζ ω J, K_I = ω² J.
    """
    omega = 2.0 * math.pi * servo.bandwidth_hz
    J = np.asarray(inertia_kg_m2, dtype=float)
    return 2.0 * servo.loop_damping_ratio * omega * J, omega**2 * J


def logged_servo_integral(phi_m: np.ndarray, cmd: np.ndarray, control_period_s: float) -> np.ndarray:
    """The velocity loop's ∫e at each logged instant, from the log alone: ∫(φ̇_m^d − φ̇_m) dt = Σ_j φ̇_m^d(j) Δt
    − (φ_m(t_k) − φ_m(0)), rows k = 0 … N−1 of the (N, n_arm) angles ``phi_m`` and held (rate-limited)
    commands ``cmd``. RK4 integrates ∫e and φ_m with the same stage rates, so this is the plant's own value to
    round-off while the torque stays inside its limit (the anti-windup changes ∫e only at the limit)."""
    phi_m, cmd = np.asarray(phi_m, dtype=float), np.asarray(cmd, dtype=float)
    held = np.vstack([np.zeros((1, cmd.shape[1])), np.cumsum(cmd[:-1], axis=0) * control_period_s])
    return held - (phi_m - phi_m[0])


RK4_DAMPING_TOLERANCE = 0.01
"""The largest share of a mode's damping ratio that plain RK4 may add or take away before the mode is handed to
the exact flow (:class:`LinearFlow`)."""


def rk4_damping_ratio(omega_radps: float, zeta: float, h: float) -> float:
    """The damping ratio that one classical RK4 step of ``h`` gives the mode ẍ + 2ζω ẋ + ω² x = 0: from the
    step's amplification z = R(λh), R(x) = 1 + x + x²/2 + x³/6 + x⁴/24, as −Re s / |s|, s = log(z) / h."""
    lam = complex(-zeta * omega_radps, omega_radps * math.sqrt(max(1.0 - zeta * zeta, 0.0)))
    x = lam * h
    z = 1.0 + x + x * x / 2.0 + x**3 / 6.0 + x**4 / 24.0
    if z == 0.0:
        return 1.0
    s = np.log(z) / h
    return float(-s.real / abs(s))


@dataclass(frozen=True)
class LinearFlow:
    """The fast part of the appendage's linear dynamics on a fixed base, integrated exactly (Lawson's RK4).

    On a fixed base the appendage is M_c φ̈_f + D φ̇_f + K φ_f = 0 (M_c its fixed-base inertia, K and D of
    eq. 5), with the modes Φ of (K, M_c). The modes that plain RK4 would damp wrongly, by more than
    :data:`RK4_DAMPING_TOLERANCE` of their own damping ratio (:func:`rk4_damping_ratio`), are the fast set F;
    with K_F = M_c Φ_F Λ_F Φ_Fᵀ M_c and D_F = M_c Φ_F (Φ_Fᵀ D Φ_F) Φ_Fᵀ M_c, and u = (φ_f, φ̇_f),

        u' = L u,   L = [[0, I], [−M_c⁻¹ K_F, −M_c⁻¹ D_F]],

    is integrated exactly by e^{L h}; RK4 integrates what remains of the plant's φ̈_f, r = φ̈_f + M_c⁻¹ (K_F φ_f +
    D_F φ̇_f), and everything else. Without a fast mode (the paper's one virtual joint at 0.7 Hz) L is the
    kinematics u' = (φ̇_f, 0) alone, and the step is plain RK4's to round-off.

    Attributes:
        step, half_step: e^{L h} and e^{L h/2}, 2n × 2n.
        gain: M_c⁻¹ [K_F D_F], n × 2n.
        fast_modes: the indices (ascending frequency) of the modes in F.
    """

    step: np.ndarray
    half_step: np.ndarray
    gain: np.ndarray
    fast_modes: tuple[int, ...] = ()

    @classmethod
    def of(cls, robot: SpaceRobot, h: float) -> LinearFlow:
        """The flow of ``robot``'s appendage over a step of ``h`` [s]."""
        n = robot.n_app
        M, K, D = robot.fixed_base_appendage_inertia(), robot.stiffness_matrix, robot.damping_matrix
        lam, phi = scipy.linalg.eigh(K, M)
        omega = np.sqrt(lam)
        zeta = np.diag(phi.T @ D @ phi) / (2.0 * omega)
        fast = [
            i
            for i in range(n)
            if abs(rk4_damping_ratio(omega[i], min(zeta[i], 0.999), h) - zeta[i]) > RK4_DAMPING_TOLERANCE * zeta[i]
        ]
        left = M @ phi[:, fast]
        K_fast = left @ np.diag(lam[fast]) @ left.T
        D_fast = left @ (phi[:, fast].T @ D @ phi[:, fast]) @ left.T
        gain = np.linalg.solve(M, np.hstack([K_fast, D_fast]))
        L = np.block([[np.zeros((n, n)), np.eye(n)], [-gain]])
        return cls(scipy.linalg.expm(L * h), scipy.linalg.expm(L * (0.5 * h)), gain, tuple(fast))

    def remainder(self, a_f: np.ndarray, u: np.ndarray) -> np.ndarray:
        """r = φ̈_f + M_c⁻¹ (K_F φ_f + D_F φ̇_f): what the exact flow leaves to RK4."""
        return a_f + self.gain @ u


class Plant:
    """State (q, v) of the robot and its integrator.

    Args:
        robot: the robot (its model is used as the plant; the controller has its own copy). With the
            velocity-loop servo the plant runs on a copy whose arm joints carry the armature n² J_rotor
            (:meth:`~spacebot.model.robot.SpaceRobot.with_arm_armature`; ``robot`` is not changed): then
            :attr:`robot` is that copy.
        servo: how commanded joint rates become joint accelerations.
        control_period_s: Δt of the control loop.
        substeps: RK4 steps per control period.
        drift: the constant force and torque on the base (``base_force_n``, ``base_torque_nm`` of a
            :class:`~spacebot.sim.config.PlantConfig`); None: none.

    Attributes:
        q, v: the state; ``servo_integral``: ∫e of the velocity loop per arm joint [rad] (zero for the others).
        gains: (K_P, K_I) of the velocity loop (:func:`velocity_loop_gains` on :func:`nominal_arm_inertia`),
            None for the other servos.
    """

    def __init__(
        self,
        robot: SpaceRobot,
        servo: ServoConfig,
        control_period_s: float,
        substeps: int = 1,
        drift: PlantConfig | None = None,
    ) -> None:
        self.velocity_loop = servo.model == "velocity-loop"
        drives = robot.arm_drives if self.velocity_loop else ()
        if self.velocity_loop:
            armature = np.array([d.armature_kg_m2 for d in drives]) if drives else servo.armature_kg_m2
            robot = robot.with_arm_armature(armature)
        self.robot, self.servo = robot, servo
        self.model, self.data = robot.model, robot.model.createData()
        self.dt, self.substeps = control_period_s, substeps
        self.q = robot.initial_configuration()
        self.v = np.zeros(self.model.nv)
        self.servo_integral = np.zeros(robot.n_arm)
        self.gains = velocity_loop_gains(servo, nominal_arm_inertia(robot)) if self.velocity_loop else None
        # per arm joint: the robot's drives where it names them (the velocity loop), else the config's motor
        torque, rate = (
            np.full(robot.n_arm, servo.joint_torque_limit_nm),
            np.full(robot.n_arm, servo.joint_rate_limit_radps),
        )
        if drives:
            torque = np.minimum(servo.torque_limit_nm, [d.torque_limit_nm for d in drives])
            rate = np.minimum(servo.rate_limit_radps, [d.rate_limit_radps for d in drives])
        self.torque_limit_nm, self.rate_limit_radps = torque, rate
        self.base_force_n = np.array(drift.base_force_n if drift is not None else (0.0, 0.0, 0.0))
        self.base_torque_nm = np.array(drift.base_torque_nm if drift is not None else (0.0, 0.0, 0.0))
        self._drift = bool(np.any(self.base_force_n) or np.any(self.base_torque_nm))
        self._arm_idx = robot.arm_v  # prescribed accelerations
        # the base's and the appendage's accelerations follow from eq. (4): zero wrench on the base, eq. (5)
        self._free_idx = np.concatenate([np.arange(robot.n_base), robot.app_v])
        # as slices where contiguous (the paper's robots: [base, appendage] then the arm), so that the
        # per-stage indexing takes views, not copies
        self._arm, self._free = index_slice(self._arm_idx), index_slice(self._free_idx)
        self._free_block = _block(self._free)  # H_ff of eq. (4) in H
        self._tau_free = np.zeros(len(self._free_idx))  # the base's zero wrench, then eq. (5) (set per stage)
        self._K, self._D = robot.stiffness_matrix, robot.damping_matrix
        self._app_q, self._app_v = index_slice(robot.app_q), index_slice(robot.app_v)  # views where contiguous
        self.flow = LinearFlow.of(robot, control_period_s / substeps)

    def passive_torque(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Eq. (5): τ_f = −K φ_f − D φ̇_f on the appendage joints (K, D: the robot's matrices)."""
        return -self._K @ q[self._app_q] - self._D @ v[self._app_v]

    def base_wrench(self, q: np.ndarray) -> np.ndarray:
        """The generalized force of the drift on the base joint at ``q``: the world-frame force F and torque
        T in the base's own axes, [Rᵀ F; Rᵀ T] for the free-flyer, [(R₂ᵀ F)_xy; T_z] for the planar root
        (Pinocchio's base velocity and force are in the base frame). Zero without drift."""
        n_base = self.robot.n_base
        if not self._drift:
            return np.zeros(n_base)
        F, T = self.base_force_n, self.base_torque_nm
        if self.robot.root == "planar":
            c, s = q[2], q[3]
            return np.array([c * F[0] + s * F[1], -s * F[0] + c * F[1], T[2]])
        R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
        return np.concatenate([R.T @ F, R.T @ T])

    def servo_torque(self, v: np.ndarray, integral: np.ndarray, cmd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The velocity loop: (τ_m, d∫e/dt) at velocity v with the integral ∫e, for the held command.

        τ_m = sat(u), u = K_P e + K_I ∫e, e = φ̇_m^d − φ̇_m, saturated at the joint's torque limit; the
        integral's rate is e + (sat(u) − u) / K_P, back-calculation anti-windup with the tracking time
        K_P / K_I (the integral stops growing while the torque is held at the limit).
        """
        assert self.gains is not None
        K_P, K_I = self.gains
        e = cmd - v[self._arm]
        u = K_P * e + K_I * integral
        limit = self.torque_limit_nm
        tau = np.clip(u, -limit, limit)
        return tau, e + (tau - u) / K_P

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau_m: np.ndarray) -> np.ndarray:
        """The full acceleration for arm torques ``tau_m``: Pinocchio's ABA (armature included) with the base's
        wrench (zero, or the drift) and eq. (5) on the appendage."""
        tau = np.zeros(self.model.nv)
        tau[: self.robot.n_base] = self.base_wrench(q)
        tau[self._arm] = tau_m
        tau[self._app_v] = self.passive_torque(q, v)
        return np.array(pin.aba(self.model, self.data, q, v, tau))

    def accelerations(self, q: np.ndarray, v: np.ndarray, a_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Full acceleration and the arm torques for prescribed arm acceleration ``a_m`` (eq. 4).

        No wrench on the base, eq. (5) on the appendage (:func:`free_accelerations`); the arm torques
        are those of inverse dynamics, τ_m = H_m a + c_m. With the torque limit, joints whose torque
        would exceed it become torque-driven at the limit and their acceleration follows from the
        dynamics too, repeated until no other joint's torque exceeds it.
        """
        model, data, arm, free, tau_free = self.model, self.data, self._arm, self._free, self._tau_free
        H = pin.crba(model, data, q)  # whole (both triangles), a new array
        tau_free[: self.robot.n_base] = self.base_wrench(q)  # zero without the drift
        tau_free[self.robot.n_base :] = self.passive_torque(q, v)
        a = free_accelerations(model, data, q, v, H[self._free_block], free, tau_free, arm, a_m)
        tau_m = pin.rnea(model, data, q, v, a)[arm]
        limit = self.torque_limit_nm
        if np.any(np.abs(tau_m) > limit):
            arm_idx = self._arm_idx
            saturated, tau_sat = np.zeros(len(arm_idx), dtype=bool), np.zeros(len(arm_idx))
            while True:  # a joint held at its limit can push another past it: until none is new
                new = ~saturated & (np.abs(tau_m) > limit)
                if not new.any():
                    break
                tau_sat[new] = np.clip(tau_m[new], -limit[new], limit[new])
                saturated |= new
                driven = np.concatenate([self._free_idx, arm_idx[saturated]])
                tau_driven = np.concatenate([tau_free, tau_sat[saturated]])
                H_dd = H[np.ix_(driven, driven)]
                known = ~saturated
                a = free_accelerations(model, data, q, v, H_dd, driven, tau_driven, arm_idx[known], a_m[known])
                tau_m = pin.rnea(model, data, q, v, a)[arm]
        return a, tau_m

    def _gather(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """u = (φ_f, φ̇_f) of the state (q, v)."""
        return np.concatenate([q[self._app_q], v[self._app_v]])

    def _scatter(self, u: np.ndarray, v: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(v, q) with their appendage entries replaced by u = (φ_f, φ̇_f)."""
        n = self.robot.n_app
        v, q = v.copy(), q.copy()
        q[self._app_q], v[self._app_v] = u[:n], u[n:]
        return v, q

    def _stage(
        self, stage: int, v: np.ndarray, q: np.ndarray, u: np.ndarray, h: float, r: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Lawson's RK4 stages 2-4: RK4's (v, q) everywhere but on the appendage, where u_2 = E½ (u + h/2 [0; r_1]),
        u_3 = E½ u + h/2 [0; r_2], u_4 = E u + h E½ [0; r_3] (E = e^{L h}, E½ = e^{L h/2}, r the last stage's
        remainder)."""
        flow, n = self.flow, self.robot.n_app
        lifted = np.concatenate([np.zeros(n), r])
        if stage == 2:
            u_stage = flow.half_step @ (u + 0.5 * h * lifted)
        elif stage == 3:
            u_stage = flow.half_step @ u + 0.5 * h * lifted
        else:
            u_stage = flow.step @ u + h * (flow.half_step @ lifted)
        return self._scatter(u_stage, v, q)

    def _end(
        self, v: np.ndarray, q: np.ndarray, u: np.ndarray, h: float, r: tuple[np.ndarray, ...]
    ) -> tuple[np.ndarray, np.ndarray]:
        """The step's end: RK4's (v, q), the appendage u_next = E u + h/6 (E [0; r_1] + 2 E½ [0; r_2 + r_3] + [0; r_4])."""
        flow, zeros = self.flow, np.zeros(self.robot.n_app)
        lifted = [np.concatenate([zeros, ri]) for ri in r]
        u_next = flow.step @ (u + h / 6.0 * lifted[0]) + h / 3.0 * (flow.half_step @ (lifted[1] + lifted[2]))
        u_next += h / 6.0 * lifted[3]
        return self._scatter(u_next, v, q)

    def arm_acceleration(self, v: np.ndarray, cmd: np.ndarray, a_hold: np.ndarray) -> np.ndarray:
        """φ̈_m the servo gives at velocity v for the held command ``cmd``: the ideal servo's constant
        ``a_hold``, or the lag servo's first-order response (φ̇_m^d − φ̇_m) / T."""
        if self.servo.model == "lag":
            return (cmd - v[self._arm]) / self.servo.time_constant_s
        return a_hold

    def step(self, qdot_m_cmd: np.ndarray) -> StepResult:
        """Advance one control period with the commanded arm rates held (zero-order hold).

        The command is bounded by the servo's rate limit (NaN passes through: the loop then stops);
        the ideal servo's acceleration (φ̇_m^d − φ̇_m) / Δt reaches it at the end of the period.
        Classical RK4 on the manifold (``pin.integrate``), ``substeps`` steps of h = Δt / substeps;
        the torques are the steps' RK4-weighted mean.
        """
        if len(qdot_m_cmd) != len(self._arm_idx):
            raise ValueError(
                f"step: the command needs one rate per arm joint ({len(self._arm_idx)}), got {len(qdot_m_cmd)}"
            )
        model, q, v, h = self.model, self.q, self.v, self.dt / self.substeps
        limit = self.rate_limit_radps
        cmd = np.clip(qdot_m_cmd, -limit, limit)
        if self.velocity_loop:
            return self._step_velocity_loop(cmd)
        a_hold = (cmd - v[self._arm]) / self.dt
        tau_sum = np.zeros(len(self._arm_idx))
        for _ in range(self.substeps):
            u = self._gather(q, v)
            a1, tau1 = self.accelerations(q, v, self.arm_acceleration(v, cmd, a_hold))
            r1 = self.flow.remainder(a1[self._app_v], u)
            v2, q2 = self._stage(2, v + 0.5 * h * a1, pin.integrate(model, q, 0.5 * h * v), u, h, r1)
            a2, tau2 = self.accelerations(q2, v2, self.arm_acceleration(v2, cmd, a_hold))
            r2 = self.flow.remainder(a2[self._app_v], self._gather(q2, v2))
            v3, q3 = self._stage(3, v + 0.5 * h * a2, pin.integrate(model, q, 0.5 * h * v2), u, h, r2)
            a3, tau3 = self.accelerations(q3, v3, self.arm_acceleration(v3, cmd, a_hold))
            r3 = self.flow.remainder(a3[self._app_v], self._gather(q3, v3))
            v4, q4 = self._stage(4, v + h * a3, pin.integrate(model, q, h * v3), u, h, r3)
            a4, tau4 = self.accelerations(q4, v4, self.arm_acceleration(v4, cmd, a_hold))
            r4 = self.flow.remainder(a4[self._app_v], self._gather(q4, v4))
            q_next = pin.integrate(model, q, h / 6.0 * (v + 2.0 * (v2 + v3) + v4))
            v, q = self._end(v + h / 6.0 * (a1 + 2.0 * (a2 + a3) + a4), q_next, u, h, (r1, r2, r3, r4))
            tau_sum += (tau1 + 2.0 * (tau2 + tau3) + tau4) / 6.0
        self.q, self.v = q, v
        return StepResult(tau_sum / self.substeps)

    def _step_velocity_loop(self, cmd: np.ndarray) -> StepResult:
        """:meth:`step` for the velocity-loop servo: RK4 on (q, v, ∫e), the torques of :meth:`servo_torque`,
        the accelerations of :meth:`forward_dynamics`."""
        model, q, v, z, h = self.model, self.q, self.v, self.servo_integral, self.dt / self.substeps
        tau_sum = np.zeros(len(self._arm_idx))
        for _ in range(self.substeps):
            u = self._gather(q, v)
            tau1, z1 = self.servo_torque(v, z, cmd)
            a1 = self.forward_dynamics(q, v, tau1)
            r1 = self.flow.remainder(a1[self._app_v], u)
            v2, q2 = self._stage(2, v + 0.5 * h * a1, pin.integrate(model, q, 0.5 * h * v), u, h, r1)
            tau2, z2 = self.servo_torque(v2, z + 0.5 * h * z1, cmd)
            a2 = self.forward_dynamics(q2, v2, tau2)
            r2 = self.flow.remainder(a2[self._app_v], self._gather(q2, v2))
            v3, q3 = self._stage(3, v + 0.5 * h * a2, pin.integrate(model, q, 0.5 * h * v2), u, h, r2)
            tau3, z3 = self.servo_torque(v3, z + 0.5 * h * z2, cmd)
            a3 = self.forward_dynamics(q3, v3, tau3)
            r3 = self.flow.remainder(a3[self._app_v], self._gather(q3, v3))
            v4, q4 = self._stage(4, v + h * a3, pin.integrate(model, q, h * v3), u, h, r3)
            tau4, z4 = self.servo_torque(v4, z + h * z3, cmd)
            a4 = self.forward_dynamics(q4, v4, tau4)
            r4 = self.flow.remainder(a4[self._app_v], self._gather(q4, v4))
            q_next = pin.integrate(model, q, h / 6.0 * (v + 2.0 * (v2 + v3) + v4))
            v, q = self._end(v + h / 6.0 * (a1 + 2.0 * (a2 + a3) + a4), q_next, u, h, (r1, r2, r3, r4))
            z = z + h / 6.0 * (z1 + 2.0 * (z2 + z3) + z4)
            tau_sum += (tau1 + 2.0 * (tau2 + tau3) + tau4) / 6.0
        self.q, self.v, self.servo_integral = q, v, z
        return StepResult(tau_sum / self.substeps)
