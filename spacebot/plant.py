"""The simulated air-floating robot: full nonlinear free-floating dynamics from Pinocchio.

No gravity and no external wrench act; the appendage's passive joint carries the spring-damper
torque of eq. (5), τ_f = −K_f φ_f − D_f φ̇_f. The manipulator is velocity-commanded and realised
as a *prescribed joint acceleration*: the base and appendage accelerations follow from eq. (4),
and the torque the servos need is computed. The state is integrated with classical RK4 on the
configuration manifold (``pin.integrate``), aligned with the control period so that the
piecewise-constant servo acceleration is smooth inside every step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from spacebot.config import ServoConfig
from spacebot.robot import SpaceRobot


@dataclass(frozen=True)
class StepResult:
    """What one control period did: the servo torques (RK4-weighted mean over the period) [N m]."""

    tau_m: np.ndarray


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

    def passive_torque(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Eq. (5): τ_f = −K_f φ_f − D_f φ̇_f on the appendage joints."""
        r = self.robot
        return -self._K * q[r.app_q] - self._D * v[r.app_v]

    def accelerations(self, q: np.ndarray, v: np.ndarray, a_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Full acceleration and the arm torques for prescribed arm acceleration ``a_m`` (eq. 4).

        With the torque limit, joints whose torque would exceed it become torque-driven at the
        limit and their acceleration follows from the dynamics too.
        """
        H = pin.crba(self.model, self.data, q)
        H = np.triu(H) + np.triu(H, 1).T
        c = pin.nonLinearEffects(self.model, self.data, q, v)
        a, tau_m = self._solve(H, c, q, v, a_m, np.zeros(len(a_m), dtype=bool))
        limit = self.servo.torque_limit_nm
        if np.isfinite(limit) and np.any(np.abs(tau_m) > limit):
            a, tau_m = self._solve(H, c, q, v, a_m, np.abs(tau_m) > limit, np.clip(tau_m, -limit, limit))
        return a, tau_m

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
        tau_free[self._n_base : self._n_base + len(self.robot.app_v)] = self.passive_torque(q, v)
        if tau_sat is not None:
            tau_free[len(self._u) :] = tau_sat[saturated]
        a = np.zeros(self.model.nv)
        a[known] = a_m[~saturated]
        rhs = tau_free - c[free] - H[np.ix_(free, known)] @ a[known]
        a[free] = np.linalg.solve(H[np.ix_(free, free)], rhs)
        tau_m = H[m] @ a + c[m]
        return a, tau_m

    def _arm_acceleration(self, v: np.ndarray, cmd: np.ndarray, a_hold: np.ndarray) -> np.ndarray:
        if self.servo.model == "lag":
            return (cmd - v[self._m]) / self.servo.time_constant_s
        return a_hold

    def step(self, qdot_m_cmd: np.ndarray) -> StepResult:
        """Advance one control period with the commanded arm rates held (zero-order hold)."""
        cmd = np.clip(qdot_m_cmd, -self.servo.rate_limit_radps, self.servo.rate_limit_radps)
        # ideal servo: the constant acceleration that reaches the command at the end of the period
        a_hold = (cmd - self.v[self._m]) / self.dt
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
