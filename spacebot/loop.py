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
    """Preallocated log buffers, one row per control instant."""

    def __init__(self, n: int, robot: SpaceRobot) -> None:
        nq, nv, nm, nf = robot.model.nq, robot.model.nv, robot.n_arm, robot.n_app
        shapes = {
            "t": (), "q": (nq,), "v": (nv,), "x_e": (3,), "x_e_des": (3,), "xdot_e": (3,), "xdot_e_des": (3,),
            "phi_m": (nm,), "phidot_m": (nm,), "phi_f": (nf,), "phidot_f": (nf,), "phi_f_est": (nf,),
            "phidot_f_est": (nf,), "tau_ft": (nf,), "tip_deflection": (nf,), "base_attitude": (3,),
            "qdot_m_cmd": (nm,), "tau_m": (nm,), "momentum": (6,),
        }  # fmt: skip
        self.arrays = {k: np.full((n, *s), np.nan) for k, s in shapes.items()}
        self.n = 0

    def trial(self, robot: SpaceRobot, meta: dict[str, Any]) -> Trial:
        arrays = {k: a[: self.n].copy() for k, a in self.arrays.items()}
        names = tuple(robot.model.names[1:])
        return Trial(**arrays, joint_names=names, meta=meta)


def _meta(config: TrialConfig, robot: SpaceRobot, mode_hz: float) -> dict[str, Any]:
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
        "engine": "python",
        "spacebot_version": __version__,
        "complete": True,
        "error": None,
    }


def run_trial(
    config: TrialConfig | None = None,
    *,
    engine: str = "python",
    robot: SpaceRobot | None = None,
    progress: Progress | None = None,
    observer: Callable[[float, np.ndarray], None] | None = None,
) -> Trial:
    """Run one trial and return its log.

    Args:
        config: the trial (default: the paper's simultaneous-control experiment).
        engine: ``"python"``, the readable reference loop.
        robot: a loaded robot to use instead of ``config.robot`` (saves re-parsing in sweeps).
        progress: called as ``progress(done, total)`` every 250 steps.
        observer: called as ``observer(t, q)`` after every step (e.g. a live viewer).

    Raises:
        TrialDiverged: NaN or exploding state; ``exc.trial`` holds the log up to that step.
        TrialInterrupted: Ctrl-C; ``exc.trial`` holds the log so far (``meta["complete"] = False``).
    """
    config = config or TrialConfig()
    if engine != "python":
        raise SpacebotError(f"unknown engine {engine!r}; available: python")
    robot = robot or _robot_for(config)
    if robot.n_app != 1:
        raise SpacebotError(f"the paper's loop needs exactly one appendage joint, {robot} has {robot.n_app}")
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
    model, data = robot.model, robot.model.createData()
    fid = robot.end_point_frame_id
    tip_lengths = _tip_lengths(robot)
    n = config.n_steps + 1
    log = _Log(n, robot)
    meta = _meta(config, robot, mode_frequency_hz(robot, plant.q))
    A, rows = log.arrays, list(POSITION_ROWS)
    x0: np.ndarray | None = None
    try:
        for k in range(n):
            t = k * dt
            q, v = plant.q, plant.v
            pin.forwardKinematics(model, data, q, v)
            pin.updateFramePlacement(model, data, fid)
            x_e = data.oMf[fid].translation.copy()
            xdot_e = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear
            if x0 is None:
                x0 = x_e
            R_base = data.oMi[1].rotation
            attitude = pin.rpy.matrixToRpy(R_base)
            omega_world = R_base @ pin.getVelocity(model, data, 1, pin.LOCAL).angular
            phi_m, phidot_m = q[robot.arm_q], v[robot.arm_v]
            phi_f, phidot_f = q[robot.app_q], v[robot.app_v]
            tau_true = robot.stiffness * phi_f + robot.damping * phidot_f  # reaction on the base: −τ_f
            read = sensors.read(phi_m, phidot_m, attitude, omega_world, tau_true)
            phi_f_est, phidot_f_est = estimator.update(read.tau_ft)
            feedback = phidot_f if config.controller.feedback == "true" else phidot_f_est
            xdot_des_next = profile.velocity(t + dt)
            inp = ControlInput(read.base_attitude, read.phi_m, read.phidot_m, feedback, xdot_des_next[rows])
            cmd = controller.command(inp)
            A["t"][k] = t
            A["q"][k], A["v"][k] = q, v
            A["x_e"][k], A["xdot_e"][k] = x_e, xdot_e
            A["x_e_des"][k], A["xdot_e_des"][k] = profile.position(t, x0), profile.velocity(t)
            A["phi_m"][k], A["phidot_m"][k] = phi_m, phidot_m
            A["phi_f"][k], A["phidot_f"][k] = phi_f, phidot_f
            A["phi_f_est"][k], A["phidot_f_est"][k] = phi_f_est, phidot_f_est
            A["tau_ft"][k] = read.tau_ft
            A["tip_deflection"][k] = tip_lengths * np.sin(phi_f)
            A["base_attitude"][k] = attitude
            A["qdot_m_cmd"][k] = cmd
            A["momentum"][k] = pin.computeCentroidalMomentum(model, data, q, v).vector
            log.n = k + 1
            if not (np.all(np.isfinite(cmd)) and np.all(np.isfinite(v)) and np.abs(v).max() < DIVERGENCE_RATE):
                meta.update(complete=False, error=f"diverged at step {k} (t = {t:.3f} s)")
                raise TrialDiverged(
                    f"the simulation diverged at step {k} (t = {t:.3f} s): non-finite or exploding state; "
                    "try a smaller gain, a longer control period's substeps, or the relaxation option",
                    log.trial(robot, meta),
                )
            if k == n - 1:
                A["tau_m"][k] = A["tau_m"][k - 1] if k else 0.0
                break
            A["tau_m"][k] = plant.step(cmd).tau_m
            if observer is not None:
                observer(t + dt, plant.q)
            if progress is not None and (k % 250 == 0):
                progress(k, n - 1)
    except KeyboardInterrupt:
        meta.update(complete=False, error="interrupted")
        raise TrialInterrupted(log.trial(robot, meta)) from None
    if progress is not None:
        progress(n - 1, n - 1)
    return log.trial(robot, meta)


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
