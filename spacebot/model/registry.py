"""The robots spacebot knows by name: the paper's air-bed robot and the orbital servicers.

``get_robot("orbit-panda")`` composes the servicer from the installed example-robot-data at load time
(:mod:`spacebot.model.orbit`), so the robot always matches the installed arm; ``get_robot("paper")`` reads
the committed ``urdf/paper_robot.urdf``. A path ending in ``.urdf`` (with its companion file beside it)
is accepted too.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from spacebot.errors import ParameterError
from spacebot.model.orbit import ORBIT_PANDA, ORBIT_UR5, OrbitParams, build_orbit_robot
from spacebot.model.robot import ROOTS, SpaceRobot, load_robot

if TYPE_CHECKING:
    from spacebot.sim.config import TrialConfig

PAPER_TASK_ROWS = (0, 1)
"""The task rows of the paper's robot, and of any robot given as a URDF file: x_e, y_e."""


@dataclass(frozen=True)
class RobotEntry:
    """One named robot.

    Attributes:
        name: the name ``--robot`` takes.
        description: one line for ``spacebot robots``.
        roots: the root joints it can be loaded with (the first is the default).
        task_rows: the end-point rows its redundancy is meant for (0-2 position, 3-5 orientation);
            the loop controls exactly these rows (angular rows are commanded to zero: the hand holds
            its initial orientation).
        config_defaults: dotted config keys whose default differs for this robot (gains, path), applied
            by :func:`default_config` under any file or command-line value.
    """

    name: str
    description: str
    roots: tuple[str, ...]
    task_rows: tuple[int, ...]
    _load: Callable[[str], SpaceRobot]
    config_defaults: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))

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


_ORBIT_DEFAULTS: dict[str, Any] = {
    # D_c acts through the null space: the damping eq. (18) adds to a mode is γ_mode D_c, and at the
    # initial poses γ_mode ≈ 1e-3 to 3e-3 per unit D_c for the two low panel modes (0.62 and 0.92 Hz),
    # so D_c = 100 N m s/rad gives them ζ ≈ 0.1 to 0.3, against critical damping 2 √(K Ĥ_f) ≈ 127 at
    # a root joint; the arm's rates stay under 1 rad/s.
    "controller.D_c": 100.0,
    "controller.D_q": 1.0,
    # 0.2 m out of the bus's arm face (world +x at t = 0) in 2 s: the capture approach; the hand stays
    # 0.34-0.47 m (Panda) and 0.43-0.47 m (UR5) from the shoulder, against reaches of about 0.85 m.
    "trajectory.direction": (1.0, 0.0, 0.0),
    "trajectory.distance_m": 0.2,
    "trajectory.duration_s": 2.0,
    "duration_s": 12.0,
}
"""Defaults of the orbital servicers (assumed, tuned on the nominal model: see ``scripts/robustness.py``)."""

_ENTRIES = (
    RobotEntry(
        "paper",
        "the paper's air-bed robot: 8.2 kg base, 3-joint planar arm, one virtual-joint appendage (Fig. 3)",
        ROOTS,
        (0, 1),
        _paper,
    ),
    RobotEntry(
        "orbit-panda",
        _orbit_description(ORBIT_PANDA, "6-D"),
        ("free-flyer",),
        (0, 1, 2, 3, 4, 5),
        _orbit(ORBIT_PANDA),
        MappingProxyType(_ORBIT_DEFAULTS),
    ),
    RobotEntry(
        "orbit-ur5",
        _orbit_description(ORBIT_UR5, "3-D position"),
        ("free-flyer",),
        (0, 1, 2),
        _orbit(ORBIT_UR5),
        MappingProxyType(_ORBIT_DEFAULTS),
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


def task_rows_for(name: str) -> tuple[int, ...]:
    """The end-point rows the loop controls for robot ``name`` (a registry name, a .urdf file, or "")."""
    if name in ROBOTS:
        return ROBOTS[name].task_rows
    if not name or name.endswith(".urdf"):
        return PAPER_TASK_ROWS
    return robot_entry(name).task_rows  # raises, listing the names


def default_config(name: str = "") -> TrialConfig:
    """The default :class:`~spacebot.sim.config.TrialConfig` for robot ``name``: its ``config_defaults`` applied.

    ``""``, ``"paper"`` and ``.urdf`` files give the paper's defaults (with ``robot`` set to ``name``).
    """
    from spacebot.sim.config import TrialConfig, with_overrides

    defaults: dict[str, Any] = dict(ROBOTS[name].config_defaults) if name in ROBOTS else {}
    if name and name not in ROBOTS and not name.endswith(".urdf"):
        robot_entry(name)  # raises, listing the names
    return with_overrides(TrialConfig(), {**defaults, "robot": name})
