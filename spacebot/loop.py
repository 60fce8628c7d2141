"""The 500 Hz control loop: sensors → estimator → controller → plant, with zero-order hold.

``run_trial(config)`` runs one trial of the paper's experiment and returns its :class:`Trial` log.
At each control instant t_k = k Δt the loop samples the sensors, updates the eq. (19) estimator,
computes φ̇_m^d with the configured law for the desired end-point velocity at t_k + Δt (the rate
the ideal servo reaches by the end of the period), and advances the plant one period.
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

from spacebot.config import TrialConfig, to_dict
from spacebot.control import ControlInput, Controller
from spacebot.dynamics import POSITION_ROWS, coupled_dynamics
from spacebot.errors import SpacebotError
from spacebot.estimator import AppendageEstimator
from spacebot.plant import Plant
from spacebot.robot import SpaceRobot, load_robot
from spacebot.sensors import SensorSuite, preset
from spacebot.trajectory import QuinticProfile
from spacebot.trial import Trial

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
    return load_robot(config.robot or None, root=config.root)  # type: ignore[arg-type]


def mode_frequency_hz(robot: SpaceRobot, q: np.ndarray) -> float:
    """Frequency of the appendage mode with the arm held and the base free: sqrt(K_f / Ĥ_f) / 2π."""
    dyn = coupled_dynamics(robot, q, np.zeros(robot.model.nv))
    return float(np.sqrt(robot.stiffness[0] / dyn.H_hat_f[0, 0]) / (2 * np.pi)) if robot.n_app else float("nan")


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

    def __init__(self, n: int, robot: SpaceRobot, dt: float, profile: QuinticProfile) -> None:
        nq, nv, nm, nf = robot.model.nq, robot.model.nv, robot.n_arm, robot.n_app
        widths = {
            "q": nq, "v": nv, "x_e": 3, "xdot_e": 3, "phi_f_est": nf, "phidot_f_est": nf, "tau_ft": nf,
            "base_attitude": 3, "qdot_m_cmd": nm, "tau_m": nm, "momentum": 6,
        }  # fmt: skip
        self.arrays = {k: np.full((n, w), np.nan) for k, w in widths.items()}
        self.n = 0
        self.dt, self.profile = dt, profile
        self.tip_lengths = _tip_lengths(robot)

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
            tip_deflection=self.tip_lengths * np.sin(q[:, robot.app_q]),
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
        plant, controller, estimator, sensors: the loop's parts (the Python engine steps them).
        noise: the sensor noise of every read, drawn up front from the seed (``SensorSuite.noise_table``).
        xdot_des_next: ẋ_e^d(t_k + Δt) over the controlled rows, one row per control instant [m/s].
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
    controller = Controller(believed, config.controller, dt)
    sensors = SensorSuite(preset(config.sensors.preset), seed=config.sensors.seed)
    estimator = AppendageEstimator(believed.stiffness, dt, config.estimator.cutoff_hz, order=config.estimator.order)
    traj = config.trajectory
    profile = QuinticProfile(traj.distance_m, traj.duration_s, traj.direction)
    n = config.n_steps + 1
    t = np.arange(n) * dt
    xdot_des_next = np.ascontiguousarray(profile.velocity(t + dt).reshape(n, 3)[:, list(POSITION_ROWS)])
    return TrialSetup(
        config=config,
        robot=robot,
        believed=believed,
        plant=plant,
        controller=controller,
        estimator=estimator,
        sensors=sensors,
        noise=sensors.noise_table(n, robot.n_arm, robot.n_app),
        xdot_des_next=xdot_des_next,
        n_rows=n,
        log=_Log(n, robot, dt, profile),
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
        engine: ``"compiled"`` (the C++ loop of :mod:`spacebot.engine`) or ``"python"`` (the
            readable reference); default: compiled when the extension is built, else python.
        robot: a loaded robot to use instead of ``config.robot`` (saves re-parsing in sweeps).
        progress: called as ``progress(done, total)`` every 250 steps or so.
        observer: called as ``observer(t, q)`` with the plant's state (e.g. a live viewer): after
            every step with the python engine, after every chunk of
            :data:`spacebot.engine.CHUNK_STEPS` steps with the compiled one.

    Raises:
        TrialDiverged: NaN or exploding state; ``exc.trial`` holds the log up to that step.
        TrialInterrupted: Ctrl-C; ``exc.trial`` holds the log so far (``meta["complete"] = False``).
        SpacebotError: an unknown engine, or ``engine="compiled"`` when the extension is not built.
    """
    from spacebot.engine import resolve_engine, run_compiled

    config = config or TrialConfig()
    engine = resolve_engine(engine)
    setup = prepare_trial(config, robot, engine)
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
    model, data = robot.model, robot.model.createData()
    fid = robot.end_point_frame_id
    arm_q, arm_v, app_q, app_v = robot.arm_q, robot.arm_v, robot.app_q, robot.app_v
    stiffness, damping = robot.stiffness, robot.damping
    true_feedback = s.config.controller.feedback == "true"
    dt, n, log = s.config.control_period_s, s.n_rows, s.log
    A = log.arrays
    for k in range(n):
        q, v = plant.q, plant.v
        pin.forwardKinematics(model, data, q, v)
        A["x_e"][k] = pin.updateFramePlacement(model, data, fid).translation
        A["xdot_e"][k] = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear
        R_base = data.oMi[1].rotation
        attitude = pin.rpy.matrixToRpy(R_base)
        omega_world = R_base @ data.v[1].angular  # the gyroscope's rate, in the world frame
        phi_f, phidot_f = q[app_q], v[app_v]
        tau_true = stiffness * phi_f + damping * phidot_f  # reaction on the base: −τ_f
        read = sensors.read(q[arm_q], v[arm_v], attitude, omega_world, tau_true, noise=s.noise[k])
        phi_f_est, phidot_f_est = estimator.update(read.tau_ft)
        feedback = phidot_f if true_feedback else phidot_f_est
        inp = ControlInput(read.base_attitude, read.phi_m, read.phidot_m, feedback, s.xdot_des_next[k])
        cmd = controller.command(inp)
        A["q"][k], A["v"][k] = q, v
        A["phi_f_est"][k], A["phidot_f_est"][k] = phi_f_est, phidot_f_est
        A["tau_ft"][k] = read.tau_ft
        A["base_attitude"][k] = attitude
        A["qdot_m_cmd"][k] = cmd
        A["momentum"][k] = pin.computeCentroidalMomentum(model, data).vector  # the kinematics of (q, v) above
        log.n = k + 1
        # NaN fails the comparison; a command is bounded by max_command_radps, so its sum cannot overflow
        if not (float(np.abs(v).max()) < DIVERGENCE_RATE and math.isfinite(float(cmd.sum()))):
            raise s.diverged(k)
        if k == n - 1:
            A["tau_m"][k] = A["tau_m"][k - 1] if k else 0.0
            break
        A["tau_m"][k] = plant.step(cmd).tau_m
        if observer is not None:
            observer(k * dt + dt, plant.q)
        if progress is not None and (k % 250 == 0):
            progress(k, n - 1)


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


def save_meta(path: Path, meta: dict[str, Any]) -> None:
    path.write_text(json.dumps(meta, indent=2))
