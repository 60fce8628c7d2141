"""The robots spacebot knows by name: the paper's air-bed robot and the orbital servicers.

Each name stands for a committed description in ``urdf/`` (a URDF and its companion file, written by
``scripts/make_urdf.py`` and ``scripts/make_orbit_urdf.py``): everything a robot needs beyond its
links — joint roles, task rows, panels, F/T joints — is in that companion
(:class:`~spacebot.model.companion.Companion`). A path ending in ``.urdf`` (with its companion file beside it) is
accepted wherever a name is.

Each named robot also has its experiment, from the parameter source (:mod:`spacebot.model.params`): plain
dotted-key trial settings (:func:`robot_defaults`) that the simulation turns into a trial config
(:func:`spacebot.sim.experiments.experiment`). A robot from a ``.urdf`` file has none: its trials start from
:class:`~spacebot.sim.config.TrialConfig`'s defaults, with a trial config file (``--config``) for what differs.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from types import MappingProxyType
from typing import Any

from spacebot.errors import ParameterError
from spacebot.model.companion import Companion
from spacebot.model.params import ORBIT_TRIAL_DEFAULTS, PAPER_TRIAL_DEFAULTS
from spacebot.model.robot import URDF_DIR, Root, SpaceRobot, load_robot

BEAM_JOINTS_MAX = 8
"""The paper robot's beam plants committed in ``urdf/beam/``: N = 1 … 8 joints (:mod:`spacebot.model.beam`)."""
SERVICER_BEAM_JOINTS = (2, 3, 4)
"""The servicers' beam plants committed in ``urdf/beam/``: each panel as N = 2, 3 or 4 joints
(:func:`spacebot.model.orbit.beam_plant_params`)."""


@dataclass(frozen=True)
class RobotEntry:
    """One named robot.

    Attributes:
        name: the name ``--robot`` takes.
        urdf_path: its committed URDF (the companion file beside it).
        experiment: its experiment: dotted trial-config keys whose value differs from :class:`TrialConfig`'s
            defaults (:data:`~spacebot.model.params.PAPER_TRIAL_DEFAULTS`,
            :data:`~spacebot.model.params.ORBIT_TRIAL_DEFAULTS`).
    """

    name: str
    urdf_path: Path
    experiment: Mapping[str, Any]

    @property
    def companion(self) -> Companion:
        """The robot's companion file, parsed (read once)."""
        return _companion(self.urdf_path)

    @property
    def description(self) -> str:
        """One line for ``spacebot robots``."""
        return self.companion.description

    @property
    def roots(self) -> tuple[str, ...]:
        """The root joints it can be loaded with (the first is the default)."""
        return self.companion.roots

    @property
    def task_rows(self) -> tuple[int, ...]:
        """The end-point rows the loop controls for it."""
        return self.companion.task_rows

    @property
    def config_defaults(self) -> Mapping[str, Any]:
        """Dotted trial-config keys whose default differs for this robot (its :attr:`experiment`)."""
        return self.experiment

    def load(self, root: str | None = None) -> SpaceRobot:
        """A freshly loaded robot (its own Pinocchio data)."""
        root = self.roots[0] if root is None else root
        if root not in self.roots:
            raise ParameterError(f"robot {self.name!r} has no {root!r} root; choose one of {', '.join(self.roots)}")
        return load_robot(self.urdf_path, root=root)  # type: ignore[arg-type]


@lru_cache(maxsize=16)
def _companion(urdf_path: Path) -> Companion:
    return Companion.read(urdf_path)


_ENTRIES = (
    RobotEntry("paper", URDF_DIR / "paper_robot.urdf", PAPER_TRIAL_DEFAULTS),
    RobotEntry("orbit-panda", URDF_DIR / "orbit_panda.urdf", ORBIT_TRIAL_DEFAULTS),
    RobotEntry("orbit-ur5", URDF_DIR / "orbit_ur5.urdf", ORBIT_TRIAL_DEFAULTS),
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


def robot_path(name: str) -> Path:
    """The URDF of robot ``name``: a registry name, a ``.urdf`` file, or ``""`` (the paper's robot)."""
    if not name:
        return ROBOTS["paper"].urdf_path
    if name.endswith(".urdf") and name not in ROBOTS:
        return Path(name)
    return robot_entry(name).urdf_path  # raises, listing the names


def get_robot(name: str, root: str | None = None) -> SpaceRobot:
    """Load the robot called ``name`` (or the URDF file ``name`` ending in ``.urdf``) with ``root``.

    ``root=None`` is the robot's default (free-flyer). Raises :class:`ParameterError` for an unknown
    name, listing the valid ones, or a root the robot does not have.
    """
    if name.endswith(".urdf") and name not in ROBOTS:
        return load_robot(Path(name), root=root)  # type: ignore[arg-type]
    return robot_entry(name).load(root)


def robot_companion(name: str) -> Companion:
    """The companion of robot ``name`` (a registry name, a ``.urdf`` file, or ``""``), without loading the robot."""
    path = robot_path(name)
    return _companion(path) if name in ROBOTS or not name else Companion.read(path)


def robot_task_rows(name: str) -> tuple[int, ...]:
    """The end-point rows the loop controls for robot ``name``, from its companion."""
    return robot_companion(name).task_rows


def robot_defaults(name: str) -> Mapping[str, Any]:
    """The dotted trial-config overrides of robot ``name``'s experiment (``controller.D_c`` …): a named robot's
    (``""`` is the paper's; a named robot's committed URDF given by its path is that robot), or none for another
    ``.urdf`` file (after checking that it and its companion exist)."""
    if name.endswith(".urdf") and name not in ROBOTS:
        robot_companion(name)
        path = Path(name).resolve()
        named = [entry for entry in _ENTRIES if entry.urdf_path.resolve() == path]
        return named[0].experiment if named else MappingProxyType({})
    return robot_entry(name or "paper").experiment


def beam_joints_for(robot: str) -> tuple[int, ...]:
    """The N that robot ``robot``'s beam plants are committed for (``plant.beam_joints``)."""
    return tuple(range(1, BEAM_JOINTS_MAX + 1)) if robot in ("", "paper") else SERVICER_BEAM_JOINTS


def beam_urdf_path(n_joints: int, robot: str = "paper") -> Path:
    """The committed URDF of robot ``robot``'s beam plant with N joints per appendage (its companion beside it):
    the paper robot's strip, or each of a servicer's panels, as a chain with the beam's first N modes."""
    allowed = beam_joints_for(robot)
    if isinstance(n_joints, bool) or not isinstance(n_joints, int) or n_joints not in allowed:
        what = f"1 to {BEAM_JOINTS_MAX}" if robot in ("", "paper") else ", ".join(map(str, allowed))
        raise ParameterError(f"{robot or 'paper'}'s beam plant has {what} joints, got {n_joints!r}")
    if robot not in ("", "paper") and robot not in ROBOTS:
        raise ParameterError(f"only the named robots have beam plants ({', '.join(ROBOTS)}), not {robot!r}")
    return URDF_DIR / "beam" / f"{robot_path(robot).stem}_beam{n_joints}.urdf"


@lru_cache(maxsize=3 * BEAM_JOINTS_MAX)
def _beam_description(n_joints: int, robot: str) -> tuple[str, Companion]:
    path = beam_urdf_path(n_joints, robot)
    return path.read_text(), Companion.read(path)


def beam_robot(n_joints: int, root: Root | None = None, robot: str = "paper") -> SpaceRobot:
    """Robot ``robot`` (the paper's by default) whose appendages are the beams they stand for, each a chain of
    N virtual joints with the beam's first N modes: the beam plant (:mod:`spacebot.model.beam` and
    :mod:`spacebot.model.orbit` write them). Each call builds a fresh robot (its own Pinocchio model and data)
    from the description, read once per robot and N."""
    text, companion = _beam_description(n_joints, robot or "paper")
    chosen = root or companion.roots[0]
    if chosen not in companion.roots:
        raise ParameterError(f"the beam plant has no {chosen!r} root; choose one of {', '.join(companion.roots)}")
    return SpaceRobot.from_description(text, companion, chosen, urdf_path=beam_urdf_path(n_joints, robot or "paper"))
