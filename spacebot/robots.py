"""The robots spacebot knows by name: the paper's air-bed robot and the orbital servicers.

``get_robot("orbit-panda")`` composes the servicer from the installed example-robot-data at load time
(:mod:`spacebot.orbit`), so the robot always matches the installed arm; ``get_robot("paper")`` reads
the committed ``urdf/paper_robot.urdf``. A path ending in ``.urdf`` (with its companion file beside it)
is accepted too.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from spacebot.errors import ParameterError
from spacebot.orbit import ORBIT_PANDA, ORBIT_UR5, OrbitParams, build_orbit_robot
from spacebot.robot import ROOTS, SpaceRobot, load_robot


@dataclass(frozen=True)
class RobotEntry:
    """One named robot.

    Attributes:
        name: the name ``--robot`` takes.
        description: one line for ``spacebot robots``.
        roots: the root joints it can be loaded with (the first is the default).
        task_rows: the end-point rows its redundancy is meant for (0-2 position, 3-5 orientation).
    """

    name: str
    description: str
    roots: tuple[str, ...]
    task_rows: tuple[int, ...]
    _load: Callable[[str], SpaceRobot]

    def load(self, root: str | None = None) -> SpaceRobot:
        """A freshly loaded robot (its own Pinocchio data)."""
        root = self.roots[0] if root is None else root
        if root not in self.roots:
            raise ParameterError(f"robot {self.name!r} has no {root!r} root; choose one of {', '.join(self.roots)}")
        return self._load(root)


def _paper(root: str) -> SpaceRobot:
    return load_robot(root=root)  # type: ignore[arg-type]


def _orbit(params: OrbitParams) -> Callable[[str], SpaceRobot]:
    def load(root: str) -> SpaceRobot:
        return build_orbit_robot(params)

    return load


def _orbit_description(params: OrbitParams, task: str) -> str:
    arm = {"panda": "Franka Panda (7 DoF, fingers locked)", "ur5": "UR5 (6 DoF)"}.get(params.arm.name, params.arm.name)
    torsion = " and torsion" if params.panel_torsion else ""
    return (
        f"orbital servicer: {params.bus.mass_kg:g} kg bus, {arm}, two {params.panel.length_m:g} m solar panels of "
        f"{params.panel_joints} bending{torsion} joints each; redundant for a {task} end-point task"
    )


_ENTRIES = (
    RobotEntry(
        "paper",
        "the paper's air-bed robot: 8.2 kg base, 3-joint planar arm, one virtual-joint appendage (Fig. 3)",
        ROOTS,
        (0, 1),
        _paper,
    ),
    RobotEntry(
        "orbit-panda", _orbit_description(ORBIT_PANDA, "6-D"), ("free-flyer",), (0, 1, 2, 3, 4, 5), _orbit(ORBIT_PANDA)
    ),
    RobotEntry(
        "orbit-ur5", _orbit_description(ORBIT_UR5, "3-D position"), ("free-flyer",), (0, 1, 2), _orbit(ORBIT_UR5)
    ),
)
ROBOTS: dict[str, RobotEntry] = {entry.name: entry for entry in _ENTRIES}
"""The registry, by name."""


def list_robots() -> tuple[RobotEntry, ...]:
    """Every named robot, in the order ``spacebot robots`` prints them."""
    return _ENTRIES


def robot_entry(name: str) -> RobotEntry:
    """The registry entry called ``name``; the error lists the valid names."""
    try:
        return ROBOTS[name]
    except KeyError:
        raise ParameterError(f"unknown robot {name!r}; choose one of {', '.join(ROBOTS)} (or a .urdf file)") from None


def get_robot(name: str, root: str | None = None) -> SpaceRobot:
    """Load the robot called ``name`` (or the URDF file ``name`` ending in ``.urdf``) with ``root``.

    ``root=None`` is the robot's default (free-flyer). Raises :class:`ParameterError` for an unknown
    name, listing the valid ones, or a root the robot does not have.
    """
    if name.endswith(".urdf") and name not in ROBOTS:
        return load_robot(Path(name), root=(root or "free-flyer"))  # type: ignore[arg-type]
    return robot_entry(name).load(root)
