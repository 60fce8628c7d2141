"""The simulated air-floating robot: full nonlinear free-floating dynamics from Pinocchio.

No gravity and no external wrench act; the appendage's passive joint carries the spring-damper
torque of eq. (5), τ_f = −K_f φ_f − D_f φ̇_f. The manipulator is velocity-commanded and realised
as a *prescribed joint acceleration*: the base and appendage accelerations follow from eq. (4),
and the torque the servos need is computed. The state is integrated with classical RK4 on the
configuration manifold (``pin.integrate``), aligned with the control period so that the
piecewise-constant servo acceleration is smooth inside every step.
"""

from __future__ import annotations

import inspect
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from spacebot._jit import clipped, jit
from spacebot.dynamics import cholesky_solve_in_place, symmetrize_upper
from spacebot.model.robot import SpaceRobot
from spacebot.sim.config import ServoConfig


class StepResult(NamedTuple):
    """What one control period did: the servo torques (RK4-weighted mean over the period) [N m]."""

    tau_m: np.ndarray


@jit
def solve_free(
    H: np.ndarray,
    c: np.ndarray,
    free: np.ndarray,
    tau_free: np.ndarray,
    known: np.ndarray,
    a_known: np.ndarray,
    a: np.ndarray,
) -> None:
    """Eq. (4) with known accelerations on the joints ``known`` and known torques on ``free``.

    H_ff a_f = τ_f − c_f − H_fk a_k for the free accelerations; writes the full acceleration into
    ``a``. H must be symmetric (:func:`symmetrize_upper`).
    """
    nf, nk = len(free), len(known)
    A = np.empty((nf, nf))
    x = np.empty((nf, 1))  # the right-hand side, then the free accelerations
    for i in range(nf):
        r = tau_free[i] - c[free[i]]
        for j in range(nk):
            r -= H[free[i], known[j]] * a_known[j]
        x[i, 0] = r
        for j in range(nf):
            A[i, j] = H[free[i], free[j]]
    cholesky_solve_in_place(A, x)
    for j in range(nk):
        a[known[j]] = a_known[j]
    for i in range(nf):
        a[free[i]] = x[i, 0]


@jit
def prescribed_accelerations(
    H: np.ndarray,
    c: np.ndarray,
    tau_passive: np.ndarray,
    n_base: int,
    app: np.ndarray,
    arm: np.ndarray,
    a_m: np.ndarray,
    torque_limit: float,
    a: np.ndarray,
    tau_m: np.ndarray,
) -> None:
    """Eq. (4) for a prescribed arm acceleration ``a_m``: zero wrench on the base, eq. (5) on the appendage.

    Writes the full acceleration ``a`` and the arm torques ``tau_m`` = H_m a + c_m. Arm joints
    whose torque would exceed ``torque_limit`` become torque-driven at the limit, and their
    accelerations follow from the dynamics too. H: CRBA's upper triangle (symmetrized here).
    """
    symmetrize_upper(H)
    nb, nf, nm = n_base, len(app), len(arm)
    free = np.empty(nb + nf + nm, dtype=np.int64)
    tau_free = np.zeros(nb + nf + nm)
    for i in range(nb):
        free[i] = i
    for i in range(nf):
        free[nb + i] = app[i]
        tau_free[nb + i] = tau_passive[i]
    n_free = nb + nf
    solve_free(H, c, free[:n_free], tau_free[:n_free], arm, a_m, a)
    n_sat = 0
    arm_torques(H, c, arm, a, tau_m)
    for i in range(nm):
        if abs(tau_m[i]) > torque_limit:
            n_sat += 1
    if n_sat == 0:
        return
    known = np.empty(nm - n_sat, dtype=np.int64)
    a_known = np.empty(nm - n_sat)
    n_known = 0
    for i in range(nm):
        if abs(tau_m[i]) > torque_limit:
            free[n_free] = arm[i]
            tau_free[n_free] = clipped(tau_m[i], torque_limit)
            n_free += 1
        else:
            known[n_known] = arm[i]
            a_known[n_known] = a_m[i]
            n_known += 1
    solve_free(H, c, free[:n_free], tau_free[:n_free], known, a_known, a)
    arm_torques(H, c, arm, a, tau_m)


@jit
def arm_torques(H: np.ndarray, c: np.ndarray, arm: np.ndarray, a: np.ndarray, tau_m: np.ndarray) -> None:
    """The arm rows of eq. (4): τ_m = H_m a + c_m, written into ``tau_m``."""
    for i in range(len(arm)):
        t = c[arm[i]]
        for j in range(len(a)):
            t += H[arm[i], j] * a[j]
        tau_m[i] = t


RK4_ADVANCE = (0.5, 0.5, 1.0)
"""Classical RK4: stages 2-4 start at (q, v) + advance · h · (v, a) of the stage before."""
RK4_WEIGHTS = (1.0 / 6.0, 2.0 / 6.0, 2.0 / 6.0, 1.0 / 6.0)
"""Classical RK4: each stage's share of the step."""


@jit
def servo_targets(
    qdot_m_cmd: np.ndarray, rate_limit: float, v: np.ndarray, arm: np.ndarray, dt: float, servo: np.ndarray
) -> None:
    """Starts the period's servo record ``servo`` (3 × n_arm): the ideal servo's acceleration
    a_m = (φ̇_m^d − φ̇_m) / Δt, which reaches the command at the end of the period, the held command
    φ̇_m^d bounded to ``rate_limit`` (NaN passes through: the loop then stops), and a zero mean τ_m."""
    if len(qdot_m_cmd) != len(arm):
        raise ValueError("servo_targets: the command needs one rate per arm joint")
    for i in range(len(arm)):
        cmd = clipped(qdot_m_cmd[i], rate_limit)
        servo[0, i] = (cmd - v[arm[i]]) / dt
        servo[1, i] = cmd
        servo[2, i] = 0.0


@jit
def rk4_stage(
    stage: int,
    H: np.ndarray,
    c: np.ndarray,
    q: np.ndarray,
    v: np.ndarray,
    v_next: np.ndarray,
    dq_next: np.ndarray,
    servo: np.ndarray,
    rk4: np.ndarray,
    h: float,
    tau_share: float,
    lag_time_constant_s: float,
    spring_damper: np.ndarray,
    app_q: np.ndarray,
    app: np.ndarray,
    arm: np.ndarray,
    torque_limit: float,
) -> None:
    """Stage ``stage`` (0-3) of classical RK4 at the stage state (q, v), with H = CRBA(q) and c = NLE(q, v).

    ``servo`` holds the period's a_m, φ̇_m^d and mean τ_m (:func:`servo_targets`). The arm acceleration is
    a_m as given (the ideal servo's constant acceleration) or, for the lag servo (T > 0),
    (φ̇_m^d − φ̇_m) / T written into it; the rest follows from eq. (4)-(5)
    (:func:`prescribed_accelerations`), with K_f and D_f the rows of ``spring_damper``.

    ``rk4`` (3 × nv) holds the step's start velocity v_0 and the sums h Σ w_i v_i, h Σ w_i a_i:
    stage 0 takes v as v_0 and starts the sums. Stages 0-2 write the next stage's start,
    v_next = v_0 + advance · h · a and dq_next = advance · h · v (:data:`RK4_ADVANCE`); stage 3
    writes the step's end, v_next = v_0 + h Σ w_i a_i and dq_next = h Σ w_i v_i. Each stage adds
    ``tau_share`` · w_i · τ_m to the mean τ_m (``tau_share`` = 1 / steps per period).
    """
    nm, nv = len(arm), len(v)
    a_m, cmd, tau_m_mean = servo[0], servo[1], servo[2]
    v_start, sum_dq, sum_dv = rk4[0], rk4[1], rk4[2]
    w = RK4_WEIGHTS[stage]
    if stage == 0:
        for i in range(nv):
            v_start[i] = v[i]
            sum_dq[i] = 0.0
            sum_dv[i] = 0.0
    if lag_time_constant_s > 0.0:
        for i in range(nm):
            a_m[i] = (cmd[i] - v[arm[i]]) / lag_time_constant_s
    tau_passive = np.empty(len(app))
    for i in range(len(app)):
        tau_passive[i] = -spring_damper[0, i] * q[app_q[i]] - spring_damper[1, i] * v[app[i]]  # eq. (5)
    a = np.empty(nv)
    tau_m = np.empty(nm)
    prescribed_accelerations(H, c, tau_passive, nv - nm - len(app), app, arm, a_m, torque_limit, a, tau_m)
    for i in range(nv):
        sum_dq[i] += w * h * v[i]
        sum_dv[i] += w * h * a[i]
    for i in range(nm):
        tau_m_mean[i] += tau_share * w * tau_m[i]
    if stage < 3:
        advance = RK4_ADVANCE[stage]
        for i in range(nv):
            v_next[i] = v_start[i] + advance * h * a[i]
            dq_next[i] = advance * h * v[i]
    else:
        for i in range(nv):
            v_next[i] = v_start[i] + sum_dv[i]
            dq_next[i] = sum_dq[i]


_STAGE_CONSTANTS = tuple(inspect.signature(rk4_stage).parameters)[7:]
"""The names of :func:`rk4_stage`'s arguments after (stage, H, c, q, v, v_next, dq_next), in order."""


class Plant:
    """State (q, v) of the robot and its integrator.

    Args:
        robot: the robot (its model is used as the plant; the controller has its own copy).
        servo: how commanded joint rates become joint accelerations.
        control_period_s: Δt of the control loop.
        substeps: RK4 steps per control period.
    """

    def __init__(self, robot: SpaceRobot, servo: ServoConfig, control_period_s: float, substeps: int = 1) -> None:
        self.robot, self.servo = robot, servo
        self.model, self.data = robot.model, robot.model.createData()
        self.dt, self.substeps = control_period_s, substeps
        self.q = robot.initial_configuration()
        self.v = np.zeros(self.model.nv)
        self._n_base = robot.n_base
        self._arm = robot.arm_v  # prescribed accelerations
        self._app = robot.app_v  # accelerations that follow, with the base's
        self._K, self._D = robot.stiffness, robot.damping
        self._app_q = robot.app_q
        self._lag = servo.model == "lag"
        self._limit = servo.torque_limit_nm  # inf: no limit
        nv, nm = self.model.nv, len(self._arm)
        self._v_stage = (np.empty(nv), np.empty(nv), np.empty(nv))  # v of RK4's stages 2-4
        self._dq = np.empty(nv)  # the displacement to the next stage's q
        self._servo = np.empty((3, nm))  # the period's a_m, φ̇_m^d and mean τ_m (servo_targets)
        constants: dict[str, Any] = {  # rk4_stage's arguments after the stage's own, by name
            "servo": self._servo,
            "rk4": np.empty((3, nv)),  # the step's start velocity and its two sums
            "h": control_period_s / substeps,
            "tau_share": 1.0 / substeps,
            "lag_time_constant_s": servo.time_constant_s if self._lag else 0.0,
            "spring_damper": np.vstack((self._K, self._D)),
            "app_q": self._app_q,
            "app": self._app,
            "arm": self._arm,
            "torque_limit": self._limit,
        }
        self._stage_args = tuple(constants[name] for name in _STAGE_CONSTANTS)

    def passive_torque(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Eq. (5): τ_f = −K_f φ_f − D_f φ̇_f on the appendage joints."""
        return -self._K * q[self._app_q] - self._D * v[self._app]

    def inertia(self, q: np.ndarray) -> np.ndarray:
        """H(q) of eq. (4): CRBA fills the upper triangle, the lower one is copied from it."""
        return symmetrize_upper(pin.crba(self.model, self.data, q))

    def accelerations(self, q: np.ndarray, v: np.ndarray, a_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Full acceleration and the arm torques for prescribed arm acceleration ``a_m`` (eq. 4).

        With the torque limit, joints whose torque would exceed it become torque-driven at the
        limit and their acceleration follows from the dynamics too.
        """
        a, tau_m = np.empty(self.model.nv), np.empty(len(self._arm))
        H = pin.crba(self.model, self.data, q)
        c = pin.nonLinearEffects(self.model, self.data, q, v)
        prescribed_accelerations(
            H, c, self.passive_torque(q, v), self._n_base, self._app, self._arm, a_m, self._limit, a, tau_m
        )
        return a, tau_m

    def step(self, qdot_m_cmd: np.ndarray) -> StepResult:
        """Advance one control period with the commanded arm rates held (zero-order hold).

        Classical RK4 on the manifold, ``substeps`` steps of h = Δt / substeps: each of the four
        stages evaluates H (CRBA) and c (NLE) at its state and :func:`rk4_stage` does the algebra.
        """
        model, data, q, v, dq, args = self.model, self.data, self.q, self.v, self._dq, self._stage_args
        crba, nle, integrate, stage = pin.crba, pin.nonLinearEffects, pin.integrate, rk4_stage
        v2, v3, v4 = self._v_stage
        servo_targets(qdot_m_cmd, self.servo.rate_limit_radps, v, self._arm, self.dt, self._servo)
        for _ in range(self.substeps):
            v_end = np.empty(len(v))
            stage(0, crba(model, data, q), nle(model, data, q, v), q, v, v2, dq, *args)
            q2 = integrate(model, q, dq)
            stage(1, crba(model, data, q2), nle(model, data, q2, v2), q2, v2, v3, dq, *args)
            q3 = integrate(model, q, dq)
            stage(2, crba(model, data, q3), nle(model, data, q3, v3), q3, v3, v4, dq, *args)
            q4 = integrate(model, q, dq)
            stage(3, crba(model, data, q4), nle(model, data, q4, v4), q4, v4, v_end, dq, *args)
            q, v = integrate(model, q, dq), v_end
        self.q, self.v = q, v
        return StepResult(self._servo[2].copy())
