"""The companion file of a robot's URDF: what a robot needs beyond its links and joints.

URDF has no field for a joint's stiffness, for which joints a controller drives, or for the rows of
the end-point task, so every robot spacebot loads has ``<name>.spacebot.json`` beside ``<name>.urdf``.
It is written by the generators (``scripts/make_urdf.py``, ``scripts/make_orbit_urdf.py``) and read
by :meth:`spacebot.model.robot.SpaceRobot.from_urdf`; :class:`Companion` is its schema, read and
written here only. Keys:

- ``description``: one line for ``spacebot robots``; ``roots``: the root joints it may be loaded
  with (the first is the default);
- ``arm_joints``, ``end_point_frame``, ``initial_arm_angles_deg``: the manipulator (φ_m);
- ``passive_joints``: K_f [N m/rad] and D_f [N m s/rad] of each appendage joint (eq. 5), in the order
  of φ_f; ``appendage_tip_frames``: frames at the appendage tips;
- ``stiffness_matrix_nm_per_rad``, ``damping_matrix_nms_per_rad`` (optional): where the appendage's springs
  and dampers couple its joints (the beam plant's chain), eq. (5) with full matrices, τ_f = −K φ_f − D φ̇_f,
  rows and columns in the order of ``passive_joints``, whose values are then the matrices' diagonals;
- ``task_rows``: the end-point rows the loop controls (0-2 position, 3-5 orientation);
- ``ft_joints``: the appendage joints whose torque the F/T sensors read (absent: every one);
- ``arm_drives`` (optional): each arm joint's drive (:class:`ArmDrive`: gear ratio, the rotor's inertia at the
  joint, torque and rate limits), which the velocity-loop servo then uses in place of the config's motor;
- ``panels``: the solar panels (:class:`PanelSpec`), absent for a single appendage;
- any other key (``comment``, ``panel_model``, ``bus``, ...) is kept as documentation in ``notes``.

Each key takes one kind of JSON value, read strictly: a number is a JSON number (not ``true``, not ``"12.5"``), a row
index a whole number (not ``1.0``), a list a list with every entry checked, a table an object with its keys named; a
wrong one is refused naming the key, what it takes and the value as written (the readers of
:mod:`spacebot.model._json_values`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from types import MappingProxyType
from typing import Any

from spacebot.errors import URDFError
from spacebot.files import write_text_atomic
from spacebot.model._json_values import _NAME, _NUMBER, _TEXT, _WHOLE, _many, _matrix, _one, _table, _unique_keys

COMPANION_SUFFIX = ".spacebot.json"
"""The companion of ``<name>.urdf`` is ``<name>.spacebot.json`` in the same folder."""

PAPER_TASK_ROWS = (0, 1)
"""The task rows of the paper's robot (x_e, y_e), and of a companion that names none."""

ROOTS: tuple[str, ...] = ("free-flyer", "planar")
"""The root joints spacebot knows: the free flyer (6 base DoF) and the planar air bed (x, y, yaw)."""

_AXES = "xyz"


def companion_path(urdf_path: Path) -> Path:
    """The companion file of the URDF ``urdf_path``."""
    return urdf_path.with_name(urdf_path.name.removesuffix(".urdf") + COMPANION_SUFFIX)


@dataclass(frozen=True)
class PassiveJoint:
    """One appendage joint's spring and damper (eq. 5).

    Attributes:
        stiffness_nm_per_rad: K_f [N m/rad].
        damping_nms_per_rad: D_f [N m s/rad].
    """

    stiffness_nm_per_rad: float
    damping_nms_per_rad: float


@dataclass(frozen=True)
class ArmDrive:
    """One arm joint's drive, the hardware behind the velocity-loop servo (``servo.model = "velocity-loop"``).

    Attributes:
        gear_ratio: n, motor turns per joint turn (the drive's record: the loop reads the armature, n² J_rotor,
            and the joint's limits, which already hold it).
        armature_kg_m2: the motor's rotor and gear inertia seen at the joint, n² J_rotor [kg m²].
        torque_limit_nm: the joint's torque limit [N m].
        rate_limit_radps: the joint's rate limit [rad/s].
    """

    gear_ratio: float
    armature_kg_m2: float
    torque_limit_nm: float
    rate_limit_radps: float

    def __post_init__(self) -> None:
        for name in ("gear_ratio", "torque_limit_nm", "rate_limit_radps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise URDFError(f"an arm drive's {name} must be a finite number > 0, got {value!r}")
        value = self.armature_kg_m2
        if isinstance(value, bool) or not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
            raise URDFError(f"an arm drive's armature_kg_m2 must be a finite number >= 0, got {value!r}")

    def to_json(self) -> dict[str, float]:
        return {
            "gear_ratio": self.gear_ratio,
            "armature_kg_m2": self.armature_kg_m2,
            "torque_limit_nm": self.torque_limit_nm,
            "rate_limit_radps": self.rate_limit_radps,
        }


@dataclass(frozen=True)
class PanelSpec:
    """One solar panel of a robot: which appendage joints form it and where it is measured.

    Attributes:
        name: the panel's name (``panel_left``).
        root_frame: the bus-fixed frame at the panel's root (the F/T sensor's frame).
        tip_frame: the frame at the panel's free edge.
        joints: its passive joints, root to tip.
        bending_joints, torsion_joints: the same joints by family (bending out of the plane, twisting).
        normal_axis: the axis of ``root_frame`` along the panel's normal (``"y"``): the tip deflection is
            the tip's displacement along it.
    """

    name: str
    root_frame: str
    tip_frame: str
    joints: tuple[str, ...]
    bending_joints: tuple[str, ...] = ()
    torsion_joints: tuple[str, ...] = ()
    normal_axis: str = "y"

    def __post_init__(self) -> None:
        if not self.joints:
            raise URDFError(f"panel {self.name!r} has no joints")
        if self.normal_axis not in tuple(_AXES):
            raise URDFError(f"panel {self.name!r}: normal_axis must be one of x, y, z, got {self.normal_axis!r}")

    @property
    def normal_index(self) -> int:
        """``normal_axis`` as an index (0, 1, 2) into a translation."""
        return _AXES.index(self.normal_axis)

    def to_json(self) -> dict[str, Any]:
        return {
            "root_frame": self.root_frame,
            "tip_frame": self.tip_frame,
            "joints": list(self.joints),
            "bending_joints": list(self.bending_joints),
            "torsion_joints": list(self.torsion_joints),
            "normal_axis": self.normal_axis,
        }


def _check_each_joint_once(companion: Companion) -> None:
    """Refuse a joint named twice: once in ``arm_joints`` and once among the passive joints, twice in one
    list, or in two panels. Each joint has one role (a driven φ_m or a passive φ_f): a joint with two would
    be both commanded and left to its spring, and the loop would diverge with an error that blames the gains."""
    lists = [("arm_joints", companion.arm_joints), ("passive_joints", tuple(companion.passive_joints))]
    lists += [("ft_joints", companion.ft_joints)]
    for what, names in lists:
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise URDFError(f"joint {twice[0]!r} is listed twice in {what}; list each joint once")
    both = [n for n in companion.arm_joints if n in companion.passive_joints]
    if both:
        raise URDFError(
            f"joint {both[0]!r} is listed both in arm_joints and in passive_joints; a joint is either driven "
            "(an arm joint) or passive (an appendage joint with a spring): keep it in one list"
        )
    owner: dict[str, str] = {}
    for panel in companion.panels:
        for name in panel.joints:
            if name in owner:
                where = "twice in" if owner[name] == panel.name else f"in {owner[name]!r} and in"
                raise URDFError(f"joint {name!r} is listed {where} panel {panel.name!r}; each joint in one panel, once")
            owner[name] = panel.name


def _passive_joint(name: str, value: Any) -> PassiveJoint:
    what = f"passive joint {name!r}"
    entry = _table(what, value, ("stiffness_nm_per_rad", "damping_nms_per_rad"))
    return PassiveJoint(
        stiffness_nm_per_rad=_one(
            _NUMBER, f"{what}: stiffness_nm_per_rad", entry["stiffness_nm_per_rad"], " (N m/rad)"
        ),
        damping_nms_per_rad=_one(_NUMBER, f"{what}: damping_nms_per_rad", entry["damping_nms_per_rad"], " (N m s/rad)"),
    )


def _arm_drive(name: str, value: Any) -> ArmDrive:
    what = f"arm drive {name!r}"
    keys = tuple(f.name for f in fields(ArmDrive))
    entry = _table(what, value, keys)
    numbers = {key: _one(_NUMBER, f"{what}: {key}", entry[key]) for key in keys}
    try:
        return ArmDrive(**numbers)
    except URDFError as exc:
        raise URDFError(f"{what}: {exc}") from None


def _panel(name: str, value: Any) -> PanelSpec:
    what = f"panel {name!r}"
    entry = _table(
        what, value, ("root_frame", "tip_frame", "joints"), ("bending_joints", "torsion_joints", "normal_axis")
    )
    return PanelSpec(
        name=name,
        root_frame=_one(_NAME, f"{what}: root_frame", entry["root_frame"]),
        tip_frame=_one(_NAME, f"{what}: tip_frame", entry["tip_frame"]),
        joints=_many(_NAME, f"{what}: joints", entry["joints"], " (joints, root to tip)"),
        bending_joints=_many(_NAME, f"{what}: bending_joints", entry.get("bending_joints", [])),
        torsion_joints=_many(_NAME, f"{what}: torsion_joints", entry.get("torsion_joints", [])),
        normal_axis=_one(_NAME, f"{what}: normal_axis", entry.get("normal_axis", "y"), " (x, y or z)"),
    )


_REQUIRED = ("arm_joints", "end_point_frame", "passive_joints")
"""The keys every companion file gives."""
_OPTIONAL = (
    "description", "roots", "appendage_tip_frames", "initial_arm_angles_deg", "task_rows", "ft_joints", "panels",
    "stiffness_matrix_nm_per_rad", "damping_matrix_nms_per_rad", "arm_drives",
)  # fmt: skip
"""The keys a companion file may give; any other is kept as a note."""


def _check_coupling_matrix(what: str, rows: tuple[tuple[float, ...], ...], diagonal: list[float]) -> None:
    """An optional coupling matrix over the passive joints: n × n, finite, symmetric, positive semi-definite,
    its diagonal the per-joint values of ``passive_joints`` (one number, written once in each place it is read)."""
    if not rows:
        return
    n = len(diagonal)
    if len(rows) != n or any(len(row) != n for row in rows):
        raise URDFError(f"{what} must be {n} × {n} (one row and column per passive joint), got {len(rows)} rows")
    for i, row in enumerate(rows):
        for j, x in enumerate(row):
            if not math.isfinite(x) or x != rows[j][i]:
                raise URDFError(
                    f"{what} must be finite and symmetric; entry ({i}, {j}) is {x}, ({j}, {i}) is {rows[j][i]}"
                )
        if not math.isclose(row[i], diagonal[i], rel_tol=1e-12, abs_tol=1e-300):
            raise URDFError(f"{what}[{i}][{i}] = {row[i]} but passive_joints gives {diagonal[i]}; they must agree")


def read_text_file(path: Path, what: str) -> str:
    """The text of the UTF-8 file ``path``; a file that is not UTF-8 is a :class:`~spacebot.errors.URDFError`
    naming it (``what``: "URDF", "companion file", ...) and the first bad byte, not a UnicodeDecodeError."""
    data = path.read_bytes()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise URDFError(
            f"{what} {path} is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}); save it as UTF-8"
        ) from None


def _frozen(mapping: Mapping[str, Any]) -> Mapping[str, Any]:
    return MappingProxyType(dict(mapping))


@dataclass(frozen=True)
class Companion:
    """The parsed companion file (see the module docstring for each key).

    Attributes:
        arm_joints: φ_m's joints, base to tip.
        end_point_frame: the end-point frame.
        passive_joints: the appendage joints (φ_f, in this order) and their spring and damper.
        appendage_tip_frames: frames at the appendage tips.
        initial_arm_angles_deg: the initial arm pose [deg] (zeros if absent).
        description: one line for ``spacebot robots``.
        roots: root joints the robot may be loaded with; the first is the default.
        task_rows: the end-point rows the loop controls.
        ft_joints: appendage joints the F/T sensors read; empty means every appendage joint.
        panels: the solar panels, empty for a robot without them.
        stiffness_matrix, damping_matrix: K and D of eq. (5) over the passive joints where they couple the
            joints (rows of floats); empty: diagonal, from ``passive_joints``.
        arm_drives: each arm joint's drive, by joint name (all of them or none).
        notes: every other key of the file, kept as written.
    """

    arm_joints: tuple[str, ...]
    end_point_frame: str
    passive_joints: Mapping[str, PassiveJoint]
    appendage_tip_frames: tuple[str, ...] = ()
    initial_arm_angles_deg: tuple[float, ...] = ()
    description: str = ""
    roots: tuple[str, ...] = ROOTS
    task_rows: tuple[int, ...] = PAPER_TASK_ROWS
    ft_joints: tuple[str, ...] = ()
    panels: tuple[PanelSpec, ...] = ()
    stiffness_matrix: tuple[tuple[float, ...], ...] = ()
    damping_matrix: tuple[tuple[float, ...], ...] = ()
    arm_drives: Mapping[str, ArmDrive] = field(default_factory=lambda: MappingProxyType({}))
    notes: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))

    def __post_init__(self) -> None:
        object.__setattr__(self, "passive_joints", _frozen(self.passive_joints))
        object.__setattr__(self, "arm_drives", _frozen(self.arm_drives))
        object.__setattr__(self, "notes", _frozen(self.notes))
        if not self.initial_arm_angles_deg:
            object.__setattr__(self, "initial_arm_angles_deg", (0.0,) * len(self.arm_joints))
        bad_rows = [r for r in self.task_rows if r not in range(6)]
        if not self.task_rows or bad_rows or len(set(self.task_rows)) != len(self.task_rows):
            raise URDFError(
                f"task_rows must be distinct rows among 0-5 (x y z, then rotations), got {list(self.task_rows)}"
            )
        bad_roots = [r for r in self.roots if r not in ROOTS]
        if not self.roots or bad_roots:
            raise URDFError(f"roots must be among {', '.join(ROOTS)}, got {list(self.roots)}")
        _check_each_joint_once(self)
        appendage = set(self.passive_joints)
        for name in self.ft_joints:
            if name not in appendage:
                raise URDFError(f"F/T joint {name!r} is not a passive joint; passive joints: {', '.join(appendage)}")
        for panel in self.panels:
            stray = [j for j in panel.joints if j not in appendage]
            if stray:
                raise URDFError(f"panel {panel.name!r} names joints that are not passive joints: {stray}")
        if self.arm_drives and set(self.arm_drives) != set(self.arm_joints):
            raise URDFError(
                f"arm_drives names {sorted(self.arm_drives)}; give one drive for each arm joint {list(self.arm_joints)}"
            )
        for what, rows, diagonal in (
            (
                "stiffness_matrix_nm_per_rad",
                self.stiffness_matrix,
                [p.stiffness_nm_per_rad for p in self.passive_joints.values()],
            ),
            (
                "damping_matrix_nms_per_rad",
                self.damping_matrix,
                [p.damping_nms_per_rad for p in self.passive_joints.values()],
            ),
        ):
            _check_coupling_matrix(what, rows, diagonal)

    @property
    def appendage_joints(self) -> tuple[str, ...]:
        """φ_f's joints, in order."""
        return tuple(self.passive_joints)

    def to_json(self) -> str:
        """The file's text (keys in a fixed order, so that a regenerated file diffs cleanly)."""
        doc: dict[str, Any] = {
            "comment": "spacebot companion of the URDF beside it: roles of joints and passive-joint parameters",
            "description": self.description,
            "roots": list(self.roots),
            "arm_joints": list(self.arm_joints),
            "end_point_frame": self.end_point_frame,
            "appendage_tip_frames": list(self.appendage_tip_frames),
            "initial_arm_angles_deg": list(self.initial_arm_angles_deg),
            "passive_joints": {
                name: {"stiffness_nm_per_rad": p.stiffness_nm_per_rad, "damping_nms_per_rad": p.damping_nms_per_rad}
                for name, p in self.passive_joints.items()
            },
            "task_rows": list(self.task_rows),
        }
        if self.stiffness_matrix:
            doc["stiffness_matrix_nm_per_rad"] = [list(row) for row in self.stiffness_matrix]
        if self.damping_matrix:
            doc["damping_matrix_nms_per_rad"] = [list(row) for row in self.damping_matrix]
        if self.ft_joints:
            doc["ft_joints"] = list(self.ft_joints)
        if self.arm_drives:
            doc["arm_drives"] = {name: self.arm_drives[name].to_json() for name in self.arm_joints}
        if self.panels:
            doc["panels"] = {panel.name: panel.to_json() for panel in self.panels}
        doc.update({k: v for k, v in self.notes.items() if k not in doc})
        return json.dumps(doc, indent=2) + "\n"

    @classmethod
    def from_json(cls, text: str, source: str = "the companion file") -> Companion:
        """Parse a companion file's text, each key by its typed reader (:func:`_one`, :func:`_many`, :func:`_table`,
        :func:`_matrix`); :class:`~spacebot.errors.URDFError` names what is wrong."""
        try:
            doc = _table(
                "the file", json.loads(text, object_pairs_hook=_unique_keys), _REQUIRED, _OPTIONAL, closed=False
            )
            get = doc.get
            if "trial_defaults" in doc:
                keys = (
                    ", ".join(sorted(map(str, doc["trial_defaults"])))
                    if isinstance(doc["trial_defaults"], dict)
                    else ""
                )
                raise URDFError(
                    f"trial_defaults{f' ({keys})' if keys else ''}: a companion file describes the robot only; put "
                    "its trial settings in a trial config file (TOML) and pass it with --config FILE, or set them "
                    "with --set KEY=VALUE"
                )
            return cls(
                arm_joints=_many(_NAME, "arm_joints", doc["arm_joints"], " (joints, base to tip)"),
                end_point_frame=_one(_NAME, "end_point_frame", doc["end_point_frame"]),
                passive_joints={
                    name: _passive_joint(name, entry)
                    for name, entry in _table("passive_joints", doc["passive_joints"]).items()
                },
                appendage_tip_frames=_many(_NAME, "appendage_tip_frames", get("appendage_tip_frames", [])),
                initial_arm_angles_deg=_many(
                    _NUMBER,
                    "initial_arm_angles_deg",
                    get("initial_arm_angles_deg", []),
                    " (degrees, one per arm joint)",
                ),
                description=_one(_TEXT, "description", get("description", "")),
                roots=_many(_NAME, "roots", get("roots", list(ROOTS)), f" ({', '.join(ROOTS)})"),
                task_rows=_many(_WHOLE, "task_rows", get("task_rows", list(PAPER_TASK_ROWS)), " (row indices 0-5)"),
                ft_joints=_many(_NAME, "ft_joints", get("ft_joints", [])),
                panels=tuple(_panel(name, entry) for name, entry in _table("panels", get("panels", {})).items()),
                stiffness_matrix=_matrix("stiffness_matrix_nm_per_rad", get("stiffness_matrix_nm_per_rad", [])),
                damping_matrix=_matrix("damping_matrix_nms_per_rad", get("damping_matrix_nms_per_rad", [])),
                arm_drives={
                    name: _arm_drive(name, entry) for name, entry in _table("arm_drives", get("arm_drives", {})).items()
                },
                notes={k: v for k, v in doc.items() if k not in _REQUIRED + _OPTIONAL},
            )
        except URDFError as exc:
            raise URDFError(f"companion file {source}: {exc}") from None
        except json.JSONDecodeError as exc:
            raise URDFError(f"companion file {source} is not valid JSON: {exc}") from None

    @classmethod
    def read(cls, urdf_path: Path) -> Companion:
        """The companion of the URDF at ``urdf_path``."""
        path = companion_path(urdf_path)
        if not path.is_file():
            raise URDFError(
                f"companion file {path.name} not found next to {urdf_path.name}; it names the arm joints, "
                "the end-point frame and the passive joints' stiffness/damping (see scripts/make_urdf.py)"
            )
        return cls.from_json(read_text_file(path, "companion file"), str(path))

    def write(self, urdf_path: Path) -> Path:
        """Write the companion of ``urdf_path``; return its path."""
        return write_text_atomic(companion_path(urdf_path), self.to_json())
