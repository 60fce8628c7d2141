"""The named starting points of a trial: the paper's experiment as the paper ran it, its idealised case and each
robot's own experiment. Start from one and change what the study changes
(:func:`~spacebot.sim.config.with_overrides`)::

    config = with_overrides(paper_experiment(), {"controller.D_c": 2.0})

``spacebot compare`` starts from :func:`experiment` of its ``--robot`` (the paper robot's by default), and
``--ideal`` from :func:`idealised`.
"""

from __future__ import annotations

from spacebot.sim.config import IDEAL_OVERRIDES, TrialConfig, robot_config, with_overrides


def experiment(robot: str = "paper") -> TrialConfig:
    """The experiment of ``robot`` (a name from ``spacebot robots`` or a ``.urdf`` file): the paper robot's is
    :func:`paper_experiment`, a servicer's its own gains, path and sensors on its panels' beam plant."""
    return robot_config(robot)


def paper_experiment() -> TrialConfig:
    """Experiment (ii) as the paper ran it (Sec. IV): the cantilever beam in the plant (its first four modes), a
    geared servo's velocity loop, the lab's sensors, the controller's model one virtual joint (eq. 1-3), eq. (18)
    with the authority null space and eq. (19)'s estimator at 2 Hz."""
    return robot_config("paper")


def idealised(robot: str = "paper") -> TrialConfig:
    """The idealised case of ``robot``'s experiment: the plant is the controller's model (one virtual joint per
    appendage), the servos reach each command within the period and the sensors are exact; the law and its gains
    are the experiment's."""
    return with_overrides(robot_config(robot), dict(IDEAL_OVERRIDES))
