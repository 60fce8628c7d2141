"""The 500 Hz control loop: sensors → estimator → controller → plant, with zero-order hold.

``run_trial(config)`` runs one trial of the paper's experiment and returns its :class:`Trial` log.
At each control instant t_k = k Δt the loop samples the sensors, updates the eq. (19) estimator,
computes φ̇_m^d with the configured law for the desired end-point velocity at t_k + Δt (the rate
the ideal servo reaches by the end of the period), and advances the plant one period.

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
  (:func:`spacebot.model.orbit.panel_tip_deflections`); the paper's stays l_f sin φ_f.

The compiled engine runs all of these (any task rows, the per-panel F/T readings, eq. 19 or the
observer: :mod:`spacebot.sim.engine`); ``engine=None`` picks it wherever the extension is built, and the
Python engine where it is not, or where the built extension predates a feature the trial needs
(:func:`spacebot.sim.engine.compiled_unsupported`).

The Python engine is the readable reference; its small per-step algebra (the RK4 stages, the base
elimination, the control laws, the sensor imperfections, the estimator's filter) is compiled by
numba (:mod:`spacebot._jit`), the rigid-body algorithms are Pinocchio's.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from spacebot._jit import jit
from spacebot.control import ControlInput
from spacebot.model.robot import index_slice
from spacebot.sim.setup import DIVERGENCE_RATE, Progress, TrialSetup


def run_python(s: TrialSetup, progress: Progress | None, observer: Callable[[float, np.ndarray], None] | None) -> None:
    """The reference loop: at each t_k log the state, read the sensors, estimate, command, step the plant."""
    robot, plant, controller, estimator, sensors = s.robot, s.plant, s.controller, s.estimator, s.sensors
    observer_kf, measured = s.observer, s.measured
    all_measured = len(measured) == robot.n_app
    # each F/T sensor's joint: its index in q and v, its stiffness and damping
    ft_q, ft_v = robot.app_q[measured], robot.app_v[measured]
    ft_k, ft_d = robot.stiffness[measured], robot.damping[measured]
    tau_true = np.empty(len(measured))  # their true moments at t_k, spring_damper_moment's output
    coupling: np.ndarray | None = None  # Ĥ_fm, ĉ_f of the last step's model, for the observer's input
    c_hat_f: np.ndarray | None = None
    prev_cmd: np.ndarray | None = None
    prev_rate = np.zeros(robot.n_arm)
    model, data = robot.model, robot.model.createData()
    fid = robot.end_point_frame_id
    arm_q, arm_v, app_v = (index_slice(ix) for ix in (robot.arm_q, robot.arm_v, robot.app_v))
    true_feedback = s.config.controller.feedback == "true"
    dt, n, log, noise, xdot_des = s.config.control_period_s, s.n_rows, s.log, s.noise, s.xdot_des_next
    A = log.arrays
    log_q, log_v, log_x, log_xdot, log_phi, log_phidot = (A[f] for f in ("q", "v", "x_e", "xdot_e", "phi_f_est", "phidot_f_est"))  # fmt: skip
    log_ft, log_att, log_cmd, log_tau, log_h = (A[f] for f in ("tau_ft", "base_attitude", "qdot_m_cmd", "tau_m", "momentum"))  # fmt: skip
    # Pinocchio's functions and the parts' methods as locals: the loop body looks nothing up
    frame_placement, frame_velocity, base_velocity = pin.updateFramePlacement, pin.getFrameVelocity, pin.getVelocity
    centroidal_momentum, matrix_to_rpy, world_aligned = pin.computeCentroidalMomentum, pin.rpy.matrixToRpy, pin.LOCAL_WORLD_ALIGNED  # fmt: skip
    read_sensors, command, step = sensors.read, controller.command, plant.step
    joint_placements = data.oMi  # Pinocchio's own vector, updated in place by the forward kinematics
    for k in range(n):
        q, v = plant.q, plant.v
        momentum = centroidal_momentum(model, data, q, v).vector  # with the forward kinematics of (q, v)
        log_x[k] = frame_placement(model, data, fid).translation
        log_xdot[k] = frame_velocity(model, data, fid, world_aligned).linear
        attitude = matrix_to_rpy(joint_placements[1].rotation)
        omega_world = base_velocity(model, data, 1, world_aligned).angular  # the gyroscope's rate, in the world frame
        spring_damper_moment(q, v, ft_q, ft_v, ft_k, ft_d, tau_true)  # each F/T joint's reaction on the base
        read = read_sensors(q[arm_q], v[arm_v], attitude, omega_world, tau_true, noise=noise[k])
        if observer_kf is not None:
            arm_accel = None if prev_cmd is None else (prev_cmd - prev_rate) / dt  # the ideal servo's φ̈_m
            phi_f_est, phidot_f_est = observer_kf.update(
                read.tau_ft, arm_accel=arm_accel, coupling=coupling, c_hat_f=c_hat_f
            )
        elif all_measured:
            phi_f_est, phidot_f_est = estimator.update(read.tau_ft)
        else:  # eq. (19) for the measured root joints; the others are fed back as zero
            phi_m_est, phidot_m_est = estimator.update(read.tau_ft)
            phi_f_est, phidot_f_est = np.zeros(robot.n_app), np.zeros(robot.n_app)
            phi_f_est[measured], phidot_f_est[measured] = phi_m_est, phidot_m_est
        feedback = v[app_v] if true_feedback else phidot_f_est
        inp = ControlInput(read.base_attitude, read.phi_m, read.phidot_m, feedback, xdot_des[k])
        if observer_kf is None:
            cmd = command(inp)
        else:
            dyn = controller.dynamics(inp)
            cmd = controller.law(dyn, inp)
            if dyn.H_hat_fm.shape[0] == robot.n_app:  # the rigid model has no Ĥ_fm: keep the initial one
                coupling, c_hat_f = dyn.H_hat_fm.copy(), dyn.c_hat_f.copy()  # dyn is overwritten next step
                observer_kf.set_inertia(dyn.H_hat_f)  # Ĥ_f follows the arm: the modes' frequencies move
            # φ̇_m at the start of the period: the ideal servo reached the previous command, so the
            # command itself, not the encoders' noisy rate (whose noise / Δt would swamp φ̈_m)
            prev_rate = read.phidot_m if prev_cmd is None else prev_cmd
            prev_cmd = cmd
        log_q[k], log_v[k] = q, v
        log_phi[k], log_phidot[k] = phi_f_est, phidot_f_est
        log_ft[k] = read.tau_ft
        log_att[k] = attitude
        log_cmd[k] = cmd
        log_h[k] = momentum
        log.n = k + 1
        if _diverged(v, cmd, DIVERGENCE_RATE):
            raise s.diverged(k)
        if k == n - 1:
            log_tau[k] = log_tau[k - 1] if k else 0.0
            break
        try:
            log_tau[k] = step(cmd).tau_m
        except np.linalg.LinAlgError:  # H not positive definite: a state gone non-finite inside the period
            raise s.diverged(k) from None
        if observer is not None:
            observer(k * dt + dt, plant.q)
        if progress is not None and (k % 250 == 0):
            progress(k, n - 1)


@jit
def spring_damper_moment(
    q: np.ndarray,
    v: np.ndarray,
    joints_q: np.ndarray,
    joints_v: np.ndarray,
    K: np.ndarray,
    D: np.ndarray,
    out: np.ndarray,
) -> None:
    """Writes K φ + D φ̇ of the virtual joints at ``joints_q`` in q and ``joints_v`` in v into ``out``: the
    moment each one's spring-damper passes to the base, −τ_f of eq. (5), which an F/T sensor at its root reads."""
    for i in range(len(joints_q)):
        out[i] = K[i] * q[joints_q[i]] + D[i] * v[joints_v[i]]


@jit
def _diverged(v: np.ndarray, cmd: np.ndarray, rate_bound: float) -> bool:
    """A velocity above ``rate_bound`` or a non-finite value (NaN fails every comparison).

    A command is bounded by ``max_command_radps``, so only NaN can make it fail.
    """
    for x in v:
        if not abs(x) < rate_bound:
            return True
    for x in cmd:
        if not math.isfinite(x):
            return True
    return False
