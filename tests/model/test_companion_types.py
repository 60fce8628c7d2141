"""Every key of a companion file takes one kind of JSON value, strictly: no ``true`` for a number, no ``0.9`` for a
row index, no ``"12.5"`` for a stiffness, a list where a list is due (each entry checked). A wrong one is one error
in the file's terms (the key, what it takes, the value as written, its position), never a Python repr."""

from __future__ import annotations

import copy
import json
import math
import shutil
from pathlib import Path
from typing import Any

import pytest

from spacebot.apps.cli import main
from spacebot.errors import URDFError
from spacebot.model.companion import Companion, companion_path
from spacebot.model.registry import list_robots, robot_path
from tests.conftest import one_error_line

SOURCE = "robot.spacebot.json"
PYTHON_WORDS = ("<class", "NoneType", "None", "True", "False", "'list'", "'dict'", "'str'", "Error(", "\n")
"""What a message in the file's terms never says: Python's names of values and types, or a second line."""


def _doc(robot: str) -> dict[str, Any]:
    return dict(json.loads(companion_path(robot_path(robot)).read_text()))


DOCS = {"paper": _doc("paper"), "orbit-ur5": _doc("orbit-ur5")}

# Each kind of value a key takes: the words saying what it takes, and wrong values with how the message shows them.
KINDS: dict[str, list[tuple[Any, str]]] = {
    "whole numbers": [
        ([0.9, 1.2], "got 0.9 at position 1"),
        ([False, True], "got false at position 1"),
        ([0, 1.0], "got 1.0 at position 2; write whole numbers without a decimal point"),
        (["0", 1], 'got "0" at position 1; write numbers without quotes'),
        ({"rows": [0, 1]}, 'got an object {"rows": [0, 1]}'),
        (None, "got null"),
        (1, "got 1"),
    ],
    "finite numbers": [
        ([True, 0.0, 0.0], "got true at position 1"),
        (["90", 0.0, 0.0], 'got "90" at position 1; write numbers without quotes'),
        ([90.0, None, 0.0], "got null at position 2"),
        ([90.0, math.inf, 0.0], "got Infinity at position 2"),
        ({"a": 90.0}, 'got an object {"a": 90.0}'),
        (None, "got null"),
    ],
    "names in quotes": [
        ([1], "got 1 at position 1"),
        ([True], "got true at position 1"),
        ("a_name", 'got "a_name"'),
        ({"a": 1}, 'got an object {"a": 1}'),
        (None, "got null"),
    ],
    "a name in quotes": [(1, "got 1"), (True, "got true"), (None, "got null"), (["a_name"], 'got a list ["a_name"]')],
    "text in quotes": [
        (3, "got 3"),
        (False, "got false"),
        (None, "got null"),
        ({"a": "b"}, 'got an object {"a": "b"}'),
    ],
    "a finite number": [
        ("12.5", 'got "12.5"; write numbers without quotes'),
        (True, "got true"),
        (None, "got null"),
        ([1.0], "got a list [1.0]"),
        ({"value": 1.0}, 'got an object {"value": 1.0}'),
        (math.nan, "got NaN"),
    ],
    "an object": [([1], "got a list [1]"), ("a", 'got "a"'), (None, "got null"), (True, "got true"), (3, "got 3")],
    "a list of rows, each a list of finite numbers": [
        ([[0.556], 2], "got 2 at position 2"),
        ("0.556", 'got "0.556"'),
        (None, "got null"),
        ({"row": [0.556]}, 'got an object {"row": [0.556]}'),
    ],
}

# Every key of the file by the kind it takes: (robot, path to the key, what the message names, kind).
FIELDS: list[tuple[str, tuple[str, ...], str, str]] = [
    ("paper", ("task_rows",), "task_rows must be a list of whole numbers (row indices 0-5)", "whole numbers"),
    ("paper", ("initial_arm_angles_deg",), "initial_arm_angles_deg must be a list of finite numbers", "finite numbers"),
    ("paper", ("arm_joints",), "arm_joints must be a list of names in quotes", "names in quotes"),
    ("paper", ("appendage_tip_frames",), "appendage_tip_frames must be a list of names", "names in quotes"),
    ("paper", ("ft_joints",), "ft_joints must be a list of names in quotes", "names in quotes"),
    ("paper", ("roots",), "roots must be a list of names in quotes (free-flyer, planar)", "names in quotes"),
    ("paper", ("end_point_frame",), "end_point_frame must be a name in quotes", "a name in quotes"),
    ("paper", ("description",), "description must be text in quotes", "text in quotes"),
    (
        "paper",
        ("passive_joints", "appendage_joint", "stiffness_nm_per_rad"),
        "passive joint 'appendage_joint': stiffness_nm_per_rad must be a finite number (N m/rad)",
        "a finite number",
    ),
    (
        "paper",
        ("passive_joints", "appendage_joint", "damping_nms_per_rad"),
        "passive joint 'appendage_joint': damping_nms_per_rad must be a finite number (N m s/rad)",
        "a finite number",
    ),
    ("paper", ("passive_joints",), "passive_joints must be an object", "an object"),
    ("paper", ("passive_joints", "appendage_joint"), "passive joint 'appendage_joint' must be an object", "an object"),
    (
        "paper",
        ("stiffness_matrix_nm_per_rad",),
        "stiffness_matrix_nm_per_rad must be a list of rows",
        "a list of rows, each a list of finite numbers",
    ),
    (
        "paper",
        ("damping_matrix_nms_per_rad",),
        "damping_matrix_nms_per_rad must be a list of rows",
        "a list of rows, each a list of finite numbers",
    ),
    ("orbit-ur5", ("arm_drives",), "arm_drives must be an object", "an object"),
    (
        "orbit-ur5",
        ("arm_drives", "shoulder_pan_joint", "gear_ratio"),
        "arm drive 'shoulder_pan_joint': gear_ratio must be a finite number",
        "a finite number",
    ),
    (
        "orbit-ur5",
        ("arm_drives", "elbow_joint", "torque_limit_nm"),
        "arm drive 'elbow_joint': torque_limit_nm must be a finite number",
        "a finite number",
    ),
    ("orbit-ur5", ("panels",), "panels must be an object", "an object"),
    ("orbit-ur5", ("panels", "panel_left"), "panel 'panel_left' must be an object", "an object"),
    (
        "orbit-ur5",
        ("panels", "panel_left", "joints"),
        "panel 'panel_left': joints must be a list of names in quotes",
        "names in quotes",
    ),
    (
        "orbit-ur5",
        ("panels", "panel_right", "torsion_joints"),
        "panel 'panel_right': torsion_joints must be a list of names",
        "names in quotes",
    ),
    (
        "orbit-ur5",
        ("panels", "panel_left", "root_frame"),
        "panel 'panel_left': root_frame must be a name in quotes",
        "a name in quotes",
    ),
    (
        "orbit-ur5",
        ("panels", "panel_left", "normal_axis"),
        "panel 'panel_left': normal_axis must be a name in quotes (x, y or z)",
        "a name in quotes",
    ),
]

CASES = [
    pytest.param(robot, path, subject, value, shown, id=f"{'.'.join(path)}={json.dumps(value)}")
    for robot, path, subject, kind in FIELDS
    for value, shown in KINDS[kind]
]


def _set(doc: dict[str, Any], path: tuple[str, ...], value: Any) -> dict[str, Any]:
    doc = copy.deepcopy(doc)
    table = doc
    for key in path[:-1]:
        table = table[key]
    table[path[-1]] = value
    return doc


def _refusal(doc: dict[str, Any]) -> str:
    with pytest.raises(URDFError) as info:
        Companion.from_json(json.dumps(doc), SOURCE)
    return str(info.value)


@pytest.mark.parametrize(("robot", "path", "subject", "value", "shown"), CASES)
def test_a_wrong_kind_of_value_is_one_error_in_the_files_terms(
    robot: str, path: tuple[str, ...], subject: str, value: Any, shown: str
) -> None:
    message = _refusal(_set(DOCS[robot], path, value))
    assert message.startswith(f"companion file {SOURCE}: {subject}") and message.endswith(f", {shown}"), message
    assert not any(word in message for word in PYTHON_WORDS), message


@pytest.mark.parametrize(
    ("robot", "path", "words"),
    [
        ("paper", ("arm_joints",), ["the file has no arm_joints", "arm_joints, end_point_frame, passive_joints"]),
        ("paper", ("passive_joints", "appendage_joint", "damping_nms_per_rad"), ["has no damping_nms_per_rad"]),
        ("orbit-ur5", ("arm_drives", "wrist_1_joint", "rate_limit_radps"), ["'wrist_1_joint' has no rate_limit_radps"]),
        ("orbit-ur5", ("panels", "panel_left", "tip_frame"), ["panel 'panel_left' has no tip_frame"]),
    ],
)
def test_a_missing_key_is_named(robot: str, path: tuple[str, ...], words: list[str]) -> None:
    doc = copy.deepcopy(DOCS[robot])
    table = doc
    for key in path[:-1]:
        table = table[key]
    del table[path[-1]]
    message = _refusal(doc)
    assert all(w in message for w in words) and not any(w in message for w in PYTHON_WORDS), message


def test_a_misspelt_key_inside_a_table_is_refused_listing_the_keys() -> None:
    doc = _set(DOCS["paper"], ("passive_joints", "appendage_joint", "stifness_nm_per_rad"), 1.0)
    message = _refusal(doc)
    assert "unknown key 'stifness_nm_per_rad'" in message and "stiffness_nm_per_rad, damping_nms_per_rad" in message


def test_a_file_that_is_not_an_object_or_not_json_is_named() -> None:
    with pytest.raises(URDFError, match=r"object.*got a list \[1, 2\]"):
        Companion.from_json("[1, 2]", SOURCE)
    with pytest.raises(URDFError, match=f"companion file {SOURCE} is not valid JSON: Expecting"):
        Companion.from_json("{", SOURCE)


def test_the_values_keep_their_checks_after_their_kinds() -> None:
    """A whole number out of range, a drive's zero limit: still refused, now naming where."""
    assert "task_rows must be distinct rows among 0-5" in _refusal(_set(DOCS["paper"], ("task_rows",), [0, 7]))
    message = _refusal(_set(DOCS["orbit-ur5"], ("arm_drives", "elbow_joint", "rate_limit_radps"), 0))
    assert "arm drive 'elbow_joint'" in message and "rate_limit_radps must be a finite number > 0" in message


@pytest.mark.parametrize("entry", list_robots(), ids=lambda e: e.name)
def test_the_committed_companions_load_and_round_trip(entry: Any) -> None:
    companion = Companion.read(entry.urdf_path)
    assert Companion.from_json(companion.to_json()) == companion
    assert all(isinstance(r, int) and not isinstance(r, bool) for r in companion.task_rows)
    assert all(type(p.stiffness_nm_per_rad) is float for p in companion.passive_joints.values())


def test_the_cli_refuses_a_wrong_kind_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    urdf = tmp_path / "paper_robot.urdf"
    shutil.copy(robot_path("paper"), urdf)
    companion_path(urdf).write_text(json.dumps(_set(DOCS["paper"], ("task_rows",), [0.9, 1.2])))
    assert main(["report", "--urdf", str(urdf)]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert str(companion_path(urdf)) in line and "task_rows must be a list of whole numbers" in line
    assert "got 0.9 at position 1" in line
