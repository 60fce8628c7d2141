"""The builder: a trial's config goes in, its robots, its parts and its input tables come out.

:func:`build_trial` is the one straight line from a :class:`~spacebot.sim.config.TrialConfig` to a trial both
engines can run (:class:`~spacebot.sim.setup.TrialSetup`):

- the robots, each built once (:func:`spacebot.sim.robots.trial_robots`): the plant's, the controller's model
  and the model with its error applied;
- the parts, each from its own config section: the plant (``plant``, ``servo``), the controller
  (``controller``), the sensors (``sensors``), eq. (19)'s estimator or the observer (``estimator``) and the
  end-point profile of eq. (22)-(24), shaped or not (``trajectory``, ``controller.kind``);
- the inputs: the sensor noise drawn up front from the seed, the desired end-point path, the motion-capture
  frames, and the log buffers.
"""

from __future__ import annotations

import numpy as np

from spacebot.control import Controller
from spacebot.dynamics import mode_frequency_hz
from spacebot.errors import SpacebotError
from spacebot.estimator import AppendageEstimator
from spacebot.model.robot import SpaceRobot
from spacebot.observer import ModalObserver, ObserverParams
from spacebot.sim._blas import one_blas_thread
from spacebot.sim.config import EstimatorConfig, TrialConfig
from spacebot.sim.log import TrialLog
from spacebot.sim.meta import EngineName
from spacebot.sim.plant import Plant
from spacebot.sim.robots import TrialRobots, measured_joints, model_joints, trial_robots
from spacebot.sim.sensors import SensorParams, SensorSuite, preset
from spacebot.sim.setup import TrialSetup, check_log_size, initial_end_point, trial_meta
from spacebot.sim.shaping import ShapedProfile, tuned_shaper
from spacebot.sim.trajectory import Profile, QuinticProfile


@one_blas_thread()
def build_trial(
    config: TrialConfig,
    robot: SpaceRobot | None = None,
    engine: EngineName = "python",
    robots: TrialRobots | None = None,
) -> TrialSetup:
    """The trial of ``config`` with every part and input table built, ready for either engine.

    The small matrices of the setup are computed on one BLAS thread (:func:`~spacebot.sim._blas.one_blas_thread`),
    so that no BLAS worker is left spinning beside the loop that follows.

    Args:
        config: the trial.
        robot: the config's robot already loaded (saves re-parsing the URDF).
        engine: the engine recorded in the trial's meta.
        robots: the trial's robots already built (:func:`~spacebot.sim.robots.trial_robots`), e.g. by a caller
            that showed them in the viewer first.
    """
    robots = robots or trial_robots(config, robot)
    plant_robot, model, believed = robots.plant, robots.model, robots.believed
    check_log_size(config, plant_robot)
    if config.robot in ("", "paper") and model.panels:
        raise SpacebotError(
            f"config.robot is {config.robot or 'the paper'!r} but the robot given has solar panels: set "
            "config.robot to its name (e.g. 'orbit-panda'), which selects its task rows and sensors"
        )
    if plant_robot.n_app < 1:
        raise SpacebotError(f"the loop needs at least one appendage joint, {plant_robot} has none")
    dt = config.control_period_s
    plant = Plant(plant_robot, config.servo, dt, config.substeps, drift=config.plant)
    plant.q[plant_robot.app_q] = config.initial_appendage_rad
    controller = Controller(believed, config.controller, dt, model.task_rows)
    sensor_params = preset(config.sensors.preset)
    sensors = SensorSuite(sensor_params, seed=config.sensors.seed, control_period_s=dt)
    measured = measured_joints(plant_robot)
    feedback_joints, true_feedback = model_joints(plant_robot, model)
    estimator = build_estimator(config.estimator, believed, measured, feedback_joints, dt)
    observer = build_observer(config.estimator, sensor_params, believed, measured, dt)
    profile = build_profile(config, believed)
    n = config.n_steps + 1
    t = np.arange(n) * dt
    # [linear; angular]: the angular rows (6-D tasks) are zero, the hand holds its initial orientation
    xdot_6 = np.hstack([profile.velocity(t + dt).reshape(n, 3), np.zeros((n, 3))])
    xdot_des_next = np.ascontiguousarray(xdot_6[:, list(model.task_rows)])
    x_des_next = np.ascontiguousarray(profile.position(t + dt, initial_end_point(plant_robot, plant.q)).reshape(n, 3))
    moving = t + dt < profile.duration_s  # the rows whose ẋ_e^d is eq. (23)'s, not eq. (22)'s rest
    mode_hz = mode_frequency_hz(plant_robot, plant.q)
    return TrialSetup(
        config=config,
        robot=plant_robot,
        believed=believed,
        plant=plant,
        controller=controller,
        estimator=estimator,
        sensors=sensors,
        observer=observer,
        measured=measured,
        feedback_joints=feedback_joints,
        true_feedback=true_feedback,
        noise=sensors.noise_table(n, plant_robot.n_arm, len(measured)),
        xdot_des_next=xdot_des_next,
        x_des_next=x_des_next,
        mocap=sensors.mocap_table(n),
        n_rows=n,
        log=TrialLog(n, plant_robot, dt, profile, len(measured)),
        meta=trial_meta(config, plant_robot, believed, true_feedback, mode_hz, engine),
        moving=moving,
    )


def build_estimator(
    section: EstimatorConfig, believed: SpaceRobot, measured: np.ndarray, feedback_joints: np.ndarray, dt: float
) -> AppendageEstimator:
    """Eq. (19) over the ``measured`` joints: each reading divided by the model's K_f of the joint it stands for."""
    model_of_measured = [int(np.flatnonzero(feedback_joints == j)[0]) for j in measured]
    return AppendageEstimator(believed.stiffness[model_of_measured], dt, section.cutoff_hz, order=section.order)


def build_observer(
    section: EstimatorConfig, sensors: SensorParams, believed: SpaceRobot, measured: np.ndarray, dt: float
) -> ModalObserver | None:
    """The model-based observer when ``estimator.kind = "observer"`` (it then replaces eq. 19), else None."""
    if section.kind != "observer":
        return None
    ft = sensors.ft_torque
    q_w = section.observer_disturbance_nm_per_sqrt_hz
    if ft.std > 0.0 or ft.quantum > 0.0:
        params = ObserverParams.for_sensor(ft, disturbance_nm_per_sqrt_hz=q_w)
    else:  # ideal sensors: the default sensor noise keeps R > 0
        params = ObserverParams(disturbance_nm_per_sqrt_hz=q_w)
    return ModalObserver.from_robot(believed, dt, params, measured=measured.tolist())


def build_profile(config: TrialConfig, believed: SpaceRobot) -> Profile:
    """The desired end-point profile: the quintic of eq. (22)-(24), convolved with the model's shaper for
    ``controller.kind = "shaped"`` (eq. 25 on the shaped path)."""
    traj = config.trajectory
    quintic = QuinticProfile(traj.distance_m, traj.duration_s, traj.direction)
    if config.controller.kind == "shaped":
        return ShapedProfile(quintic, tuned_shaper(config.controller.shaper, believed))
    return quintic
