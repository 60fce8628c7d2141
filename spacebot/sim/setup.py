"""One trial set up for either engine (:class:`TrialSetup`): the plant, the controller on its own model, the
sensors and the estimator, the input tables (sensor noise drawn up front, the desired end-point velocities) and
the log. :func:`spacebot.sim.build.build_trial` builds it from a config.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import cast

import numpy as np
import pinocchio as pin

from spacebot._version import __version__
from spacebot.control import Controller
from spacebot.errors import ParameterError
from spacebot.estimator import AppendageEstimator
from spacebot.model.robot import SpaceRobot
from spacebot.observer import ModalObserver
from spacebot.sim.config import RootJoint, TrialConfig, robot_config
from spacebot.sim.log import TrialLog, engine_widths
from spacebot.sim.meta import EngineName, TrialMeta
from spacebot.sim.plant import Plant
from spacebot.sim.robots import (  # noqa: F401  (the names these had here before the builder)
    TASK_ROW_RANK,
    appendage_blocks,
    measured_joints,
    model_joints,
    plant_robot,
    robot_for,
    task_robot,
)
from spacebot.sim.sensors import MocapTable, SensorSuite
from spacebot.sim.trial import Trial, TrialDiverged

Progress = Callable[[int, int], None]
"""Called as ``progress(steps_done, steps_total)`` every few hundred steps."""


DIVERGENCE_RATE = 1e3
"""A velocity component above this [m/s or rad/s] means the simulation diverged."""


def default_config(name: str = "") -> TrialConfig:
    """The default :class:`~spacebot.sim.config.TrialConfig` for robot ``name``: its experiment
    (:func:`spacebot.sim.experiments.experiment`).

    ``""`` and ``"paper"`` give the paper's experiment, a ``.urdf`` file :class:`~spacebot.sim.config.TrialConfig`'s
    defaults (with ``robot`` set to ``name``); an unknown name raises, listing the valid ones. The rule lives in the
    config layer (:func:`spacebot.sim.config.robot_config`), so that setting ``robot`` anywhere
    (``with_overrides``, ``--set robot=...``, a sweep axis) gives the same trial.
    """
    return robot_config(name)


MAX_LOG_VALUES = 500_000_000
"""The most values (rows × columns of float64, 4 GB) a trial's log may hold: a longer trial is refused
before anything is allocated. Rows: ``config.n_steps + 1``; columns: the widths of the engines' arrays
(:func:`spacebot.sim.log.engine_widths`). The log is held twice at the end (buffers and the trial), and the
sensor noise table beside it."""
LOG_COLUMNS_BOUND = 1000
"""More log columns than the robots here have (the paper's 46, the servicers' 64-92 with their beam plants): a
sweep loads a robot to check a trial against the cap only when the trial has more rows than
``MAX_LOG_VALUES / LOG_COLUMNS_BOUND`` (a robot with more columns is still checked when its trial starts)."""


def log_columns(robot: SpaceRobot) -> int:
    """Columns of a trial log of ``robot``: the widths of the engines' arrays, summed."""
    return sum(engine_widths(robot, len(measured_joints(robot))).values())


def check_log_size(config: TrialConfig, robot: SpaceRobot) -> None:
    """Refuse (:class:`~spacebot.errors.ParameterError`) a trial whose log would exceed :data:`MAX_LOG_VALUES`,
    with its size in GB, the limit and what to change."""
    rows, columns = config.n_steps + 1, log_columns(robot)
    if rows * columns > MAX_LOG_VALUES:
        size_gb, limit_gb = rows * columns * 8 / 1e9, MAX_LOG_VALUES * 8 / 1e9
        raise ParameterError(
            f"the trial's log would hold {rows:,} rows × {columns} columns = {size_gb:,.1f} GB "
            f"(duration_s = {config.duration_s:g} s at control_period_s = {config.control_period_s:g} s), "
            f"above the limit of {limit_gb:g} GB (spacebot.sim.setup.MAX_LOG_VALUES values); "
            "shorten duration_s or lengthen control_period_s"
        )


def initial_end_point(robot: SpaceRobot, q: np.ndarray) -> np.ndarray:
    """The end point of ``robot`` at configuration ``q``, world axes (3,) [m] (Pinocchio's forward kinematics)."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.end_point_frame_id].translation.copy()


def _matrix_or_diagonal(matrix: np.ndarray) -> tuple[float, ...] | tuple[tuple[float, ...], ...]:
    """A matrix of eq. (5) for the log: per joint where it is diagonal, else its rows."""
    if np.array_equal(matrix, np.diag(np.diag(matrix))):
        return tuple(np.diag(matrix).tolist())
    return tuple(tuple(row) for row in matrix.tolist())


def trial_meta(
    config: TrialConfig,
    robot: SpaceRobot,
    model: SpaceRobot,
    rate_map: np.ndarray,
    mode_hz: float,
    engine: EngineName,
) -> TrialMeta:
    """The trial's metadata: its config, the plant's robot and matrices, the model's joints and ``rate_map``
    (:func:`~spacebot.sim.robots.model_joints`), the mode frequency, the engine and the version."""
    return TrialMeta(
        config=config,
        urdf=robot.urdf_text,
        arm_joints=tuple(robot.arm_joints),
        appendage_joints=tuple(robot.appendage_joints),
        model_appendage_joints=tuple(model.appendage_joints),
        appendage_stiffness=_matrix_or_diagonal(robot.stiffness_matrix),
        appendage_damping=_matrix_or_diagonal(robot.damping_matrix),
        model_rate_map=tuple(tuple(row) for row in rate_map.tolist()),
        end_point_frame=robot.end_point_frame,
        root=cast(RootJoint, robot.root),  # checked by TrialMeta
        mode_frequency_hz=mode_hz,
        task_rows=tuple(robot.task_rows),
        panels=tuple(panel.name for panel in robot.panels),
        measured_appendage_joints=tuple(robot.appendage_joints[i] for i in measured_joints(robot)),
        engine=engine,
        spacebot_version=__version__,
    )


@dataclass
class TrialSetup:
    """One trial, set up in Python for either engine: the objects of the loop and its input tables.

    Attributes:
        config: the trial.
        robot: the plant's robot; ``believed``: the controller's and estimator's (its model of the
            robot, with ``config.model_error``): the same robot, or with the beam plant
            (``config.plant``) the paper's single virtual joint while the plant is a chain.
        plant, controller, estimator, sensors: the loop's parts (the Python engine steps them);
            ``estimator`` is eq. (19) over the ``measured`` joints.
        observer: the model-based observer when ``config.estimator.kind == "observer"`` (it then
            replaces ``estimator``), else None.
        measured: indices into φ_f of the joints the F/T sensors read (one reading each).
        feedback_joints, true_feedback: for each of the model's appendage joints, the plant's joint whose
            estimate is fed back; and the map of the plant's true φ̇_f to the model's (:func:`model_joints`).
        noise: the sensor noise of every read, drawn up front from the seed (``SensorSuite.noise_table``).
        xdot_des_next: ẋ_e^d(t_k + Δt) over the controlled rows, one row per control instant [m/s, rad/s].
        x_des_next: x_e^d(t_k + Δt), the desired end-point position from the plant's initial end point,
            world axes, one row per control instant [m] (the position feedback's, ``controller.position_gain_per_s``).
        mocap: the motion-capture frame held at each control instant (:meth:`SensorSuite.mocap_table`).
        n_rows: control instants logged, ``config.n_steps + 1``.
        log, meta: the log buffers and the trial's metadata (replaced, not mutated, when the trial
            stops early or the engine is picked).
        moving: per control instant, whether t_k + Δt is inside the move (t_k + Δt < t_f, where
            ``xdot_des_next`` comes from eq. 23 rather than eq. 22's rest): the phase of
            :func:`spacebot.control.reactionless_control` (``ControlInput.moving``).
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
    feedback_joints: np.ndarray
    true_feedback: np.ndarray
    noise: np.ndarray
    xdot_des_next: np.ndarray
    x_des_next: np.ndarray
    mocap: MocapTable
    n_rows: int
    log: TrialLog
    meta: TrialMeta
    moving: np.ndarray

    def model_feedback(self, v: np.ndarray, phidot_f_est: np.ndarray) -> np.ndarray:
        """φ̇_f of the controller's model: the plant's true rates (``controller.feedback = "true"``) or the
        estimates over the plant's φ_f, read at :attr:`feedback_joints`."""
        if self.config.controller.feedback == "true":
            return self.true_feedback @ v[self.robot.app_v]
        return phidot_f_est[self.feedback_joints]

    def trial(self) -> Trial:
        """The log so far as a :class:`Trial`."""
        return self.log.trial(self.robot, self.meta)

    def diverged(self, k: int) -> TrialDiverged:
        """The error for a divergence at step k (the log up to and including k)."""
        t = k * self.config.control_period_s
        self.meta = replace(self.meta, complete=False, error=f"diverged at step {k} (t = {t:.3f} s)")
        return TrialDiverged(
            f"the simulation diverged at step {k} (t = {t:.3f} s): non-finite or exploding state; "
            "try a smaller gain, a longer control period's substeps, or the relaxation option",
            self.trial(),
        )
