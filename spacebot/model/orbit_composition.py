"""An orbital servicer composed into one URDF and its companion: the bus, the arm and the two panel chains,
placed in the bus frame (:func:`compose`, :func:`export_orbit`).

The composed robot is one URDF, made with yourdfpy from three parts:

- the **bus** (:class:`spacebot.model.orbit_params.BusParams`), a uniform box, the free-flyer root link ``bus``;
- the **arm**, the Franka Panda (7 DoF, fingers locked) or the UR5 (6 DoF), read from the URDF that the
  ``example-robot-data`` package installs (:func:`spacebot.model.orbit_arms.load_arm`), fixed to the bus's +x face;
- two **solar panels** (:class:`spacebot.model.panel_params.PanelParams`) on the ±y faces, each a chain of N
  virtual joints (:func:`spacebot.model.multimode.fit_chain`), bending out of the panel's plane (toward ±z of
  the bus) and, optionally, twisting about the panel's long axis.

Meshes keep the arm's own ``package://example-robot-data/...`` URIs, so the URDF text names no path of
any machine; :func:`spacebot.model.meshes.example_robot_data_share` finds the folder that resolves them (pass it to
Pinocchio's ``package_dirs``), and :func:`compose` with ``mesh_paths="absolute"`` writes a copy
with absolute paths for tools that cannot resolve ``package://``.

Collision geometry (:mod:`spacebot.model.collision`): the arm keeps example-robot-data's own collision meshes
(``meshes/collision/*.stl``; the Panda's fingers are boxes there); the bus and the panels' plates and edge
bars carry their visual boxes as ``<collision>`` elements.

Bus frame: origin at the box centre; the arm on the +x face, the panels along ±y, the panels' normal
(their out-of-plane direction) along +z.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import scipy.linalg
import yourdfpy
from lxml import etree

from spacebot.errors import ParameterError, URDFError
from spacebot.files import write_text_atomic
from spacebot.model.chain_urdf import chain_elements
from spacebot.model.companion import ArmDrive, Companion, PanelSpec, PassiveJoint
from spacebot.model.meshes import resolve_mesh_path
from spacebot.model.multimode import FittedChain, fit_chain
from spacebot.model.orbit_arms import load_arm
from spacebot.model.orbit_params import ORBIT_PANDA, OrbitParams
from spacebot.model.urdf import urdf_xml_text

MeshPaths = Literal["package", "absolute"]
BUS_LINK = "bus"
PANEL_PREFIXES = ("panel_left", "panel_right")
"""Prefixes of the two panels' links and joints: +y (left) and -y (right) of the bus."""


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
