"""A URDF's numbers are checked where they enter: a mass, an inertia, an origin, an axis or a limit no robot has is
refused on loading, naming the file, the link or joint, the value as written and what a valid one is; the committed
robots (thin strips and panel edges on the boundary of the triangle inequality, massless tool frames) still load."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from spacebot.apps.cli import main
from spacebot.errors import URDFError
from spacebot.model.companion import Companion, companion_path
from spacebot.model.registry import beam_joints_for, beam_urdf_path, list_robots, robot_path
from spacebot.model.robot import URDF_DIR, SpaceRobot, load_robot
from tests.conftest import one_error_line

PAPER = robot_path("paper")
ZERO_INERTIA = 'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"'


def _in_element(text: str, tag: str, name: str, old: str, new: str) -> str:
    """``text`` with the first ``old`` inside ``<tag name="name">...</tag>`` replaced by ``new``."""
    start = text.index(f'<{tag} name="{name}"')
    end = text.index(f"</{tag}>", start)
    block = text[start:end]
    changed = re.sub(old, new, block, count=1)
    assert changed != block, f"{old!r} not in {tag} {name!r}"
    return text[:start] + changed + text[end:]


def mass(link: str, value: str) -> Callable[[str], str]:
    return lambda text: _in_element(text, "link", link, r'<mass value="[^"]*"', f'<mass value="{value}"')


def inertia(link: str, attributes: str) -> Callable[[str], str]:
    return lambda text: _in_element(text, "link", link, r"<inertia [^/]*/>", f"<inertia {attributes}/>")


def both(*edits: Callable[[str], str]) -> Callable[[str], str]:
    def edit(text: str) -> str:
        for one in edits:
            text = one(text)
        return text

    return edit


def in_joint(joint: str, old: str, new: str) -> Callable[[str], str]:
    return lambda text: _in_element(text, "joint", joint, old, new)


@pytest.fixture
def robot_copy(tmp_path: Path) -> Path:
    """A copy of the paper robot's URDF and companion in tmp_path, to break."""
    shutil.copy(PAPER, tmp_path / PAPER.name)
    shutil.copy(companion_path(PAPER), tmp_path / companion_path(PAPER).name)
    return tmp_path / PAPER.name


def _write(urdf: Path, edit: Callable[[str], str]) -> Path:
    urdf.write_text(edit(PAPER.read_text()))
    return urdf


BAD = {
    "mass nan": (mass("link2", "nan"), ["link 'link2'", 'mass value="nan"', "finite number > 0"]),
    "mass -1": (mass("link2", "-1"), ["link 'link2'", 'mass value="-1"', "finite number > 0"]),
    "mass inf": (mass("link2", "inf"), ["link 'link2'", 'mass value="inf"', "finite number > 0"]),
    "mass 1e400": (mass("link2", "1e400"), ["link 'link2'", 'mass value="1e400"', "finite"]),
    "mass not a number": (mass("link2", "2kg"), ["link 'link2'", 'mass value="2kg"', "finite number > 0"]),
    "mass 0 with inertia": (mass("link2", "0"), ["link 'link2'", "mass 0", "a massless link has zero inertia"]),
    "mass missing": (
        lambda t: _in_element(t, "link", "link2", r'<mass value="[^"]*"/>', ""),
        ["link 'link2'", "without <mass", "give its mass"],
    ),
    "ixx negative": (
        inertia("link2", 'ixx="-1e-4" ixy="0" ixz="0" iyy="8e-4" iyz="0" izz="8e-4"'),
        ["link 'link2'", 'ixx="-1e-4"', "-0.0001", "include a negative one", ">= 0"],
    ),
    "triangle 1 1 3": (
        inertia("link2", 'ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="3"'),
        ["link 'link2'", 'izz="3"', "1, 1, 3", "triangle inequality", "sum to at least the largest"],
    ),
    "triangle with products": (  # principal moments 0.5, 1.5, 3: the off-diagonal terms count
        inertia("link2", 'ixx="1" ixy="0.5" ixz="0" iyy="1" iyz="0" izz="3"'),
        ["link 'link2'", "0.5, 1.5, 3", "triangle inequality"],
    ),
    "ixy nan": (
        inertia("link2", 'ixx="1e-4" ixy="nan" ixz="0" iyy="8e-4" iyz="0" izz="8e-4"'),
        ["link 'link2'", 'ixy="nan"', "finite number"],
    ),
    "inertia incomplete": (inertia("link2", 'ixx="1e-4"'), ["link 'link2'", "give all six"]),
    "inertial origin inf": (
        lambda t: _in_element(t, "link", "link2", r'<origin xyz="[^"]*"', '<origin xyz="0.06 inf 0"'),
        ["link 'link2'", 'xyz="0.06 inf 0"', "three finite numbers"],
    ),
    "joint origin nan": (
        in_joint("arm_joint2", r'rpy="[^"]*"', 'rpy="0 nan 0"'),
        ["joint 'arm_joint2'", 'rpy="0 nan 0"', "three finite numbers"],
    ),
    "joint origin two numbers": (
        in_joint("arm_joint2", r'xyz="[^"]*"', 'xyz="0.12 0"'),
        ["joint 'arm_joint2'", 'xyz="0.12 0"', "three finite numbers"],
    ),
    "axis zero": (
        in_joint("appendage_joint", r'<axis xyz="[^"]*"', '<axis xyz="0 0 0"'),
        ["joint 'appendage_joint'", 'axis xyz="0 0 0"', "not all zero"],
    ),
    "axis nan": (
        in_joint("arm_joint1", r'<axis xyz="[^"]*"', '<axis xyz="0 0 nan"'),
        ["joint 'arm_joint1'", 'xyz="0 0 nan"', "finite"],
    ),
    "limit inf": (
        in_joint("arm_joint3", r'upper="[^"]*"', 'upper="inf"'),
        ["joint 'arm_joint3'", 'upper="inf"', "finite number"],
    ),
    "limits crossed": (
        in_joint("appendage_joint", r'lower="[^"]*" upper="[^"]*"', 'lower="1" upper="-1"'),
        ["joint 'appendage_joint'", 'lower="1" upper="-1"', "at most its upper"],
    ),
    "effort negative": (
        in_joint("arm_joint1", r'effort="[^"]*"', 'effort="-5"'),
        ["joint 'arm_joint1'", 'effort="-5"', ">= 0"],
    ),
    "a joint moving no mass": (
        both(mass("link3", "0"), inertia("link3", ZERO_INERTIA)),
        ["joint 'arm_joint3' moves no mass", "link3", "mass > 0"],
    ),
    "a point mass on the joint's axis": (
        both(
            inertia("link3", ZERO_INERTIA),
            lambda t: _in_element(t, "link", "link3", r'<origin xyz="[^"]*"', '<origin xyz="0 0 0.01"'),
        ),
        ["joint 'arm_joint3'", "singular", "no inertia about its axis"],
    ),
}


@pytest.mark.parametrize("case", list(BAD))
def test_a_value_no_robot_has_is_refused_naming_the_link(case: str, robot_copy: Path) -> None:
    edit, words = BAD[case]
    _write(robot_copy, edit)
    with pytest.raises(URDFError) as info:
        load_robot(robot_copy)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{robot_copy}: "), message
    assert all(w in message for w in words), message


GOOD = {
    "a massless frame link": both(mass("link2", "0"), inertia("link2", ZERO_INERTIA)),
    "a point mass": inertia("link2", ZERO_INERTIA),
    "a thin rod, on the boundary": inertia("link2", 'ixx="0" ixy="0" ixz="0" iyy="8e-4" iyz="0" izz="8e-4"'),
    "a thin plate, on the boundary": inertia("link2", 'ixx="1e-4" ixy="0" ixz="0" iyy="7e-4" iyz="0" izz="8e-4"'),
    "7 significant digits past the boundary": inertia(
        "link2", 'ixx="1.000000e-4" ixy="0" ixz="0" iyy="7.000000e-4" iyz="0" izz="8.000001e-4"'
    ),
    "a number with an exponent and a sign": mass("link2", "+6.21E-1"),
}


@pytest.mark.parametrize("case", list(GOOD))
def test_values_a_body_can_have_load(case: str, robot_copy: Path) -> None:
    load_robot(_write(robot_copy, GOOD[case]))


def test_the_triangle_inequality_has_a_small_tolerance_only(robot_copy: Path) -> None:
    """One part in 10⁵ past the boundary is refused: the slack is for digits, not for bodies."""
    _write(robot_copy, inertia("link2", 'ixx="1e-4" ixy="0" ixz="0" iyy="7e-4" iyz="0" izz="8.0001e-4"'))
    with pytest.raises(URDFError, match="triangle inequality"):
        load_robot(robot_copy)


def test_not_well_formed_xml_is_named(robot_copy: Path) -> None:
    robot_copy.write_text("<robot name='x'><link name='base'>")
    with pytest.raises(URDFError, match=f"cannot parse {re.escape(str(robot_copy))}: it is not well-formed XML"):
        load_robot(robot_copy)


def _known_urdfs() -> list[Path]:
    """Every URDF the registry knows: the named robots and their beam plants."""
    paths = []
    for entry in list_robots():
        paths.append(entry.urdf_path)
        paths += [beam_urdf_path(n, entry.name) for n in beam_joints_for(entry.name)]
    return paths


def test_the_registry_knows_every_committed_urdf() -> None:
    assert sorted(_known_urdfs()) == sorted(URDF_DIR.rglob("*.urdf"))


@pytest.mark.parametrize("path", _known_urdfs(), ids=lambda p: p.name)
def test_every_committed_urdf_loads_on_each_of_its_roots(path: Path) -> None:
    for root in Companion.read(path).roots:
        robot = SpaceRobot.from_urdf(path, root)  # type: ignore[arg-type]
        assert robot.total_mass_kg > 0.0


def test_the_cli_names_the_bad_value_in_one_line(robot_copy: Path, capfd: pytest.CaptureFixture[str]) -> None:
    """``capfd``: nothing else reaches the terminal either (urdfdom's own messages go to file descriptor 2)."""
    _write(robot_copy, mass("link2", "nan"))
    assert main(["report", "--urdf", str(robot_copy)]) == 2
    out, err = capfd.readouterr()
    line = one_error_line(err)
    assert err == line + "\n" and out == ""
    assert str(robot_copy) in line and "link 'link2'" in line and 'value="nan"' in line and "> 0" in line


@pytest.mark.slow
def test_the_cli_exits_2_without_a_traceback(robot_copy: Path) -> None:
    """The installed command as a user runs it: a negative inertia is one line and exit status 2."""
    _write(robot_copy, inertia("link2", 'ixx="-1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"'))
    done = subprocess.run(
        [sys.executable, "-m", "spacebot.apps.cli", "report", "--urdf", str(robot_copy)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 2, done.stderr
    assert done.stderr.splitlines() == [one_error_line(done.stderr)] and "link 'link2'" in done.stderr
