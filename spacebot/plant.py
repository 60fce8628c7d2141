"""The simulated air-floating robot: full nonlinear free-floating dynamics from Pinocchio.

No gravity and no external wrench act; the appendage's passive joint carries the spring-damper
torque of eq. (5), τ_f = −K_f φ_f − D_f φ̇_f. The manipulator is velocity-commanded and realised
as a *prescribed joint acceleration*: the base and appendage accelerations follow from eq. (4),
and the torque the servos need is computed. The state is integrated with classical RK4 on the
configuration manifold (``pin.integrate``), aligned with the control period so that the
piecewise-constant servo acceleration is smooth inside every step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv as _dposv

from spacebot.config import ServoConfig
from spacebot.robot import SpaceRobot


@dataclass(frozen=True)
class StepResult:
    """What one control period did: the servo torques (RK4-weighted mean over the period) [N m]."""

    tau_m: np.ndarray


def _index(idx: np.ndarray) -> np.ndarray | slice:
    """``idx`` as a slice when it is a contiguous ascending run (indexing then gives views), else as is."""
    if len(idx) and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx


def solve_spd(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x = A⁻¹ b for a symmetric positive-definite A: one LAPACK call (Cholesky, ``dposv``).

    Falls back to a general solve when A is not positive definite (e.g. NaN from a diverging state).
    """
    _, x, info = _dposv(A, b, lower=0)
    if info != 0:
        return np.linalg.solve(A, b)
    return x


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
        self._u = np.concatenate([np.arange(robot.n_base), robot.app_v])  # accelerations that follow
        self._m = robot.arm_v  # prescribed accelerations
        self._n_base = robot.n_base
        self._K, self._D = robot.stiffness, robot.damping
        self._app_q, self._app_v = _index(robot.app_q), _index(robot.app_v)
        # index sets of the common case (no joint at its torque limit), made once: slices (views)
        # where the joints are contiguous in v, as in the paper's robot
        u, m = _index(self._u), _index(self._m)
        self._u_ix, self._m_ix = u, m
        if isinstance(u, slice) and isinstance(m, slice):
            self._ix_uu: tuple[Any, ...] = (u, u)
            self._ix_um: tuple[Any, ...] = (u, m)
        else:
            self._ix_uu, self._ix_um = np.ix_(self._u, self._u), np.ix_(self._u, self._m)
        self._app_rows = slice(self._n_base, self._n_base + len(robot.app_v))  # appendage rows of _u
        self._lower = np.tri(self.model.nv, k=-1, dtype=bool)
        self._lag = servo.model == "lag"
        self._limit = servo.torque_limit_nm
        self._limited = math.isfinite(self._limit)
        self._rate_limited = math.isfinite(servo.rate_limit_radps)

    def passive_torque(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Eq. (5): τ_f = −K_f φ_f − D_f φ̇_f on the appendage joints."""
        return -self._K * q[self._app_q] - self._D * v[self._app_v]

    def inertia(self, q: np.ndarray) -> np.ndarray:
        """H(q) of eq. (4): CRBA fills the upper triangle, the lower one is copied from it."""
        H = pin.crba(self.model, self.data, q)
        np.copyto(H, H.T, where=self._lower)
        return H

    def accelerations(self, q: np.ndarray, v: np.ndarray, a_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Full acceleration and the arm torques for prescribed arm acceleration ``a_m`` (eq. 4).

        With the torque limit, joints whose torque would exceed it become torque-driven at the
        limit and their acceleration follows from the dynamics too.
        """
        H = self.inertia(q)
        c = pin.nonLinearEffects(self.model, self.data, q, v)
        a, tau_m = self._solve_prescribed(H, c, q, v, a_m)
        if self._limited:
            limit = self._limit
            saturated = np.abs(tau_m) > limit
            if np.any(saturated):
                a, tau_m = self._solve(H, c, q, v, a_m, saturated, np.clip(tau_m, -limit, limit))
        return a, tau_m

    def _solve_prescribed(
        self, H: np.ndarray, c: np.ndarray, q: np.ndarray, v: np.ndarray, a_m: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (4) with every arm joint at its prescribed acceleration: H_uu a_u = τ_u − c_u − H_um a_m."""
        u, m = self._u_ix, self._m_ix
        rhs = -c[u]  # τ_u − c_u with τ_u zero on the base
        rhs[self._app_rows] += self.passive_torque(q, v)
        rhs -= H[self._ix_um] @ a_m
        a = np.empty(self.model.nv)
        a[m] = a_m
        a[u] = solve_spd(H[self._ix_uu], rhs)
        return a, H[m] @ a + c[m]

    def _solve(
        self,
        H: np.ndarray,
        c: np.ndarray,
        q: np.ndarray,
        v: np.ndarray,
        a_m: np.ndarray,
        saturated: np.ndarray,
        tau_sat: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Mixed problem: known accelerations on unsaturated arm joints, known torques elsewhere."""
        m = self._m
        known = m[~saturated]
        free = np.concatenate([self._u, m[saturated]])
        tau_free = np.zeros(len(free))
        tau_free[self._app_rows] = self.passive_torque(q, v)
        if tau_sat is not None:
            tau_free[len(self._u) :] = tau_sat[saturated]
        a = np.zeros(self.model.nv)
        a[known] = a_m[~saturated]
        rhs = tau_free - c[free] - H[np.ix_(free, known)] @ a[known]
        a[free] = solve_spd(H[np.ix_(free, free)], rhs)
        tau_m = H[m] @ a + c[m]
        return a, tau_m

    def _arm_acceleration(self, v: np.ndarray, cmd: np.ndarray, a_hold: np.ndarray) -> np.ndarray:
        if self._lag:
            return (cmd - v[self._m_ix]) / self.servo.time_constant_s
        return a_hold

    def step(self, qdot_m_cmd: np.ndarray) -> StepResult:
        """Advance one control period with the commanded arm rates held (zero-order hold)."""
        cmd = qdot_m_cmd
        if self._rate_limited:
            cmd = np.clip(qdot_m_cmd, -self.servo.rate_limit_radps, self.servo.rate_limit_radps)
        # ideal servo: the constant acceleration that reaches the command at the end of the period
        a_hold = (cmd - self.v[self._m_ix]) / self.dt
        h = self.dt / self.substeps
        tau_sum = np.zeros(len(self._m))
        model, q, v = self.model, self.q, self.v
        for _ in range(self.substeps):
            a1, t1 = self.accelerations(q, v, self._arm_acceleration(v, cmd, a_hold))
            v2 = v + 0.5 * h * a1
            q2 = pin.integrate(model, q, 0.5 * h * v)
            a2, t2 = self.accelerations(q2, v2, self._arm_acceleration(v2, cmd, a_hold))
            v3 = v + 0.5 * h * a2
            q3 = pin.integrate(model, q, 0.5 * h * v2)
            a3, t3 = self.accelerations(q3, v3, self._arm_acceleration(v3, cmd, a_hold))
            v4 = v + h * a3
            q4 = pin.integrate(model, q, h * v3)
            a4, t4 = self.accelerations(q4, v4, self._arm_acceleration(v4, cmd, a_hold))
            q = pin.integrate(model, q, h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4))
            v = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            tau_sum += (t1 + 2.0 * t2 + 2.0 * t3 + t4) / 6.0
        self.q, self.v = q, v
        return StepResult(tau_m=tau_sum / self.substeps)
