"""The robot object: index sets by name, initial configuration, and clear errors on bad input."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import spacebot
from spacebot.model.robot import DEFAULT_URDF


def test_index_sets_come_from_names(robot: spacebot.SpaceRobot) -> None:
    model = robot.model
    assert robot.arm_joints == ("arm_joint1", "arm_joint2", "arm_joint3")
    assert robot.appendage_joints == ("appendage_joint",)
    # Pinocchio puts the appendage (first in the file) before the arm: names, not positions, decide.
    assert model.getJointId("appendage_joint") < model.getJointId("arm_joint1")
    for name, iq, iv in zip(robot.arm_joints, robot.arm_q, robot.arm_v, strict=True):
        assert model.joints[model.getJointId(name)].idx_q == iq
        assert model.joints[model.getJointId(name)].idx_v == iv
    assert sorted(np.r_[np.arange(robot.n_base), robot.joint_v]) == list(range(model.nv))


def test_model_is_micro_gravity_and_table_one(robot: spacebot.SpaceRobot) -> None:
    assert np.all(robot.model.gravity.linear == 0)
    app = spacebot.PAPER_ROBOT.appendage
    assert robot.total_mass_kg == pytest.approx(8.170 + 0.555 + 0.621 + 0.267 + app.tip_mass_kg + app.beam_mass_kg)
    assert robot.stiffness.tolist() == [0.556]
    assert 0 < robot.damping[0] < 0.01


def test_initial_configuration(robot: spacebot.SpaceRobot, planar_robot: spacebot.SpaceRobot) -> None:
    for r in (robot, planar_robot):
        q = r.initial_configuration()
        np.testing.assert_allclose(np.degrees(r.arm_angles(q)), [90, -45, -45])
        assert r.appendage_angles(q).tolist() == [0.0]
        assert r.base_yaw(q) == 0.0
    assert robot.initial_configuration()[:7].tolist() == [0, 0, 0, 0, 0, 0, 1]


def test_locked_model_removes_appendage(robot: spacebot.SpaceRobot) -> None:
    rigid = robot.locked_model()
    assert rigid.nv == robot.model.nv - 1
    assert not rigid.existJointName("appendage_joint")


@pytest.fixture
def robot_copy(tmp_path: Path) -> Path:
    """A copy of the paper robot's URDF and companion, to break in tests."""
    for suffix in (".urdf", ".spacebot.json"):
        shutil.copy(DEFAULT_URDF.with_name("paper_robot" + suffix), tmp_path / ("paper_robot" + suffix))
    return tmp_path / "paper_robot.urdf"


def test_missing_urdf(tmp_path: Path) -> None:
    with pytest.raises(spacebot.URDFError, match="not found"):
        spacebot.load_robot(tmp_path / "nope.urdf")


def test_malformed_urdf(robot_copy: Path) -> None:
    robot_copy.write_text("<robot name='x'><link name='base'>")
    with pytest.raises(spacebot.URDFError, match="cannot parse"):
        spacebot.load_robot(robot_copy)


def test_missing_companion(robot_copy: Path) -> None:
    robot_copy.with_name("paper_robot.spacebot.json").unlink()
    with pytest.raises(spacebot.URDFError, match="companion"):
        spacebot.load_robot(robot_copy)


def _edit_companion(urdf: Path, edit) -> None:
    path = urdf.with_name("paper_robot.spacebot.json")
    doc = json.loads(path.read_text())
    edit(doc)
    path.write_text(json.dumps(doc))


def test_missing_joint_lists_joints(robot_copy: Path) -> None:
    _edit_companion(robot_copy, lambda d: d.update(arm_joints=["arm_joint1", "elbow", "arm_joint3"]))
    with pytest.raises(spacebot.JointNotFound, match=r"'elbow'.*joints: appendage_joint, arm_joint1"):
        spacebot.load_robot(robot_copy)


def test_missing_frame_lists_frames(robot_copy: Path) -> None:
    _edit_companion(robot_copy, lambda d: d.update(end_point_frame="gripper"))
    with pytest.raises(spacebot.FrameNotFound, match=r"'gripper'.*end_point"):
        spacebot.load_robot(robot_copy)


def test_non_revolute_passive_joint(robot_copy: Path) -> None:
    robot_copy.write_text(
        robot_copy.read_text().replace(
            'name="appendage_joint" type="revolute"', 'name="appendage_joint" type="prismatic"'
        )
    )
    with pytest.raises(spacebot.URDFError, match=r"appendage_joint.*revolute"):
        spacebot.load_robot(robot_copy)


@pytest.mark.parametrize("k", [0.0, -0.5])
def test_non_positive_stiffness(robot_copy: Path, k: float) -> None:
    _edit_companion(robot_copy, lambda d: d["passive_joints"]["appendage_joint"].update(stiffness_nm_per_rad=k))
    with pytest.raises(spacebot.ParameterError, match="stiffness must be positive"):
        spacebot.load_robot(robot_copy)


def test_nan_state_rejected(robot: spacebot.SpaceRobot) -> None:
    q = robot.initial_configuration()
    q[8] = np.nan
    with pytest.raises(spacebot.StateError, match=r"indices \[8\]"):
        spacebot.coupled_dynamics(robot, q, np.zeros(robot.model.nv))
    with pytest.raises(spacebot.StateError, match="shape"):
        spacebot.coupled_dynamics(robot, robot.initial_configuration(), np.zeros(3))


def test_unknown_root() -> None:
    with pytest.raises(spacebot.ParameterError, match="free-flyer, planar"):
        spacebot.load_robot(root="fixed")  # type: ignore[arg-type]


def test_shared_arrays_are_read_only(robot: spacebot.SpaceRobot) -> None:
    """Controllers, estimators and plants share the robot's arrays: none of them can change K_f for the others."""
    for name in ("stiffness", "damping", "initial_arm_angles_rad", "arm_q", "arm_v", "app_q", "app_v", "joint_v"):
        array = getattr(robot, name)
        assert not array.flags.writeable, name
        with pytest.raises(ValueError, match="read-only"):
            array[0] = array[0]
    perturbed = robot.perturbed(stiffness=0.1)  # a perturbed copy is a new array, read-only too
    assert perturbed.stiffness[0] == pytest.approx(1.1 * robot.stiffness[0]) and not perturbed.stiffness.flags.writeable
    assert robot.stiffness.tolist() == [0.556]


def test_what_the_robot_needs_comes_from_its_companion(robot_copy: Path) -> None:
    """Task rows and F/T joints are read from the companion file, not from tables in code; a robot from a file has
    no experiment of its own: its trials start from TrialConfig's defaults."""
    from spacebot.sim.config import TrialConfig
    from spacebot.sim.setup import default_config, measured_joints

    paper = spacebot.load_robot(robot_copy)
    assert (paper.task_rows, paper.ft_joints, paper.panels) == ((0, 1), ("appendage_joint",), ())
    _edit_companion(robot_copy, lambda d: d.update(task_rows=[0, 1, 5]))
    edited = spacebot.load_robot(robot_copy)
    assert edited.task_rows == (0, 1, 5) and edited.locked().task_rows == (0, 1, 5)
    assert default_config(str(robot_copy)) == TrialConfig(robot=str(robot_copy))
    assert measured_joints(edited).tolist() == [0]


def test_a_companion_file_describes_the_robot_only(robot_copy: Path) -> None:
    """Trial settings in a companion file are refused, naming them and where they belong (a trial config file)."""
    _edit_companion(robot_copy, lambda d: d.update(trial_defaults={"controller.D_c": 3.0}))
    with pytest.raises(spacebot.URDFError, match=r"trial_defaults \(controller\.D_c\).*--config"):
        spacebot.load_robot(robot_copy)


def test_a_robots_experiment_comes_with_its_name_not_its_file(robot_copy: Path) -> None:
    """The paper robot's committed URDF given by path runs the paper's experiment; a copy of it elsewhere (a robot of
    the user's, which only its trial config file describes) starts from TrialConfig's defaults."""
    from spacebot.model.registry import ROBOTS, robot_defaults

    paper = robot_defaults("paper")
    assert paper["plant.appendage"] == "beam"
    assert robot_defaults(str(ROBOTS["paper"].urdf_path)) == paper
    assert spacebot.experiment(str(robot_copy)).plant.appendage == spacebot.TrialConfig().plant.appendage
    assert dict(robot_defaults(str(robot_copy))) == {}


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ({"task_rows": [0, 7]}, "task_rows"),
        ({"task_rows": [1, 1]}, "task_rows"),
        ({"ft_joints": ["arm_joint1"]}, "F/T joint 'arm_joint1' is not a passive joint"),
        ({"roots": ["fixed"]}, "roots must be among free-flyer, planar"),
        ({"panels": {"p": {"root_frame": "base", "tip_frame": "appendage_tip", "joints": ["x"]}}}, "not passive"),
    ],
)
def test_bad_companion_entries_are_named(robot_copy: Path, edit: dict, message: str) -> None:
    _edit_companion(robot_copy, lambda d: d.update(edit))
    with pytest.raises(spacebot.URDFError, match=message):
        spacebot.load_robot(robot_copy)


def test_a_root_the_companion_does_not_allow(robot_copy: Path) -> None:
    _edit_companion(robot_copy, lambda d: d.update(roots=["free-flyer"]))
    assert spacebot.load_robot(robot_copy).root == "free-flyer"
    with pytest.raises(spacebot.ParameterError, match="no 'planar' root; choose one of free-flyer"):
        spacebot.load_robot(robot_copy, root="planar")
