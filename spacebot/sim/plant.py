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
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from spacebot.model.robot import SpaceRobot, index_slice
from spacebot.sim.config import ServoConfig


class StepResult(NamedTuple):
    """What one control period did: the servo torques (RK4-weighted mean over the period) [N m]."""

    tau_m: np.ndarray


def solve_spd(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A⁻¹ b for a symmetric positive-definite A, by Cholesky: LAPACK's ``dposv``, which is what
    ``scipy.linalg.solve(A, b, assume_a="pos")`` calls, without its argument checks (they cost more
    than the solve of these 7 × 7 systems, four times a step). LinAlgError when A is not positive definite.
    """
    _, x, info = lapack.dposv(A, b)
    if info != 0:
        raise np.linalg.LinAlgError(f"the matrix is not positive definite (LAPACK dposv info {info})")
    return x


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
        self._arm_idx = robot.arm_v  # prescribed accelerations
        # the base's and the appendage's accelerations follow from eq. (4): zero wrench on the base, eq. (5)
        self._free_idx = np.concatenate([np.arange(robot.n_base), robot.app_v])
        # as slices where contiguous (the paper's robots: [base, appendage] then the arm), so that the
        # per-stage indexing takes views, not copies
        self._arm, self._free = index_slice(self._arm_idx), index_slice(self._free_idx)
        self._free_block = _block(self._free)  # H_ff of eq. (4) in H
        self._tau_free = np.zeros(len(self._free_idx))  # the base's zero wrench, then eq. (5) (set per stage)
        self._K, self._D = robot.stiffness, robot.damping
        self._app_q, self._app_v = index_slice(robot.app_q), index_slice(robot.app_v)  # views where contiguous

    def passive_torque(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Eq. (5): τ_f = −K_f φ_f − D_f φ̇_f on the appendage joints."""
        return -self._K * q[self._app_q] - self._D * v[self._app_v]

    def accelerations(self, q: np.ndarray, v: np.ndarray, a_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Full acceleration and the arm torques for prescribed arm acceleration ``a_m`` (eq. 4).

        No wrench on the base, eq. (5) on the appendage (:func:`free_accelerations`); the arm torques
        are those of inverse dynamics, τ_m = H_m a + c_m. With the torque limit, joints whose torque
        would exceed it become torque-driven at the limit and their acceleration follows from the
        dynamics too.
        """
        model, data, arm, free, tau_free = self.model, self.data, self._arm, self._free, self._tau_free
        H = pin.crba(model, data, q)  # whole (both triangles), a new array
        tau_free[self.robot.n_base :] = self.passive_torque(q, v)  # after the base's zero wrench
        a = free_accelerations(model, data, q, v, H[self._free_block], free, tau_free, arm, a_m)
        tau_m = pin.rnea(model, data, q, v, a)[arm]
        limit = self.servo.torque_limit_nm
        if math.isfinite(limit) and np.any(np.abs(tau_m) > limit):
            saturated = np.abs(tau_m) > limit
            arm_idx = self._arm_idx
            driven = np.concatenate([self._free_idx, arm_idx[saturated]])
            tau_driven = np.concatenate([tau_free, np.clip(tau_m[saturated], -limit, limit)])
            H_dd = H[np.ix_(driven, driven)]
            a = free_accelerations(model, data, q, v, H_dd, driven, tau_driven, arm_idx[~saturated], a_m[~saturated])
            tau_m = pin.rnea(model, data, q, v, a)[arm]
        return a, tau_m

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
        limit = self.servo.rate_limit_radps
        cmd = np.minimum(np.maximum(qdot_m_cmd, -limit), limit)  # a clip (ndarray.clip's wrapper costs more)
        a_hold = (cmd - v[self._arm]) / self.dt
        tau_sum = np.zeros(len(self._arm_idx))
        for _ in range(self.substeps):
            a1, tau1 = self.accelerations(q, v, self.arm_acceleration(v, cmd, a_hold))
            v2, q2 = v + 0.5 * h * a1, pin.integrate(model, q, 0.5 * h * v)
            a2, tau2 = self.accelerations(q2, v2, self.arm_acceleration(v2, cmd, a_hold))
            v3, q3 = v + 0.5 * h * a2, pin.integrate(model, q, 0.5 * h * v2)
            a3, tau3 = self.accelerations(q3, v3, self.arm_acceleration(v3, cmd, a_hold))
            v4, q4 = v + h * a3, pin.integrate(model, q, h * v3)
            a4, tau4 = self.accelerations(q4, v4, self.arm_acceleration(v4, cmd, a_hold))
            q = pin.integrate(model, q, h / 6.0 * (v + 2.0 * (v2 + v3) + v4))
            v = v + h / 6.0 * (a1 + 2.0 * (a2 + a3) + a4)
            tau_sum += (tau1 + 2.0 * (tau2 + tau3) + tau4) / 6.0
        self.q, self.v = q, v
        return StepResult(tau_sum / self.substeps)
