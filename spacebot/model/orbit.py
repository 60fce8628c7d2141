"""The orbital servicer: a spacecraft bus, a real arm from example-robot-data, two multi-mode solar panels.

The composed robot is one URDF, made with yourdfpy from three parts:

- the **bus** (:class:`BusParams`), a uniform box, the free-flyer root link ``bus``;
- the **arm**, the Franka Panda (7 DoF, fingers locked) or the UR5 (6 DoF), read from the URDF that the
  ``example-robot-data`` package installs, fixed to the bus's +x face;
- two **solar panels** (:class:`spacebot.model.multimode.PanelParams`) on the ±y faces, each a chain of N
  virtual joints (:func:`spacebot.model.multimode.fit_chain`), bending out of the panel's plane (toward ±z of
  the bus) and, optionally, twisting about the panel's long axis.

Meshes keep the arm's own ``package://example-robot-data/...`` URIs, so the URDF text names no path of
any machine; :func:`spacebot.model.meshes.example_robot_data_share` finds the folder that resolves them (pass it to
Pinocchio's ``package_dirs``), and :func:`orbit_urdf_text` with ``mesh_paths="absolute"`` writes a copy
with absolute paths for tools that cannot resolve ``package://``.

Collision geometry (:mod:`spacebot.model.collision`): the arm keeps example-robot-data's own collision meshes
(``meshes/collision/*.stl``; the Panda's fingers are boxes there); the bus and the panels' plates and edge
bars carry their visual boxes as ``<collision>`` elements.

Bus frame: origin at the box centre; the arm on the +x face, the panels along ±y, the panels' normal
(their out-of-plane direction) along +z.
"""

from __future__ import annotations

import importlib.metadata
import io
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

import numpy as np
import pinocchio as pin
import scipy.linalg
import yourdfpy
from lxml import etree

from spacebot.errors import ParameterError, URDFError
from spacebot.files import write_text_atomic
from spacebot.model.companion import ArmDrive, Companion, PanelSpec, PassiveJoint
from spacebot.model.meshes import example_robot_data_share, resolve_mesh_path
from spacebot.model.multimode import FittedChain, PanelParams, chain_elements, fit_chain
from spacebot.model.registry import SERVICER_BEAM_JOINTS
from spacebot.model.robot import SpaceRobot
from spacebot.model.urdf import urdf_xml_text

MeshPaths = Literal["package", "absolute"]
BUS_LINK = "bus"
PANEL_PREFIXES = ("panel_left", "panel_right")
"""Prefixes of the two panels' links and joints: +y (left) and -y (right) of the bus."""


@dataclass(frozen=True)
class BusParams:
    """The spacecraft bus: a uniform box (assumed values, a small servicer of a few hundred kg).

    Attributes:
        mass_kg: bus mass [kg] (structure, tanks, avionics, everything but the arm and the panels).
        size_x_m, size_y_m, size_z_m: box edges [m]; the arm's face is +x, the panels' faces ±y.
    """

    mass_kg: float = 300.0
    size_x_m: float = 1.2
    size_y_m: float = 1.0
    size_z_m: float = 1.0

    def __post_init__(self) -> None:
        for name in ("mass_kg", "size_x_m", "size_y_m", "size_z_m"):
            if not getattr(self, name) > 0:
                raise ParameterError(f"BusParams.{name} must be > 0, got {getattr(self, name)}")

    @property
    def inertia_kg_m2(self) -> np.ndarray:
        """Principal inertia of the uniform box about its centre, diag [kg m²] (50, 61, 61 by default)."""
        m, x, y, z = self.mass_kg, self.size_x_m, self.size_y_m, self.size_z_m
        return np.diag([m * (y**2 + z**2) / 12, m * (x**2 + z**2) / 12, m * (x**2 + y**2) / 12])


@dataclass(frozen=True)
class ArmSpec:
    """Where a manipulator lives in example-robot-data and how spacebot uses it.

    Attributes:
        name: short name (``panda``, ``ur5``).
        urdf: path of its URDF inside the example-robot-data share folder.
        root_link: the link fixed to the bus.
        arm_joints: the actuated joints, base to tip (φ_m).
        end_point_frame: the end-point frame (a tool frame of the arm).
        initial_angles_deg: the initial arm pose [deg], away from singularities and joint limits.
        task_rows: the end-point rows its redundancy is meant for (0-2 position, 3-5 orientation); the
            loop controls exactly these rows (angular rows are commanded to zero: the hand holds its
            initial orientation).
        description: the arm in a few words, for ``spacebot robots``.
        locked_joints: joints made fixed at the given position [m or rad] (the Panda's fingers).
        dropped_links: links removed with the joints that reach them (the UR5's ``world``).
        drive_gear_ratio, drive_armature_kg_m2: every arm joint's gear ratio and its rotor's inertia seen at the
            joint, for the velocity-loop servo (the torque and rate limits are the arm URDF's own, the maker's
            published figures); see :data:`PANDA` and :data:`UR5` for the sources.
    """

    name: str
    urdf: str
    root_link: str
    arm_joints: tuple[str, ...]
    end_point_frame: str
    initial_angles_deg: tuple[float, ...]
    task_rows: tuple[int, ...] = (0, 1, 2)
    description: str = ""
    locked_joints: tuple[tuple[str, float], ...] = ()
    dropped_links: tuple[str, ...] = ()
    drive_gear_ratio: float = 100.0
    drive_armature_kg_m2: float = 0.1


PANDA = ArmSpec(
    name="panda",
    urdf="robots/panda_description/urdf/panda.urdf",
    root_link="panda_link0",
    arm_joints=tuple(f"panda_joint{i}" for i in range(1, 8)),
    end_point_frame="panda_hand_tcp",
    # Franka's "ready" pose turned by 90 deg at joint 1, so that the arm's plane is the bus's x-y plane:
    # the elbow's self-motion (the null space of the 6-D task) then moves along the bus's z, the
    # direction in which the panels' first (symmetric) mode moves the bus. In the "ready" pose itself
    # that self-motion is across it and eq. (18) cannot reach the mode (γ of that mode ≈ 0).
    initial_angles_deg=(90.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0),
    task_rows=(0, 1, 2, 3, 4, 5),  # 7 DoF: redundant for the 6-D task
    description="Franka Panda (7 DoF, fingers locked)",
    locked_joints=(("panda_finger_joint1", 0.02), ("panda_finger_joint2", 0.02)),  # half open, 4 cm gap
    # the limits in the URDF are Franka's datasheet figures (87 N m and 2.175 rad/s on joints 1-4, 12 N m and
    # 2.61 rad/s on joints 5-7); Franka publishes no rotor data: 0.1 kg m² at each joint is MuJoCo Menagerie's
    # Panda model's armature, 100:1 the strain-wave gears' order (assumed)
    drive_gear_ratio=100.0,
    drive_armature_kg_m2=0.1,
)
UR5 = ArmSpec(
    name="ur5",
    urdf="robots/ur_description/urdf/ur5_robot.urdf",
    root_link="base_link",
    arm_joints=(
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ),
    end_point_frame="tool0",
    # wrist 1 at -40 deg: the hand 0.43 m from the shoulder (reach 0.85 m), and a null space of the
    # position task that reaches both low panel modes
    initial_angles_deg=(0.0, -60.0, 100.0, -40.0, -90.0, 0.0),
    task_rows=(0, 1, 2),  # 6 DoF: redundant for the 3-D position task
    description="UR5 (6 DoF)",
    dropped_links=("world",),
    # the URDF's limits are Universal Robots' figures (150 N m, 3.15 rad/s on the base, shoulder and elbow;
    # 28 N m, 3.2 rad/s on the wrists); the rotor's 0.1 kg m² at each joint is MuJoCo Menagerie's UR5e model's
    # armature, the 101:1 strain-wave gear the ratio usually quoted for UR joints (assumed)
    drive_gear_ratio=101.0,
    drive_armature_kg_m2=0.1,
)

DEFAULT_PANEL = PanelParams(
    length_m=2.0,
    width_m=0.9,
    thickness_m=0.025,
    beam_mass_kg=8.0,
    tip_mass_kg=2.0,
    bending_stiffness_nm2=150.0,
    torsional_stiffness_nm2=60.0,
    damping_ratio=0.005,
)
"""A 2 m × 0.9 m panel of 8 kg (4.4 kg/m²) with a 2 kg outer edge frame. EI and GJ are the effective
values of the deployed wing, hinge and yoke compliance included: first bending 0.60 Hz, first torsion
1.5 Hz (large deployed arrays sit at 0.1-1 Hz)."""


ORBIT_TRIAL_DEFAULTS: Mapping[str, Any] = MappingProxyType(
    {
        # the servicer as flown: each panel in the plant is the panel beam with its edge frame as four virtual
        # joints carrying its first four modes (0.60, 4.35, 12.9 and 26.2 Hz), damped 0.5 % each, while the
        # controller and the estimator keep one virtual joint per panel (eq. 3's fit of the first mode)
        "plant.appendage": "beam",
        # each arm joint's velocity loop with its drive's rotor inertia and limits (the companion's arm_drives)
        "servo.model": "velocity-loop",
        # the flight sensors: joint encoders, the gyro and star tracker, strain gauges at each panel root (the
        # F/T of eq. 19) and relative navigation for the pose (spacebot.sim.sensors)
        "sensors.preset": "servicer",
        # the panel's second and third modes reach the root moment too: eq. (19)'s derivative filtered by a first
        # order low-pass at 1 Hz keeps them damped (`spacebot stability`: least ζ 0.0044 on the Panda, 0.0021 on
        # the UR5, the third mode's); the Butterworth's extra lag at the second mode (4.4 Hz) undamps it
        "estimator.order": 1,
        "estimator.cutoff_hz": 1.0,
        # D_c acts through the null space: the damping eq. (18) adds to the panels' two low modes (0.6 Hz, both
        # panels in phase; 0.9 Hz, against the bus's roll) grows with it; 150 N m s/rad leaves (ii) 0.6 % (Panda) and
        # 2 % (UR5) of (i)'s residual vibration, the arms' rates under 0.8 rad/s (their limits: 2.2-3.2 rad/s)
        "controller.D_c": 150.0,
        "controller.D_q": 1.0,
        # 0.15 m along the panels' normal (world +z at t = 0) in 1.2 s: the hand lifts toward a client above
        # the bus's arm face (peak 0.23 m/s). The bus recoils along -z, which drives the panels' symmetric
        # first bending mode (0.6 Hz) head on: (i) leaves about 3 mm (Panda) and 2 mm (UR5) RMS of panel-tip
        # vibration after the move. The hand stays well inside the arms' reach (about 0.85 m).
        "trajectory.direction": (0.0, 0.0, 1.0),
        "trajectory.distance_m": 0.15,
        "trajectory.duration_s": 1.2,
        "duration_s": 12.0,
    }
)
"""Trial defaults of the orbital servicers (dotted config keys; assumed, tuned on the beam plant with
``spacebot stability`` and ``spacebot compare``; ``scripts/robustness.py`` varies them). They go into the
companion file's ``trial_defaults``."""


@dataclass(frozen=True)
class OrbitParams:
    """Everything that defines an orbital servicer (all values assumed; see the module docstring).

    Attributes:
        name: robot (and URDF file) name.
        bus: the bus.
        arm: which manipulator.
        arm_mount_m: the arm's root in the bus frame [m] (centre of the +x face).
        panel: both panels' parameters.
        panel_joints: N, bending joints per panel.
        panel_torsion: whether every panel segment also twists.
        panel_standoff_m: gap between a ±y face and its panel's root (the yoke) [m].
        panel_modal: the panels fitted mode by mode, as the paper robot's beam plant (``fit_chain(modal=True)``:
            tapered segments, a coupled stiffness with the beam's first N modes, modal damping): the servicers'
            beam plants; else the diagonal fit of the first N frequencies (the controller's model, N = 1).
        trial_defaults: dotted trial-config keys whose default differs for this robot.
    """

    name: str = "orbit_panda"
    bus: BusParams = field(default_factory=BusParams)
    arm: ArmSpec = PANDA
    arm_mount_m: tuple[float, float, float] = (0.6, 0.0, 0.0)
    panel: PanelParams = DEFAULT_PANEL
    panel_joints: int = 1
    panel_torsion: bool = False
    panel_standoff_m: float = 0.1
    panel_modal: bool = False
    trial_defaults: Mapping[str, Any] = field(default_factory=lambda: ORBIT_TRIAL_DEFAULTS)

    def __post_init__(self) -> None:
        if not self.panel_standoff_m >= 0:
            raise ParameterError(f"panel_standoff_m must be >= 0, got {self.panel_standoff_m}")

    @property
    def description(self) -> str:
        """One line for ``spacebot robots``."""
        torsion = " and torsion" if self.panel_torsion else ""
        task = "6-D" if len(self.arm.task_rows) == 6 else "3-D position"
        joints = f"{self.panel_joints} bending{torsion} joint{'s' if self.panel_joints > 1 or torsion else ''}"
        fit = (
            f" (the first {self.panel_joints} modes: a beam plant)"
            if self.panel_modal
            else f" (the controllers' model; in the beam plant {min(SERVICER_BEAM_JOINTS)}-{max(SERVICER_BEAM_JOINTS)} modes each)"
        )
        return (
            f"orbital servicer: {self.bus.mass_kg:g} kg bus, {self.arm.description or self.arm.name}, two "
            f"{self.panel.length_m:g} m solar panels of {joints} each{fit}; redundant for a {task} end-point task"
        )


ORBIT_PANDA = OrbitParams()
ORBIT_UR5 = OrbitParams(name="orbit_ur5", arm=UR5)
COMPOSED: dict[str, OrbitParams] = {params.name: params for params in (ORBIT_PANDA, ORBIT_UR5)}
"""The servicers composed here, by URDF file name (``urdf/<name>.urdf``): the controllers' models, each panel one
virtual joint with its first mode (eq. 3's fit)."""


def beam_plant_params(params: OrbitParams, n_joints: int) -> OrbitParams:
    """The beam plant of a servicer: each panel as N virtual joints with the panel beam's first N modes
    (``panel_modal``), written as ``urdf/beam/<name>_beam<N>.urdf``."""
    if n_joints not in SERVICER_BEAM_JOINTS:
        raise ParameterError(f"the servicers' beam plants have {SERVICER_BEAM_JOINTS} joints per panel, not {n_joints}")
    return replace(params, name=f"{params.name}_beam{n_joints}", panel_joints=n_joints, panel_modal=True)


# Arm base: its z along the bus's +x (out of the face), its x along the bus's +z.
_R_BUS_ARM = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])
# Panel frames (x along the panel, y its normal, z across): left along +y, right along -y, normal +z.
_R_BUS_PANEL = {
    "panel_left": np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
    "panel_right": np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
}


def _transform(R: np.ndarray, p: tuple[float, float, float] | np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


@lru_cache(maxsize=4)
def _arm_source(urdf: str) -> str:
    path = example_robot_data_share() / "example-robot-data" / urdf
    if not path.is_file():
        raise URDFError(f"{urdf} is not in example-robot-data {importlib.metadata.version('example-robot-data')}")
    return path.read_text()


def load_arm(spec: ArmSpec) -> yourdfpy.Robot:
    """The arm's URDF as a yourdfpy robot, locked joints made fixed and dropped links removed."""
    urdf = yourdfpy.URDF.load(
        io.BytesIO(_arm_source(spec.urdf).encode()),
        build_scene_graph=False,
        load_meshes=False,
        load_collision_meshes=False,
        filename_handler=yourdfpy.filename_handler_null,
    )
    robot = urdf.robot
    locked = dict(spec.locked_joints)
    missing = sorted(set(locked) - {j.name for j in robot.joints})
    if missing:
        raise URDFError(f"{spec.urdf} has no joint {missing[0]!r} to lock")
    joints = []
    for j in robot.joints:
        if j.parent in spec.dropped_links or j.child in spec.dropped_links:
            continue
        if j.name in locked:
            offset = np.eye(4)
            if j.type == "prismatic":
                offset[:3, 3] = locked[j.name] * np.asarray(j.axis, dtype=float)
            else:
                offset[:3, :3] = pin.AngleAxis(locked[j.name], np.asarray(j.axis, dtype=float)).matrix()
            j = yourdfpy.Joint(name=j.name, type="fixed", parent=j.parent, child=j.child, origin=j.origin @ offset)
        joints.append(j)
    links = [link for link in robot.links if link.name not in spec.dropped_links]
    names = {j.name for j in joints}
    for name in spec.arm_joints:
        if name not in names:
            raise URDFError(f"{spec.urdf} has no joint {name!r}; joints: {', '.join(sorted(names))}")
    return yourdfpy.Robot(name=robot.name, links=links, joints=joints, materials=list(robot.materials))


def arm_mass_kg(spec: ArmSpec) -> float:
    """The arm's mass from its own URDF: the sum of every link's inertial mass."""
    return float(sum(link.inertial.mass for link in load_arm(spec).links if link.inertial is not None))


@dataclass(frozen=True, eq=False)
class OrbitComposition:
    """The composed servicer: its URDF text, its companion and the fitted panel chain."""

    params: OrbitParams
    urdf_text: str
    companion: Companion
    chain: FittedChain

    @property
    def companion_text(self) -> str:
        return self.companion.to_json()


def _with_box_collisions(link: yourdfpy.Link) -> yourdfpy.Link:
    """A panel link whose boxes (plate, edge bar) are also its collision geometry."""
    collisions = [
        yourdfpy.Collision(name=visual.name or link.name, origin=visual.origin, geometry=visual.geometry)
        for visual in link.visuals
        if visual.geometry is not None and visual.geometry.box is not None
    ]
    return yourdfpy.Link(name=link.name, inertial=link.inertial, visuals=link.visuals, collisions=collisions)


def _absolute_mesh_path(fname: str) -> str:
    return str(resolve_mesh_path(fname))


def mesh_filenames(urdf_text: str) -> list[str]:
    """Every mesh file name (visual and collision) in a URDF text."""
    root = etree.fromstring(urdf_text.encode())
    return [str(mesh.get("filename")) for mesh in root.iter("mesh")]


def compose(params: OrbitParams = ORBIT_PANDA, mesh_paths: MeshPaths = "package") -> OrbitComposition:
    """Compose bus, arm and panels into one URDF (validated by yourdfpy) and its companion document."""
    if mesh_paths not in ("package", "absolute"):
        raise ParameterError(f"mesh_paths must be 'package' or 'absolute', got {mesh_paths!r}")
    bus = params.bus
    chain = fit_chain(params.panel, params.panel_joints, torsion=params.panel_torsion, modal=params.panel_modal)
    lengths = chain.elements.joint_positions_m
    segments = np.diff(np.append(lengths, params.panel.length_m)).tolist() if params.panel_modal else None
    arm = load_arm(params.arm)
    bus_box = yourdfpy.Geometry(box=yourdfpy.Box(size=np.array([bus.size_x_m, bus.size_y_m, bus.size_z_m])))
    bus_link = yourdfpy.Link(
        name=BUS_LINK,
        inertial=yourdfpy.Inertial(origin=np.eye(4), mass=bus.mass_kg, inertia=bus.inertia_kg_m2),
        visuals=[
            yourdfpy.Visual(
                name="bus_body",
                origin=np.eye(4),
                geometry=bus_box,
                material=yourdfpy.Material(
                    name="bus_foil", color=yourdfpy.Color(rgba=np.array([0.85, 0.68, 0.25, 1.0]))
                ),
            )
        ],
        collisions=[yourdfpy.Collision(name="bus_body", origin=np.eye(4), geometry=bus_box)],
    )
    links: list[yourdfpy.Link] = [bus_link]
    joints: list[yourdfpy.Joint] = [
        yourdfpy.Joint(
            name=f"{BUS_LINK}_to_{params.arm.name}",
            type="fixed",
            parent=BUS_LINK,
            child=params.arm.root_link,
            origin=_transform(_R_BUS_ARM, params.arm_mount_m),
        )
    ]
    links += arm.links
    joints += arm.joints
    materials = [*arm.materials]
    passive: dict[str, PassiveJoint] = {}
    panels: list[PanelSpec] = []
    stiffness = {n: kd[0] for prefix in PANEL_PREFIXES for n, kd in chain.passive_joints(prefix).items()}
    damping = {n: kd[1] for prefix in PANEL_PREFIXES for n, kd in chain.passive_joints(prefix).items()}
    for prefix, side in zip(PANEL_PREFIXES, (1.0, -1.0), strict=True):
        root = f"{prefix}_root"
        links.append(yourdfpy.Link(name=root))
        joints.append(
            yourdfpy.Joint(
                name=f"{BUS_LINK}_to_{prefix}",
                type="fixed",
                parent=BUS_LINK,
                child=root,
                origin=_transform(
                    _R_BUS_PANEL[prefix], (0.0, side * (bus.size_y_m / 2 + params.panel_standoff_m), 0.0)
                ),
            )
        )
        elements = chain_elements(
            params.panel,
            params.panel_joints,
            torsion=params.panel_torsion,
            prefix=prefix,
            parent=root,
            stiffness=stiffness,
            damping=damping,
            segment_lengths_m=segments,
        )
        links += [_with_box_collisions(link) for link in elements.links]
        joints += elements.joints
        for name, (k, d) in chain.passive_joints(prefix).items():
            passive[name] = PassiveJoint(stiffness_nm_per_rad=k, damping_nms_per_rad=d)
        panels.append(
            PanelSpec(
                name=prefix,
                root_frame=root,
                tip_frame=elements.tip_link,
                joints=elements.joints_in_chain_order,
                bending_joints=elements.bending_joints,
                torsion_joints=elements.torsion_joints,
                normal_axis="y",  # the panel frame's y (see the module docstring)
            )
        )
    robot = yourdfpy.Robot(name=params.name, links=links, joints=joints, materials=materials)
    # yourdfpy writes every mesh file name through its handler: unchanged, or resolved to this machine's path
    handler = yourdfpy.filename_handler_null if mesh_paths == "package" else _absolute_mesh_path
    urdf = yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False, filename_handler=handler)
    if not urdf.validate():
        raise URDFError(f"yourdfpy rejects the composed URDF of {params.name!r}: {urdf.errors}")
    text = urdf_xml_text(urdf)
    panel = params.panel
    notes: dict[str, Any] = {
        "panel_model": {
            "n_bending_joints": params.panel_joints,
            "torsion": params.panel_torsion,
            "beam_bending_frequencies_hz": chain.bending_targets_hz.tolist(),
            "chain_bending_frequencies_hz": chain.bending_frequencies_hz.tolist(),
            "torsion_bar_frequencies_hz": chain.torsion_targets_hz.tolist(),
            "chain_torsion_frequencies_hz": chain.torsion_frequencies_hz.tolist(),
            "length_m": panel.length_m,
            "width_m": panel.width_m,
            "beam_mass_kg": panel.beam_mass_kg,
            "tip_mass_kg": panel.tip_mass_kg,
            "bending_stiffness_nm2": panel.bending_stiffness_nm2,
            "torsional_stiffness_nm2": panel.torsional_stiffness_nm2,
            "damping_ratio": panel.damping_ratio,
        },
        "bus": {"mass_kg": bus.mass_kg, "size_m": [bus.size_x_m, bus.size_y_m, bus.size_z_m]},
        "mesh_package_root": "example-robot-data (the pip package's share folder)",
    }
    arm_limits = {j.name: j.limit for j in arm.joints if j.name in params.arm.arm_joints}
    drives = {
        name: ArmDrive(
            gear_ratio=params.arm.drive_gear_ratio,
            armature_kg_m2=params.arm.drive_armature_kg_m2,
            torque_limit_nm=float(arm_limits[name].effort),
            rate_limit_radps=float(arm_limits[name].velocity),
        )
        for name in params.arm.arm_joints
    }
    matrices: dict[str, Any] = {}
    if params.panel_modal:  # both panels' K and D, block-diagonal in the order of the passive joints
        blocks = [chain.bending_stiffness_matrix, chain.bending_stiffness_matrix]
        matrices["stiffness_matrix"] = _rows(scipy.linalg.block_diag(*blocks))
        blocks = [chain.bending_damping_matrix, chain.bending_damping_matrix]
        matrices["damping_matrix"] = _rows(scipy.linalg.block_diag(*blocks))
        K, D = matrices["stiffness_matrix"], matrices["damping_matrix"]  # the per-joint values: their diagonals
        passive = {name: PassiveJoint(K[i][i], D[i][i]) for i, name in enumerate(passive)}
    companion = Companion(
        arm_joints=params.arm.arm_joints,
        end_point_frame=params.arm.end_point_frame,
        passive_joints=passive,
        appendage_tip_frames=tuple(p.tip_frame for p in panels),
        initial_arm_angles_deg=params.arm.initial_angles_deg,
        description=params.description,
        roots=("free-flyer",),
        task_rows=params.arm.task_rows,
        # the F/T sensor sits at each panel's root: it reads the first joint of the chain
        ft_joints=tuple(p.joints[0] for p in panels),
        panels=tuple(panels),
        trial_defaults=params.trial_defaults,
        arm_drives=drives,
        notes=notes,
        **matrices,
    )
    return OrbitComposition(params=params, urdf_text=text, companion=companion, chain=chain)


def _rows(matrix: np.ndarray) -> tuple[tuple[float, ...], ...]:
    """A matrix as rows of floats to 9 significant digits, symmetric to the bit (the file is the same on every
    machine: the eigen-solvers' last digits differ across BLAS builds)."""
    rounded = np.array([[float(f"{x:.9g}") for x in row] for row in 0.5 * (matrix + matrix.T)])
    return tuple(tuple(float(x) for x in row) for row in rounded)


def build_orbit_robot(params: OrbitParams = ORBIT_PANDA) -> SpaceRobot:
    """Compose the servicer from the installed example-robot-data and load it (free-flyer root).

    ``get_robot("orbit-panda")`` loads the committed ``urdf/orbit_panda.urdf`` instead (the same robot,
    while the committed files are not stale: ``scripts/make_orbit_urdf.py --check``).
    """
    composition = compose(params)
    return SpaceRobot.from_description(composition.urdf_text, composition.companion)


def export_orbit(params: OrbitParams, directory: str | Path, mesh_paths: MeshPaths = "package") -> tuple[Path, Path]:
    """Write ``<name>.urdf`` and its companion ``<name>.spacebot.json`` into ``directory``; return both paths.

    ``mesh_paths="package"`` keeps ``package://example-robot-data/...`` (portable: resolve with
    :func:`spacebot.model.meshes.example_robot_data_share`); ``"absolute"`` writes this installation's file paths.
    """
    composition = compose(params, mesh_paths)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    urdf_path = directory / f"{params.name}.urdf"
    write_text_atomic(urdf_path, composition.urdf_text)
    return urdf_path, composition.companion.write(urdf_path)


def with_panels(params: OrbitParams, n_joints: int, torsion: bool = False) -> OrbitParams:
    """A copy of ``params`` with N bending joints per panel (and torsion joints)."""
    return replace(params, panel_joints=n_joints, panel_torsion=torsion)


__all__ = [
    "COMPOSED",
    "ORBIT_PANDA",
    "ORBIT_TRIAL_DEFAULTS",
    "ORBIT_UR5",
    "PANDA",
    "UR5",
    "ArmSpec",
    "BusParams",
    "OrbitComposition",
    "OrbitParams",
    "arm_mass_kg",
    "beam_plant_params",
    "build_orbit_robot",
    "compose",
    "export_orbit",
    "load_arm",
    "mesh_filenames",
    "with_panels",
]
