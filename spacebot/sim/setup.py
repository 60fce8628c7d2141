"""One trial set up for either engine: the plant, the controller on its own model, the sensors and the
estimator, the input tables (sensor noise drawn up front, the desired end-point velocities) and the log.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import cast

import numpy as np
import pinocchio as pin

from spacebot._version import __version__
from spacebot.control import Controller
from spacebot.dynamics import coupled_dynamics, mode_frequency_hz
from spacebot.errors import ParameterError, SpacebotError
from spacebot.estimator import AppendageEstimator
from spacebot.model.appendage import modal_damping
from spacebot.model.registry import beam_robot, get_robot
from spacebot.model.robot import SpaceRobot
from spacebot.observer import ModalObserver, ObserverParams
from spacebot.sim._blas import one_blas_thread
from spacebot.sim.config import RootJoint, TrialConfig, robot_config
from spacebot.sim.log import TrialLog, engine_widths
from spacebot.sim.meta import EngineName, TrialMeta
from spacebot.sim.plant import Plant
from spacebot.sim.sensors import MocapTable, SensorSuite, preset
from spacebot.sim.shaping import ShapedProfile, tuned_shaper
from spacebot.sim.trajectory import Profile, QuinticProfile
from spacebot.sim.trial import Trial, TrialDiverged

Progress = Callable[[int, int], None]
"""Called as ``progress(steps_done, steps_total)`` every few hundred steps."""


DIVERGENCE_RATE = 1e3
"""A velocity component above this [m/s or rad/s] means the simulation diverged."""


def robot_for(config: TrialConfig) -> SpaceRobot:
    return get_robot(config.robot or "paper", root=config.root)


def default_config(name: str = "") -> TrialConfig:
    """The default :class:`~spacebot.sim.config.TrialConfig` for robot ``name``: its companion's trial defaults applied.

    ``""``, ``"paper"`` and ``.urdf`` files without ``trial_defaults`` give the paper's defaults (with
    ``robot`` set to ``name``); an unknown name raises, listing the valid ones. The rule lives in the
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


def measured_joints(robot: SpaceRobot) -> np.ndarray:
    """Indices into φ_f of the joints the F/T sensors read (the companion's ``ft_joints``: each panel's
    first joint, else every joint)."""
    return np.array(robot.ft_index, dtype=int)


def plant_robot(config: TrialConfig, model: SpaceRobot) -> SpaceRobot:
    """The robot the plant simulates: ``model`` itself, or with ``plant.appendage = "beam"`` the beam plant of the
    config's robot (:func:`spacebot.model.registry.beam_robot`): the paper robot's cantilever, or each of a
    servicer's panels, as ``plant.beam_joints`` virtual joints with the beam's first modes, on ``model``'s root
    joint, every mode of every appendage damped by ``plant.beam_damping_ratio``
    (:func:`spacebot.model.appendage.modal_damping`, applied appendage by appendage)."""
    if config.plant.appendage != "beam":
        return model
    name = "paper" if not config.robot or config.robot.endswith(".urdf") else config.robot
    if name == "paper" and (model.n_app != 1 or model.panels):
        raise SpacebotError(
            f"the beam plant replaces the paper robot's single virtual joint; {model} is not it: "
            "use plant.appendage = 'virtual-joint'"
        )
    if name != "paper" and (len(model.panels) != model.n_app or not model.panels):
        raise SpacebotError(
            f"the beam plant replaces each panel's single virtual joint; {model} is not it: "
            "use plant.appendage = 'virtual-joint'"
        )
    chain = beam_robot(config.plant.beam_joints, root=model.root, robot=name)  # type: ignore[arg-type]
    inertia, stiffness = chain.fixed_base_appendage_inertia(), chain.stiffness_matrix
    damping = np.zeros_like(stiffness)
    for block in appendage_blocks(chain):
        cell = np.ix_(block, block)
        damping[cell] = modal_damping(inertia[cell], stiffness[cell], config.plant.beam_damping_ratio)
    return chain.with_damping(damping)


def appendage_blocks(robot: SpaceRobot) -> list[np.ndarray]:
    """Indices into φ_f of each appendage (each panel's joints; the paper robot's one appendage: all of them)."""
    if not robot.panels:
        return [np.arange(robot.n_app)]
    index = {name: i for i, name in enumerate(robot.appendage_joints)}
    return [np.array([index[j] for j in panel.joints]) for panel in robot.panels]


def model_joints(robot: SpaceRobot, model: SpaceRobot) -> tuple[np.ndarray, np.ndarray]:
    """Where the model's appendage joints are read in the plant's φ_f, and the plant's rates in the model's
    coordinates.

    Returns ``(joints, rate_map)``: for each appendage joint of ``model`` (the controller's model before model
    error), the index into the plant's φ_f whose estimate (eq. 19, in the model's coordinates already) is fed
    back for it; and the matrix T (n_model × n_plant) that turns the plant's true φ̇_f into the model's
    (``controller.feedback = "true"``, Fig. 9(d), the estimator's error). The same robot: every joint itself,
    T = I. The beam plant: the root joint, whose F/T moment the model reads as K_f φ_f, so the chain's root
    spring moment (K φ_f)₁ is the model's K_f φ_f: T = K[root, :] / K_f, the plant's equivalent one-joint rate.
    """
    if robot is model:
        return np.arange(model.n_app), np.eye(model.n_app)
    root = measured_joints(robot)
    if len(root) != model.n_app:
        raise SpacebotError(f"the plant's F/T sensors read {len(root)} joints, the model has {model.n_app}")
    return root, robot.stiffness_matrix[root] / model.stiffness[:, None]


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


def _meta(
    config: TrialConfig,
    robot: SpaceRobot,
    model: SpaceRobot,
    rate_map: np.ndarray,
    mode_hz: float,
    engine: EngineName,
) -> TrialMeta:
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


TASK_ROW_RANK = 1e-6
"""σ_min / σ_max of the arm's generalized Jacobian over the task rows, at the initial pose, below which the rows
are out of the arm's reach (:func:`task_robot`)."""


def task_robot(config: TrialConfig, model: SpaceRobot) -> SpaceRobot:
    """``model`` with the task rows the trial controls: ``controller.task_rows`` where given (checked: no more rows
    than arm joints, and the arm able to move the end point along each, the generalized Jacobian J_gm over them of
    full row rank at the initial pose), else the robot's own."""
    rows = config.controller.task_rows
    if not rows or tuple(rows) == tuple(model.task_rows):
        return model
    if len(rows) > model.n_arm:
        raise ParameterError(
            f"controller.task_rows = {list(rows)} asks for {len(rows)} end-point rows of an arm of {model.n_arm} "
            f"joints; give at most {model.n_arm} (the robot's own: {list(model.task_rows)})"
        )
    J_gm = coupled_dynamics(model, model.initial_configuration(), np.zeros(model.model.nv)).J_gm
    sigma = np.linalg.svd(J_gm[list(rows)], compute_uv=False)
    if not sigma[-1] > TASK_ROW_RANK * max(float(sigma[0]), 1e-300):
        names = "x y z roll pitch yaw".split()
        reachable = [r for r in range(6) if np.linalg.norm(J_gm[r]) > TASK_ROW_RANK * float(np.abs(J_gm).max())]
        raise ParameterError(
            f"controller.task_rows = {list(rows)}: the arm of robot {config.robot or 'paper'!r} cannot move the end point along all of "
            f"{', '.join(names[r] for r in rows)} at its initial pose (its generalized Jacobian over them is "
            f"singular); the rows it reaches: {reachable} (the robot's own: {list(model.task_rows)})"
        )
    return model.with_task_rows(rows)


@one_blas_thread()
def prepare_trial(config: TrialConfig, robot: SpaceRobot | None = None, engine: EngineName = "python") -> TrialSetup:
    """Build the loop's parts and input tables for ``config`` (``robot`` saves re-parsing the URDF).

    ``robot`` (or the config's) is the controller's model; the plant simulates it too, or with
    ``plant.appendage = "beam"`` the beam chain that the model's single virtual joint stands for. The small
    matrices of the setup are computed on one BLAS thread (:func:`~spacebot.sim._blas.one_blas_thread`), so that
    no BLAS worker is left spinning beside the loop that follows.
    """
    model = task_robot(config, robot or robot_for(config))
    robot = plant_robot(config, model)
    if robot is not model:
        robot = robot.with_task_rows(model.task_rows)
    check_log_size(config, robot)
    if config.robot in ("", "paper") and model.panels:
        raise SpacebotError(
            f"config.robot is {config.robot or 'the paper'!r} but the robot given has solar panels: set "
            "config.robot to its name (e.g. 'orbit-panda'), which selects its task rows and sensors"
        )
    if robot.n_app < 1:
        raise SpacebotError(f"the loop needs at least one appendage joint, {robot} has none")
    dt = config.control_period_s
    plant = Plant(
        robot, config.servo, dt, config.substeps, drift=config.plant
    )  # the velocity loop: on a copy with armature
    plant.q[robot.app_q] = config.initial_appendage_rad
    believed = config.model_error.applied_to(model)
    task_rows = model.task_rows
    controller = Controller(believed, config.controller, dt, task_rows)
    sensor_params = preset(config.sensors.preset)
    sensors = SensorSuite(sensor_params, seed=config.sensors.seed, control_period_s=dt)
    measured = measured_joints(robot)
    feedback_joints, true_feedback = model_joints(robot, model)
    # eq. (19) divides each reading by the model's K_f of the joint it stands for
    model_of_measured = [int(np.flatnonzero(feedback_joints == j)[0]) for j in measured]
    estimator = AppendageEstimator(
        believed.stiffness[model_of_measured], dt, config.estimator.cutoff_hz, order=config.estimator.order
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
    quintic = QuinticProfile(traj.distance_m, traj.duration_s, traj.direction)
    profile: Profile = quintic
    if config.controller.kind == "shaped":  # eq. (25) on the quintic convolved with the model's shaper
        profile = ShapedProfile(quintic, tuned_shaper(config.controller.shaper, believed))
    n = config.n_steps + 1
    t = np.arange(n) * dt
    # [linear; angular]: the angular rows (6-D tasks) are zero, the hand holds its initial orientation
    xdot_6 = np.hstack([profile.velocity(t + dt).reshape(n, 3), np.zeros((n, 3))])
    xdot_des_next = np.ascontiguousarray(xdot_6[:, list(task_rows)])
    x_des_next = np.ascontiguousarray(profile.position(t + dt, initial_end_point(robot, plant.q)).reshape(n, 3))
    moving = t + dt < profile.duration_s  # the rows whose ẋ_e^d is eq. (23)'s, not eq. (22)'s rest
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
        feedback_joints=feedback_joints,
        true_feedback=true_feedback,
        noise=sensors.noise_table(n, robot.n_arm, len(measured)),
        xdot_des_next=xdot_des_next,
        x_des_next=x_des_next,
        mocap=sensors.mocap_table(n),
        n_rows=n,
        log=TrialLog(n, robot, dt, profile, len(measured)),
        meta=_meta(config, robot, believed, true_feedback, mode_frequency_hz(robot, plant.q), engine),
        moving=moving,
    )
