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

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from spacebot._jit import jit
from spacebot.control import ControlInput, Controller
from spacebot.dynamics import coupled_dynamics
from spacebot.errors import SpacebotError
from spacebot.estimator import AppendageEstimator
from spacebot.model.orbit import PanelLayout, panel_layouts, panel_root_wrenches, panel_tip_deflections
from spacebot.model.registry import get_robot, task_rows_for
from spacebot.model.robot import SpaceRobot, index_slice
from spacebot.observer import ModalObserver, ObserverParams
from spacebot.sim.config import TrialConfig, to_dict
from spacebot.sim.plant import Plant
from spacebot.sim.sensors import SensorSuite, preset
from spacebot.sim.trajectory import QuinticProfile
from spacebot.sim.trial import Trial

Progress = Callable[[int, int], None]
"""Called as ``progress(steps_done, steps_total)`` every few hundred steps."""

DIVERGENCE_RATE = 1e3
"""A velocity component above this [m/s or rad/s] means the simulation diverged."""


class TrialDiverged(SpacebotError):
    """The simulation produced NaN or exploding velocities; ``trial`` holds the log up to then."""

    def __init__(self, message: str, trial: Trial) -> None:
        super().__init__(message)
        self.trial = trial


class TrialInterrupted(KeyboardInterrupt):
    """Ctrl-C during a trial; ``trial`` holds the log up to then, marked incomplete."""

    def __init__(self, trial: Trial) -> None:
        super().__init__(f"trial interrupted at t = {trial.t[-1] if len(trial) else 0.0:.3f} s")
        self.trial = trial


def _robot_for(config: TrialConfig) -> SpaceRobot:
    return get_robot(config.robot or "paper", root=config.root)


def mode_frequency_hz(robot: SpaceRobot, q: np.ndarray) -> float:
    """Lowest appendage mode with the arm held and the base free [Hz].

    One joint: sqrt(K_f / Ĥ_f) / 2π (eq. 15 undamped); a chain: the lowest eigenfrequency of
    Ĥ_f φ̈_f + diag(K_f) φ_f = 0.
    """
    if not robot.n_app:
        return float("nan")
    dyn = coupled_dynamics(robot, q, np.zeros(robot.model.nv))
    if robot.n_app == 1:
        return float(np.sqrt(robot.stiffness[0] / dyn.H_hat_f[0, 0]) / (2 * np.pi))
    import scipy.linalg

    lowest = scipy.linalg.eigh(np.diag(robot.stiffness), dyn.H_hat_f, eigvals_only=True)[0]
    return float(np.sqrt(lowest) / (2 * np.pi))


def measured_joints(robot: SpaceRobot, layouts: tuple[PanelLayout, ...] | None = None) -> np.ndarray:
    """Indices into φ_f of the joints the F/T sensors read: each panel's first joint, else every joint."""
    layouts = panel_layouts(robot) if layouts is None else layouts
    if not layouts:
        return np.arange(robot.n_app)
    return np.array([int(panel.appendage_index[0]) for panel in layouts], dtype=int)


class _Log:
    """Preallocated log buffers, one row per control instant.

    The engines write the state-dependent arrays (``ENGINE_FIELDS``); the rest (time, the joint
    angles and rates picked out of q and v, the tip deflection, the desired path) follow from them
    and are filled in :meth:`trial`.
    """

    ENGINE_FIELDS = (
        "q", "v", "x_e", "xdot_e", "phi_f_est", "phidot_f_est", "tau_ft", "base_attitude", "qdot_m_cmd", "tau_m",
        "momentum",
    )  # fmt: skip

    def __init__(self, n: int, robot: SpaceRobot, dt: float, profile: QuinticProfile, n_ft: int | None = None) -> None:
        nq, nv, nm, nf = robot.model.nq, robot.model.nv, robot.n_arm, robot.n_app
        n_ft = nf if n_ft is None else n_ft
        widths = {
            "q": nq, "v": nv, "x_e": 3, "xdot_e": 3, "phi_f_est": nf, "phidot_f_est": nf, "tau_ft": n_ft,
            "base_attitude": 3, "qdot_m_cmd": nm, "tau_m": nm, "momentum": 6,
        }  # fmt: skip
        self.arrays = {k: np.full((n, w), np.nan) for k, w in widths.items()}
        self.n = 0
        self.dt, self.profile = dt, profile
        self.tip_lengths = _tip_lengths(robot)
        self.panels = panel_layouts(robot)

    def tip_deflection(self, robot: SpaceRobot, q: np.ndarray) -> np.ndarray:
        """l_f sin φ_f per joint (the paper); per panel, the tip's displacement along its normal (3-D)."""
        if not self.panels:
            return self.tip_lengths * np.sin(q[:, robot.app_q])
        model, data = robot.model, robot.model.createData()
        out = np.empty((len(q), len(self.panels)))
        for k, qk in enumerate(q):
            pin.framesForwardKinematics(model, data, qk)
            out[k] = panel_tip_deflections(robot, data, self.panels)
        return out

    def trial(self, robot: SpaceRobot, meta: dict[str, Any]) -> Trial:
        arrays = {k: a[: self.n].copy() for k, a in self.arrays.items()}
        q, v = arrays["q"], arrays["v"]
        t = np.arange(self.n) * self.dt
        x0 = arrays["x_e"][0] if self.n else np.zeros(3)
        arrays.update(
            t=t,
            phi_m=q[:, robot.arm_q],
            phidot_m=v[:, robot.arm_v],
            phi_f=q[:, robot.app_q],
            phidot_f=v[:, robot.app_v],
            tip_deflection=self.tip_deflection(robot, q),
            x_e_des=self.profile.position(t, x0).reshape(self.n, 3),
            xdot_e_des=self.profile.velocity(t).reshape(self.n, 3),
        )
        names = tuple(robot.model.names[1:])
        return Trial(**arrays, joint_names=names, meta=meta)


def _meta(config: TrialConfig, robot: SpaceRobot, mode_hz: float, engine: str) -> dict[str, Any]:
    from spacebot import __version__

    return {
        "config": to_dict(config),
        "urdf": robot.urdf_text,
        "arm_joints": list(robot.arm_joints),
        "appendage_joints": list(robot.appendage_joints),
        "appendage_stiffness": robot.stiffness.tolist(),
        "appendage_damping": robot.damping.tolist(),
        "end_point_frame": robot.end_point_frame,
        "root": robot.root,
        "mode_frequency_hz": mode_hz,
        "task_rows": list(task_rows_for(config.robot)),
        "panels": [panel.name for panel in panel_layouts(robot)],
        "measured_appendage_joints": [robot.appendage_joints[i] for i in measured_joints(robot)],
        "engine": engine,
        "spacebot_version": __version__,
        "complete": True,
        "error": None,
    }


@dataclass
class TrialSetup:
    """One trial, set up in Python for either engine: the objects of the loop and its input tables.

    Attributes:
        config: the trial.
        robot: the plant's robot; ``believed``: the controller's and estimator's (``config.model_error``).
        plant, controller, estimator, sensors: the loop's parts (the Python engine steps them);
            ``estimator`` is eq. (19) over the ``measured`` joints.
        observer: the model-based observer when ``config.estimator.kind == "observer"`` (it then
            replaces ``estimator``), else None.
        measured: indices into φ_f of the joints the F/T sensors read (one reading each).
        noise: the sensor noise of every read, drawn up front from the seed (``SensorSuite.noise_table``).
        xdot_des_next: ẋ_e^d(t_k + Δt) over the controlled rows, one row per control instant [m/s, rad/s].
        n_rows: control instants logged, ``config.n_steps + 1``.
        log, meta: the log buffers and the trial's metadata.
    """

    config: TrialConfig
    robot: SpaceRobot
    believed: SpaceRobot
    plant: Plant
    controller: Controller
    estimator: AppendageEstimator
    sensors: SensorSuite
    observer: ModalObserver | None
    measured: np.ndarray
    noise: np.ndarray
    xdot_des_next: np.ndarray
    n_rows: int
    log: _Log
    meta: dict[str, Any]

    def trial(self) -> Trial:
        """The log so far as a :class:`Trial`."""
        return self.log.trial(self.robot, self.meta)

    def diverged(self, k: int) -> TrialDiverged:
        """The error for a divergence at step k (the log up to and including k)."""
        t = k * self.config.control_period_s
        self.meta.update(complete=False, error=f"diverged at step {k} (t = {t:.3f} s)")
        return TrialDiverged(
            f"the simulation diverged at step {k} (t = {t:.3f} s): non-finite or exploding state; "
            "try a smaller gain, a longer control period's substeps, or the relaxation option",
            self.trial(),
        )


def prepare_trial(config: TrialConfig, robot: SpaceRobot | None = None, engine: str = "python") -> TrialSetup:
    """Build the loop's parts and input tables for ``config`` (``robot`` saves re-parsing the URDF)."""
    robot = robot or _robot_for(config)
    if config.robot in ("", "paper") and panel_layouts(robot):
        raise SpacebotError(
            f"config.robot is {config.robot or 'the paper'!r} but the robot given has solar panels: set "
            "config.robot to its name (e.g. 'orbit-panda'), which selects its task rows and sensors"
        )
    if robot.n_app < 1:
        raise SpacebotError(f"the loop needs at least one appendage joint, {robot} has none")
    dt = config.control_period_s
    plant = Plant(robot, config.servo, dt, config.substeps)
    plant.q[robot.app_q] = config.initial_appendage_rad
    err = config.model_error
    believed = robot
    if (err.stiffness, err.appendage_mass, err.base_inertia) != (0.0, 0.0, 0.0):
        believed = robot.perturbed(
            stiffness=err.stiffness, appendage_mass=err.appendage_mass, base_inertia=err.base_inertia
        )
    task_rows = task_rows_for(config.robot)
    controller = Controller(believed, config.controller, dt, task_rows)
    sensor_params = preset(config.sensors.preset)
    sensors = SensorSuite(sensor_params, seed=config.sensors.seed)
    layouts = panel_layouts(robot)
    measured = measured_joints(robot, layouts)
    estimator = AppendageEstimator(
        believed.stiffness[measured], dt, config.estimator.cutoff_hz, order=config.estimator.order
    )
    observer = None
    if config.estimator.kind == "observer":
        ft = sensor_params.ft_torque
        q_w = config.estimator.observer_disturbance_nm_per_sqrt_hz
        if ft.std > 0.0 or ft.quantum > 0.0:
            params = ObserverParams.for_sensor(ft, disturbance_nm_per_sqrt_hz=q_w)
        else:  # ideal sensors: the default sensor noise keeps R > 0
            params = ObserverParams(disturbance_nm_per_sqrt_hz=q_w)
        observer = ModalObserver.from_robot(believed, dt, params, measured=measured.tolist())
    traj = config.trajectory
    profile = QuinticProfile(traj.distance_m, traj.duration_s, traj.direction)
    n = config.n_steps + 1
    t = np.arange(n) * dt
    # [linear; angular]: the angular rows (6-D tasks) are zero, the hand holds its initial orientation
    xdot_6 = np.hstack([profile.velocity(t + dt).reshape(n, 3), np.zeros((n, 3))])
    xdot_des_next = np.ascontiguousarray(xdot_6[:, list(task_rows)])
    return TrialSetup(
        config=config,
        robot=robot,
        believed=believed,
        plant=plant,
        controller=controller,
        estimator=estimator,
        sensors=sensors,
        observer=observer,
        measured=measured,
        noise=sensors.noise_table(n, robot.n_arm, len(measured)),
        xdot_des_next=xdot_des_next,
        n_rows=n,
        log=_Log(n, robot, dt, profile, len(measured)),
        meta=_meta(config, robot, mode_frequency_hz(robot, plant.q), engine),
    )


def run_trial(
    config: TrialConfig | None = None,
    *,
    engine: str | None = None,
    robot: SpaceRobot | None = None,
    progress: Progress | None = None,
    observer: Callable[[float, np.ndarray], None] | None = None,
) -> Trial:
    """Run one trial and return its log.

    Args:
        config: the trial (default: the paper's simultaneous-control experiment).
        engine: ``"compiled"`` (the C++ loop of :mod:`spacebot.sim.engine`) or ``"python"`` (the
            readable reference); default: compiled when the extension is built and supports the
            trial (:func:`spacebot.sim.engine.compiled_unsupported`), else python.
        robot: the robot ``config.robot`` names, already loaded (saves re-parsing in sweeps);
            ``config.robot`` still selects the task rows and the defaults.
        progress: called as ``progress(done, total)`` every 250 steps or so.
        observer: called as ``observer(t, q)`` with the plant's state (e.g. a live viewer): after
            every step with the python engine, after every chunk of
            :data:`spacebot.sim.engine.CHUNK_STEPS` steps with the compiled one.

    Raises:
        TrialDiverged: NaN or exploding state; ``exc.trial`` holds the log up to that step.
        TrialInterrupted: Ctrl-C; ``exc.trial`` holds the log so far (``meta["complete"] = False``).
        SpacebotError: an unknown engine, ``engine="compiled"`` when the extension is not built, or
            ``engine="compiled"`` for a trial it does not support (a 3-D servicer, the observer).
    """
    from spacebot.sim.engine import compiled_unsupported, default_engine, resolve_engine, run_compiled

    config = config or TrialConfig()
    requested = None if engine is None else resolve_engine(engine)
    setup = prepare_trial(config, robot, requested or "python")
    unsupported = compiled_unsupported(setup)
    if requested is None:
        engine = "python" if unsupported else default_engine()
    elif requested == "compiled" and unsupported:
        raise SpacebotError(
            f"the compiled engine does not support this trial: {unsupported}; run it with engine='python' "
            "(or leave the engine unset: the Python engine is then picked)"
        )
    else:
        engine = requested
    setup.meta["engine"] = engine
    try:
        if engine == "python":
            _run_python(setup, progress, observer)
        else:
            run_compiled(setup, progress, observer)
    except KeyboardInterrupt:
        setup.meta.update(complete=False, error="interrupted")
        raise TrialInterrupted(setup.trial()) from None
    if progress is not None:
        progress(setup.n_rows - 1, setup.n_rows - 1)
    return setup.trial()


def _run_python(s: TrialSetup, progress: Progress | None, observer: Callable[[float, np.ndarray], None] | None) -> None:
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


def _tip_lengths(robot: SpaceRobot) -> np.ndarray:
    """Distance from each appendage joint to its tip frame (l_f), for the deflection l_f sin φ_f."""
    lengths = []
    for jid, fid in zip(robot.appendage_joint_ids, robot.appendage_tip_frame_ids, strict=False):
        frame = robot.model.frames[fid]
        placement = frame.placement if frame.parentJoint == jid else pin.SE3.Identity()
        lengths.append(float(np.linalg.norm(placement.translation)))
    if len(lengths) < robot.n_app:
        lengths += [math.nan] * (robot.n_app - len(lengths))
    return np.array(lengths)


def panel_root_wrench_log(trial: Trial, robot: SpaceRobot) -> np.ndarray:
    """The 6-axis F/T reading at every panel root over a logged trial, (N, n_panels, 6) [N; N m].

    The loop's sensor reads one moment per panel (about the first joint axis); this recovers the
    full wrench of :func:`spacebot.model.orbit.panel_root_wrenches` at each control instant from the log:
    the plant's acceleration at t_k for the arm acceleration the servo applies over the period that
    starts there ((φ̇_m^d − φ̇_m) / Δt for the ideal servo, (φ̇_m^d − φ̇_m) / T for the lag), then
    RNEA. Rows are [force; moment] in each panel's root frame (x along the panel, y its normal). The
    last instant, which starts no period, repeats the one before. Rate and torque limits are those of
    the trial's config.
    """
    from spacebot.sim.config import ServoConfig, from_dict

    layouts = panel_layouts(robot)
    if not layouts:
        raise SpacebotError(f"{robot} has no solar panels (panel_root_wrench_log is for the 3-D servicers)")
    servo = from_dict(ServoConfig, trial.meta.get("config", {}).get("servo", {}))
    dt = trial.control_period_s
    plant = Plant(robot, servo, dt)
    model, data = robot.model, robot.model.createData()
    n = len(trial.t)
    out = np.empty((n, len(layouts), 6))
    for k in range(n):
        j = min(k, n - 2)
        q, v = trial.q[k], trial.v[k]
        cmd = np.clip(trial.qdot_m_cmd[j], -servo.rate_limit_radps, servo.rate_limit_radps)
        scale = servo.time_constant_s if servo.model == "lag" else dt
        a, _ = plant.accelerations(q, v, (cmd - v[robot.arm_v]) / scale)
        pin.rnea(model, data, q, v, a)
        out[k] = panel_root_wrenches(robot, data, layouts)
    return out


def save_meta(path: Path, meta: dict[str, Any]) -> None:
    path.write_text(json.dumps(meta, indent=2))
