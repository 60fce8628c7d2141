"""The controller the loops call each control period: the model evaluated from the sensors, then one law.

:meth:`Controller.law` picks the configured law and hands it what it needs: eq. (25) on the locked model
(:func:`~spacebot.control.laws.rigid_control`), eq. (17) alone (:func:`~spacebot.control.laws.suppression_control`),
reaction null-space control during the move (:func:`~spacebot.control.reactionless.reactionless_control`), or
eq. (18) with the configured null space (:func:`~spacebot.control.null_space.simultaneous_control`), to which
it brings the authority term held between evaluations and gated on the vibration.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from spacebot.control.authority import AuthorityTerm, authority_acceleration, authority_gate
from spacebot.control.config import ControllerConfig
from spacebot.control.laws import rigid_control, suppression_control, task_index
from spacebot.control.null_space import simultaneous_control
from spacebot.control.reactionless import reactionless_control
from spacebot.dynamics import (
    POSITION_ROWS,
    CoupledDynamics,
    evaluate,
    null_space_gamma,
    null_space_gamma_gradient,
    null_space_projector,
)
from spacebot.model.robot import SpaceRobot, index_slice

RIGID_MODEL_KINDS = ("rigid", "shaped")
"""The kinds whose law is eq. (25) on the appendage-locked model; ``shaped`` tracks an input-shaped profile."""


class ControlInput(NamedTuple):
    """What the controller knows at a control instant: sensor readings and estimates (an immutable record).

    Attributes:
        base_attitude: roll, pitch, yaw of the base from the gyroscope [rad].
        phi_m, phidot_m: arm joint angles [rad] and rates [rad/s] from the encoders.
        phidot_f: virtual-joint rate used as feedback [rad/s] (estimated, eq. 19, or true).
        xdot_des: desired end-point velocity over the controlled rows (the paper: x, y) [m/s, rad/s].
        moving: the desired velocity of this period is inside the move (t_k + Δt < t_f): the phase of
            :func:`~spacebot.control.reactionless.reactionless_control` (the other laws ignore it).
    """

    base_attitude: np.ndarray
    phi_m: np.ndarray
    phidot_m: np.ndarray
    phidot_f: np.ndarray
    xdot_des: np.ndarray
    moving: bool = True


class Controller:
    """Evaluates the model the way the on-board computer does, then applies one law.

    The model state is built from the sensors alone: base at the origin with the gyroscope's
    attitude, the encoders' φ_m, φ_f = 0 (eq. 20-21), and the base velocity from zero momentum
    (the robot starts at rest, and nothing external acts on it). The model is evaluated into the
    controller's own Pinocchio data.

    The controller keeps its last command: eq. (16)-(17) build on it with ``cfg.rate_reference =
    "command"`` (:meth:`reference_rate`). One controller runs one trial; :meth:`reset` forgets the command.
    """

    def __init__(
        self,
        robot: SpaceRobot,
        cfg: ControllerConfig,
        control_period_s: float,
        task_rows: tuple[int, ...] = POSITION_ROWS,
    ) -> None:
        self.cfg, self.dt = cfg, control_period_s
        self.task_rows = tuple(int(r) for r in task_rows)
        self._rows = task_index(self.task_rows)
        self.model_robot = robot.locked() if cfg.kind in RIGID_MODEL_KINDS else robot
        self._data = self.model_robot.model.createData()
        self._gradient_data = self.model_robot.model.createData()
        self._q = self.model_robot.initial_configuration()
        self._v = np.zeros(self.model_robot.model.nv)
        r = self.model_robot  # its joints' indices, as slices where contiguous (views)
        self._arm_q, self._arm_v, self._app_v = index_slice(r.arm_q), index_slice(r.arm_v), index_slice(r.app_v)
        self.last_command: np.ndarray | None = None
        """The command of the previous :meth:`law` call, None before the first."""
        self._held_authority: AuthorityTerm | None = None  # φ̈_a and ∇γ, held for authority_update_steps periods
        self._authority_age = 0
        self.vibration_ms = 0.0  # the authority gate's running mean square of φ̇_f [rad²/s²]
        self._fk_data = self.model_robot.model.createData()  # end_point()'s own (the model's stays untouched)
        self._fk_q = self.model_robot.initial_configuration()

    def reset(self) -> None:
        """Forget the previous command and the held authority term (a new trial)."""
        self.last_command = None
        self._held_authority, self._authority_age = None, 0
        self.vibration_ms = 0.0

    def vibration_rms(self, phidot_f: np.ndarray) -> float:
        """The RMS of the model's estimated φ̇_f that :func:`~spacebot.control.authority.authority_gate` reads
        [rad/s]: the running mean square m ← m + α (|φ̇_f|² − m), α = min(1, Δt / ``authority_gate_time_s``),
        updated with this period's φ̇_f."""
        alpha = min(1.0, self.dt / self.cfg.authority_gate_time_s)
        self.vibration_ms += alpha * (float(np.dot(phidot_f, phidot_f)) - self.vibration_ms)
        return math.sqrt(max(self.vibration_ms, 0.0))

    def reference_rate(self, phidot_m: np.ndarray) -> np.ndarray:
        """The φ̇_m of eq. (16)-(17): the previous command φ̇_m^d(k−1) with ``rate_reference = "command"``
        (the measured ``phidot_m`` at the first step), else the measured ``phidot_m``."""
        if self.cfg.rate_reference == "command" and self.last_command is not None:
            return self.last_command
        return phidot_m

    def model_state(self, inp: ControlInput) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) of the control model: eq. (20)-(21)'s φ_f = 0, the measured attitude and rates.

        The arrays are the controller's own, overwritten by the next call. The base stays at the
        origin; its velocity is set from zero momentum when the model is evaluated.
        """
        r, q, v = self.model_robot, self._q, self._v
        if len(inp.phi_m) != r.n_arm or len(inp.phidot_m) != r.n_arm or len(inp.phidot_f) < r.n_app:
            raise ValueError("model_state: the readings do not match the control model's joints")
        if r.root == "planar":  # the yaw as a unit complex number
            q[2], q[3] = math.cos(inp.base_attitude[2]), math.sin(inp.base_attitude[2])
        else:  # the quaternion (x, y, z, w) of R = R_z(yaw) R_y(pitch) R_x(roll)
            q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(np.asarray(inp.base_attitude, dtype=float))).coeffs()
        q[self._arm_q] = inp.phi_m
        v[self._arm_v] = inp.phidot_m
        v[self._app_v] = inp.phidot_f[: r.n_app]
        return q, v

    def end_point(self, base_position: np.ndarray, base_attitude: np.ndarray, phi_m: np.ndarray) -> np.ndarray:
        """x̂_e: the end point of the control model (φ_f = 0, eq. 20-21) with its base at ``base_position`` [m]
        and roll-pitch-yaw ``base_attitude`` [rad] (the motion capture's) and the arm at ``phi_m`` [rad] (the
        encoders'), world axes (3,) [m]: Pinocchio's forward kinematics into the controller's third data."""
        r, q = self.model_robot, self._fk_q
        if r.root == "planar":  # x, y and the yaw as a unit complex number
            q[0], q[1] = base_position[0], base_position[1]
            q[2], q[3] = math.cos(base_attitude[2]), math.sin(base_attitude[2])
        else:
            q[0:3] = base_position
            q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(np.asarray(base_attitude, dtype=float))).coeffs()
        q[self._arm_q] = phi_m
        pin.forwardKinematics(r.model, self._fk_data, q)
        return pin.updateFramePlacement(r.model, self._fk_data, r.end_point_frame_id).translation.copy()

    def dynamics(self, inp: ControlInput) -> CoupledDynamics:
        """Eq. (6)-(11) on the control model at the measured state, base velocity from zero momentum."""
        q, v = self.model_state(inp)
        return evaluate(self.model_robot, self._data, q, v, zero_momentum=True)

    def authority(self, dyn: CoupledDynamics, inp: ControlInput) -> AuthorityTerm:
        """φ̈_a of :func:`~spacebot.control.authority.authority_acceleration` at the model state of ``inp``, and
        its ∇γ: γ of the exact projector from ``dyn`` (Ĥ and J_g do not depend on v), ∇γ by
        :func:`spacebot.dynamics.null_space_gamma_gradient` into the controller's second Pinocchio data
        (``dyn``'s stays untouched)."""
        q, _ = self.model_state(inp)
        J_gm = dyn.J_gm[self._rows]
        gamma = null_space_gamma(dyn.H_hat_fm, null_space_projector(J_gm))
        grad = null_space_gamma_gradient(self.model_robot, self._gradient_data, q, self.task_rows)
        return AuthorityTerm(authority_acceleration(gamma, grad, self.cfg), grad)

    def held_authority(self, dyn: CoupledDynamics, inp: ControlInput) -> AuthorityTerm:
        """:meth:`authority` at the first call and every ``authority_update_steps`` calls after it, the last
        value in between."""
        if self._held_authority is None or self._authority_age >= self.cfg.authority_update_steps:
            self._held_authority, self._authority_age = self.authority(dyn, inp), 0
        self._authority_age += 1
        return self._held_authority

    def command(self, inp: ControlInput) -> np.ndarray:
        """φ̇_m^d for the coming period, bounded by ``max_command_radps`` (NaN passes through: the loop stops)."""
        return self.law(self.dynamics(inp), inp)

    def law(self, dyn: CoupledDynamics, inp: ControlInput) -> np.ndarray:
        """The configured law on the model ``dyn``, clipped to ``max_command_radps``; the command is kept as
        :attr:`last_command` for the next call's reference rate.

        ``kind``: ``rigid`` and ``shaped``, eq. (25) (``shaped``: the shaping is in ``xdot_des``,
        :mod:`spacebot.sim.shaping`); ``suppression``, eq. (17); ``reactionless``, reaction null-space control
        during the move; ``simultaneous`` and ``reactionless`` after the move, eq. (18) with the configured null
        space. With ``null_space = "authority"`` eq. (18) is given the held authority term scaled by the gate, and
        its ∇γ for the damper (not after a reactionless move: :func:`~spacebot.control.reactionless.reactionless_control`
        says why); the gate's running mean square is updated every period of every law but eq. (25).
        """
        cfg, rows, dt = self.cfg, self._rows, self.dt
        if cfg.kind in RIGID_MODEL_KINDS:
            cmd = rigid_control(dyn, inp.xdot_des, cfg, rows)
        else:
            ref = self.reference_rate(inp.phidot_m)
            authority = cfg.null_space == "authority"
            gate = authority_gate(self.vibration_rms(inp.phidot_f[: self.model_robot.n_app]), cfg) if authority else 0.0
            if cfg.kind == "suppression":
                cmd = suppression_control(dyn, ref, inp.phidot_f, dt, cfg)
            elif cfg.kind == "reactionless" and inp.moving:
                cmd = reactionless_control(dyn, ref, inp.phidot_f, inp.xdot_des, True, dt, cfg, rows)
            else:  # eq. (18); after a reactionless move, without the damper
                held = self.held_authority(dyn, inp) if authority else None
                a = None if held is None else gate * held.acceleration
                grad = None if held is None or cfg.kind == "reactionless" else held.gradient
                cmd = simultaneous_control(dyn, ref, inp.phidot_f, inp.xdot_des, dt, cfg, rows, a, grad)
        cmd = np.clip(cmd, -cfg.max_command_radps, cfg.max_command_radps)
        self.last_command = cmd
        return cmd
