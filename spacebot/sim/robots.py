"""The robots of one trial, each built once from the config: the plant's, the controller's model, and the model
with the config's model error applied (what the controller and the estimator believe).

:func:`trial_robots` is the one place that turns a config into robots; the set-up, the shaper, the null-space
authority, the viewer and the clearance read its :class:`TrialRobots` rather than re-deriving them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from spacebot.dynamics import coupled_dynamics
from spacebot.errors import ParameterError, SpacebotError
from spacebot.model.appendage import modal_damping
from spacebot.model.registry import beam_robot, get_robot
from spacebot.model.robot import SpaceRobot
from spacebot.sim.config import TrialConfig

TASK_ROW_RANK = 1e-6
"""σ_min / σ_max of the arm's generalized Jacobian over the task rows, at the initial pose, below which the rows
are out of the arm's reach (:func:`task_robot`)."""


@dataclass(frozen=True)
class TrialRobots:
    """The robots of one trial.

    Attributes:
        model: the controller's model of the robot before model error, with the trial's task rows: the
            config's robot (one virtual joint per appendage, eq. 1-3).
        plant: what the plant simulates: ``model`` itself, or with ``plant.appendage = "beam"`` the beam chain
            the model's virtual joint stands for (same task rows).
        believed: ``model`` with ``config.model_error`` applied: the controller's and the estimator's robot.
    """

    model: SpaceRobot
    plant: SpaceRobot
    believed: SpaceRobot


def trial_robots(config: TrialConfig, robot: SpaceRobot | None = None) -> TrialRobots:
    """The robots of a trial of ``config``; ``robot`` is the config's robot already loaded (saves re-parsing)."""
    model = task_robot(config, robot or robot_for(config))
    plant = plant_robot(config, model)
    if plant is not model:
        plant = plant.with_task_rows(model.task_rows)
    return TrialRobots(model=model, plant=plant, believed=config.model_error.applied_to(model))


def robot_for(config: TrialConfig) -> SpaceRobot:
    """The robot ``config.robot`` names on ``config.root`` (the paper's by default), as described by its files."""
    return get_robot(config.robot or "paper", root=config.root)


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
            f"controller.task_rows = {list(rows)}: the arm of robot {config.robot or 'paper'!r} cannot move the end "
            f"point along all of {', '.join(names[r] for r in rows)} at its initial pose (its generalized Jacobian "
            f"over them is singular); the rows it reaches: {reachable} (the robot's own: {list(model.task_rows)})"
        )
    return model.with_task_rows(rows)
