"""The named starting points: the paper's experiment as Sec. IV ran it, its idealised case, each robot's own."""

from __future__ import annotations

import dataclasses

import pytest

import spacebot
from spacebot.sim.experiments import experiment, idealised, paper_experiment


def test_paper_experiment_is_the_real_robot_with_the_simple_model() -> None:
    """The plant is the beam (not the controller's one virtual joint), the servo a geared velocity loop, the sensors
    the lab's; the controller's model is the single virtual joint of eq. (1)-(3), eq. (19) filtered at 2 Hz."""
    config = paper_experiment()
    assert config.robot == "paper"
    assert (config.plant.appendage, config.servo.model, config.sensors.preset) == ("beam", "velocity-loop", "lab")
    assert config.controller.kind == "simultaneous" and config.controller.null_space == "authority"
    assert (config.estimator.kind, config.estimator.cutoff_hz) == ("eq19", 2.0)
    assert config == experiment() == experiment("paper")


@pytest.mark.parametrize("robot", ["paper", "orbit-panda", "orbit-ur5"])
def test_idealised_changes_the_plant_servo_and_sensors_only(robot: str) -> None:
    real, ideal = experiment(robot), idealised(robot)
    assert (ideal.plant.appendage, ideal.servo.model, ideal.sensors.preset) == ("virtual-joint", "ideal", "ideal")
    same = [f.name for f in dataclasses.fields(real) if f.name not in ("plant", "servo", "sensors")]
    assert [getattr(ideal, name) for name in same] == [getattr(real, name) for name in same]


def test_servicer_experiment_is_its_own() -> None:
    """A servicer moves its hand along its own path with its own sensors, on the beam plant of its panels."""
    panda, paper = experiment("orbit-panda"), paper_experiment()
    assert panda.robot == "orbit-panda" and panda.plant.appendage == "beam" and panda.sensors.preset == "servicer"
    assert panda.trajectory != paper.trajectory


def test_the_experiments_are_public() -> None:
    assert spacebot.paper_experiment() == paper_experiment() and spacebot.idealised() == idealised()
