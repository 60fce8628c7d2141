"""The 500 Hz control loop: sensors → estimator → controller → plant, with zero-order hold.

``run_trial(config)`` runs one trial of the paper's experiment and returns its :class:`Trial` log.
At each control instant t_k = k Δt the loop samples the sensors, updates the eq. (19) estimator,
computes φ̇_m^d with the configured law for the desired end-point velocity at t_k + Δt (the rate
the ideal servo reaches by the end of the period), and advances the plant one period. With
``controller.position_gain_per_s`` = K_p > 0 the law is given ẋ_e^d + K_p (x_e^d − x̂_e) instead
(:func:`spacebot.control.position_feedback`), x̂_e from the motion capture's base pose and the encoders.

The same loop runs the 3-D servicers of :mod:`spacebot.model.registry` (``config.robot = "orbit-panda"``):

- the end-point task is the robot's ``task_rows`` (:func:`spacebot.model.registry.task_rows_for`): x, y for
  the paper; all six rows for the Panda, whose angular rows are commanded to zero (the hand holds
  its initial orientation); the position for the UR5;
- each panel's F/T sensor gives one value, the moment about the panel's first joint axis,
  K φ_1 + D φ̇_1 (the bending moment at the root; the full 6-axis wrench is
  :func:`spacebot.model.orbit.panel_root_wrenches`, over a logged trial :func:`panel_root_wrench_log`),
  so ``tau_ft`` is N × n_panels;
- ``estimator.kind = "eq19"`` estimates those root joints by eq. (19) and feeds back φ̇_f = 0 for
  the other joints of a chain (only what is measured is used); ``"observer"`` runs
  :class:`spacebot.observer.ModalObserver` on every joint from the same readings;
- ``tip_deflection`` is each panel tip's displacement along the panel normal, N × n_panels
  (:func:`spacebot.model.panels.panel_tip_deflections`); the paper's stays l_f sin φ_f. Both engines log it
  at each control instant from that instant's kinematics (:class:`spacebot.sim.log.TipGeometry`).

The compiled engine runs all of these (any task rows, the per-panel F/T readings, eq. 19 or the
observer: :mod:`spacebot.sim.engine`); ``engine=None`` picks it wherever the extension is built, and the
Python engine where it is not, or where the built extension predates a feature the trial needs
(:func:`spacebot.sim.engine.compiled_unsupported`).

The Python engine is the readable reference: plain numpy, scipy and Pinocchio, one function per
equation (:mod:`spacebot.dynamics`, :mod:`spacebot.control`, :mod:`spacebot.estimator`,
:mod:`spacebot.sim.plant`); the loop body reads as Sec. IV: sense, estimate, dynamics, law, plant.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from spacebot.control import ControlInput, position_feedback
from spacebot.sim.setup import DIVERGENCE_RATE, Progress, TrialSetup


@dataclass
class LoopMemory:
    """What the reference loop itself carries from one control instant to the next (the parts carry their own
    state): the observer's inputs over the last period, the ideal servo's φ̈_m and Ĥ_fm, ĉ_f of the last model,
    and the true base poses the motion capture's frames are taken from (position feedback only)."""

    arm_accel: np.ndarray | None = None
    coupling: np.ndarray | None = None
    c_hat_f: np.ndarray | None = None
    last_cmd: np.ndarray | None = None
    base_pose: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))

    @classmethod
    def of(cls, s: TrialSetup) -> LoopMemory:
        gain = s.config.controller.position_gain_per_s
        return cls(base_pose=np.zeros((s.n_rows if gain > 0.0 else 0, 6)))


def control_instant(s: TrialSetup, k: int, memory: LoopMemory, data: pin.Data) -> np.ndarray:
    """Control instant t_k: sense, estimate, evaluate the model, apply the law; log row k; the command φ̇_m^d.

    ``data`` is the plant model's scratch data (the truth's kinematics)."""
    robot, plant, controller, estimator, sensors = s.robot, s.plant, s.controller, s.estimator, s.sensors
    kalman, measured, log, dt = s.observer, s.measured, s.log.arrays, s.config.control_period_s
    model, fid = robot.model, robot.end_point_frame_id
    q, v = plant.q, plant.v
    # the truth at t_k: the end point, the base's attitude and rate, the moment on each F/T sensor
    momentum = pin.computeCentroidalMomentum(model, data, q, v).vector  # with the kinematics of (q, v)
    x_e = pin.updateFramePlacement(model, data, fid).translation
    tip = s.log.tip.row(robot, data, q)  # l_f sin φ_f, or the chain's or the panels' tips (TipGeometry)
    xdot_e = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear
    attitude = pin.rpy.matrixToRpy(data.oMi[1].rotation)
    omega_world = pin.getVelocity(model, data, 1, pin.LOCAL_WORLD_ALIGNED).angular  # the gyroscope's rate
    tau_ft = -plant.passive_torque(q, v)[measured]  # the reaction on the base, −τ_f of eq. (5)

    # sense (the encoders, the gyroscope, the F/T sensors)
    read = sensors.read(q[robot.arm_q], v[robot.arm_v], attitude, omega_world, tau_ft, noise=s.noise[k])

    # estimate φ_f, φ̇_f: eq. (19) for the measured joints (the others fed back as zero), or the observer
    if kalman is not None:
        phi_f_est, phidot_f_est = kalman.update(
            read.tau_ft, arm_accel=memory.arm_accel, coupling=memory.coupling, c_hat_f=memory.c_hat_f
        )
    else:
        phi_f_est, phidot_f_est = np.zeros(robot.n_app), np.zeros(robot.n_app)
        phi_f_est[measured], phidot_f_est[measured] = estimator.update(read.tau_ft)
    feedback = s.model_feedback(v, phidot_f_est)  # φ̇_f of the controller's model
    xdot_des = s.xdot_des_next[k]
    gain = s.config.controller.position_gain_per_s
    if gain > 0.0:  # end-point position feedback: x̂_e at the motion capture's base pose and the encoders' φ_m
        memory.base_pose[k, :3], memory.base_pose[k, 3:] = data.oMi[1].translation, attitude
        frame = memory.base_pose[s.mocap.source[k]]
        position, base_rpy = sensors.mocap_read(frame[:3], frame[3:], s.mocap.noise[k])
        x_hat = controller.end_point(position, base_rpy, read.phi_m)
        xdot_des = position_feedback(xdot_des, s.x_des_next[k], x_hat, gain, controller.task_rows)
    inp = ControlInput(read.base_attitude, read.phi_m, read.phidot_m, feedback, xdot_des, moving=bool(s.moving[k]))

    # the model (eq. 6-11) and the law (eq. 17, 18 or 25)
    dyn = controller.dynamics(inp)
    cmd = controller.law(dyn, inp)
    if kalman is not None:
        if dyn.H_hat_fm.shape[0] == robot.n_app:  # the rigid model has no Ĥ_fm: keep the initial one
            memory.coupling, memory.c_hat_f = dyn.H_hat_fm, dyn.c_hat_f
            kalman.set_inertia(dyn.H_hat_f)  # Ĥ_f follows the arm: the modes' frequencies move
        # φ̇_m at the start of the period: the ideal servo reached the previous command, so the
        # command itself, not the encoders' noisy rate (whose noise / Δt would swamp φ̈_m)
        memory.arm_accel = (cmd - (read.phidot_m if memory.last_cmd is None else memory.last_cmd)) / dt
        memory.last_cmd = cmd

    log["q"][k], log["v"][k], log["x_e"][k], log["xdot_e"][k] = q, v, x_e, xdot_e
    log["phi_f_est"][k], log["phidot_f_est"][k], log["tau_ft"][k] = phi_f_est, phidot_f_est, read.tau_ft
    log["base_attitude"][k], log["qdot_m_cmd"][k], log["momentum"][k] = attitude, cmd, momentum
    log["tip_deflection"][k] = tip
    return cmd


def run_python(s: TrialSetup, progress: Progress | None, observer: Callable[[float, np.ndarray], None] | None) -> None:
    """The reference loop: at each t_k sense, estimate, evaluate the model, apply the law (:func:`control_instant`),
    step the plant; log."""
    plant, log, dt = s.plant, s.log.arrays, s.config.control_period_s
    data = s.robot.model.createData()
    s.sensors.reset()  # the encoders' rate window and the offsets' walks start with this trial
    memory = LoopMemory.of(s)
    for k in range(s.n_rows):
        cmd = control_instant(s, k, memory, data)
        s.log.n = k + 1
        if diverged(plant.v, cmd):
            raise s.diverged(k)
        if k == s.n_rows - 1:  # the last instant is logged, not stepped
            log["tau_m"][k] = log["tau_m"][k - 1] if k else 0.0
            break

        # the plant over the period, the command held
        try:
            log["tau_m"][k] = plant.step(cmd).tau_m
        except np.linalg.LinAlgError:  # H not positive definite: a state gone non-finite inside the period
            raise s.diverged(k) from None
        if observer is not None:
            observer(k * dt + dt, plant.q)
        if progress is not None and (k % 250 == 0):
            progress(k, s.n_rows - 1)


def diverged(v: np.ndarray, cmd: np.ndarray) -> bool:
    """A velocity component at or above :data:`~spacebot.sim.setup.DIVERGENCE_RATE` or a non-finite
    value (NaN fails every comparison). A command is bounded by ``max_command_radps``: only NaN fails it."""
    return not (np.abs(v).max() < DIVERGENCE_RATE and np.isfinite(cmd).all())  # NaN's max is NaN
