"""A panel as a chain of N rigid segments on spring joints, generalising eq. (1)-(3): its URDF links and joints.

Eq. (1)-(3) replace a cantilever by one rigid link on one spring joint whose frequency equals the
beam's first. Here the panel (length l, clamped at its root, a tip mass at its free end) is cut into
N rigid segments of length l/N, each carrying its share m_s/N of the panel's mass (a uniform plate
segment), the last one also the tip mass. A revolute joint at the root of every segment bends the
panel out of its plane; optionally a second joint at the same point twists it about its long axis.

Frame of a panel (the "panel frame", at the root): x along the panel, outward; y the panel's normal
(out-of-plane direction); z across its width. Bending joints turn about +z (a positive angle moves
the tip toward +y), torsion joints about +x.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import yourdfpy

from spacebot.errors import ParameterError
from spacebot.model.panel_params import PanelParams
from spacebot.model.urdf import urdf_xml_text

PANEL_COLOR = (0.15, 0.25, 0.65, 1.0)
TIP_COLOR = (0.75, 0.75, 0.78, 1.0)


@dataclass(frozen=True)
class ChainElements:
    """The URDF pieces of one panel chain and the names that matter.

    Attributes:
        links, joints: yourdfpy elements, to be added to a robot.
        bending_joints, torsion_joints: joint names, root to tip.
        joints_in_chain_order: every passive joint, root to tip (per segment: torsion, then bending).
        tip_link: the link at the panel's tip (the tip mass; its frame is the tip frame).
        joint_positions_m: distance of each segment root from the panel root, (N,).
    """

    links: tuple[yourdfpy.Link, ...]
    joints: tuple[yourdfpy.Joint, ...]
    bending_joints: tuple[str, ...]
    torsion_joints: tuple[str, ...]
    joints_in_chain_order: tuple[str, ...]
    tip_link: str
    joint_positions_m: np.ndarray


def _translation(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = [x, y, z]
    return T


def _material(name: str, rgba: tuple[float, float, float, float]) -> yourdfpy.Material:
    return yourdfpy.Material(name=name, color=yourdfpy.Color(rgba=np.array(rgba)))


def _box_inertia(mass: float, sx: float, sy: float, sz: float) -> np.ndarray:
    return np.diag([mass * (sy**2 + sz**2) / 12, mass * (sx**2 + sz**2) / 12, mass * (sx**2 + sy**2) / 12])


def check_chain_layout(n_joints: int, torsion: bool) -> None:
    """Refuse a chain that is not N >= 1 bending joints, with torsion joints or without (``torsion``)."""
    if isinstance(n_joints, bool) or not isinstance(n_joints, int) or n_joints < 1:
        raise ParameterError(f"a chain needs n_joints >= 1 bending joints, got {n_joints!r}")
    if not isinstance(torsion, bool):
        raise ParameterError(f"torsion must be True or False, got {torsion!r}")


def chain_elements(
    panel: PanelParams,
    n_joints: int,
    *,
    torsion: bool = False,
    prefix: str = "panel",
    parent: str = "panel_root",
    origin: np.ndarray | None = None,
    stiffness: dict[str, float] | None = None,
    damping: dict[str, float] | None = None,
    segment_lengths_m: Sequence[float] | None = None,
) -> ChainElements:
    """The links and joints of a panel as N segments of length l/N, or of ``segment_lengths_m`` (root to tip,
    summing to l; each then carries the plate's mass by its length), see the module docstring.

    ``origin`` places the panel frame in ``parent``'s frame. ``stiffness``/``damping`` by joint name
    only go into each joint's URDF ``<dynamics>`` element as documentation (URDF has no spring; the
    companion file is what spacebot reads).
    """
    check_chain_layout(n_joints, torsion)
    if segment_lengths_m is None:
        lengths = [panel.length_m / n_joints] * n_joints
        masses = [panel.beam_mass_kg / n_joints] * n_joints
    else:
        lengths = [float(x) for x in segment_lengths_m]
        if (
            len(lengths) != n_joints
            or not all(x > 0 for x in lengths)
            or not math.isclose(sum(lengths), panel.length_m)
        ):
            raise ParameterError(
                f"need {n_joints} positive segment lengths summing to {panel.length_m} m, got {lengths}"
            )
        masses = [panel.beam_mass_kg * x / panel.length_m for x in lengths]
    w, t = panel.width_m, panel.thickness_m
    links: list[yourdfpy.Link] = []
    joints: list[yourdfpy.Joint] = []
    bending, twisting, order = [], [], []
    seg_material, tip_material = _material(f"{prefix}_cells", PANEL_COLOR), _material(f"{prefix}_edge", TIP_COLOR)
    limit = yourdfpy.Limit(effort=1e3, velocity=10.0, lower=-0.5, upper=0.5)
    joint_parent, joint_origin = parent, np.eye(4) if origin is None else np.asarray(origin, dtype=float)

    def dynamics(name: str) -> yourdfpy.Dynamics | None:
        if stiffness is None:
            return None
        return yourdfpy.Dynamics(damping=(damping or {}).get(name, 0.0), friction=0.0)

    for i, (h, m) in enumerate(zip(lengths, masses, strict=True), start=1):
        seg = f"{prefix}_seg{i}"
        if torsion:
            twist_link, twist_joint = f"{seg}_twist", f"{prefix}_twist{i}"
            links.append(yourdfpy.Link(name=twist_link))  # massless: the two joints share a point
            joints.append(
                yourdfpy.Joint(
                    name=twist_joint,
                    type="revolute",
                    parent=joint_parent,
                    child=twist_link,
                    origin=joint_origin,
                    axis=np.array([1.0, 0.0, 0.0]),
                    limit=limit,
                    dynamics=dynamics(twist_joint),
                )
            )
            twisting.append(twist_joint)
            order.append(twist_joint)
            joint_parent, joint_origin = twist_link, np.eye(4)
        bend_joint = f"{prefix}_bend{i}"
        links.append(
            yourdfpy.Link(
                name=seg,
                inertial=yourdfpy.Inertial(origin=_translation(h / 2), mass=m, inertia=_box_inertia(m, h, t, w)),
                visuals=[
                    yourdfpy.Visual(
                        name=f"{seg}_plate",
                        origin=_translation(h / 2),
                        geometry=yourdfpy.Geometry(box=yourdfpy.Box(size=np.array([0.98 * h, max(t, 0.005), w]))),
                        material=seg_material,
                    )
                ],
            )
        )
        joints.append(
            yourdfpy.Joint(
                name=bend_joint,
                type="revolute",
                parent=joint_parent,
                child=seg,
                origin=joint_origin,
                axis=np.array([0.0, 0.0, 1.0]),
                limit=limit,
                dynamics=dynamics(bend_joint),
            )
        )
        bending.append(bend_joint)
        order.append(bend_joint)
        joint_parent, joint_origin = seg, _translation(h)
    tip = f"{prefix}_tip"
    mt = panel.tip_mass_kg
    links.append(
        yourdfpy.Link(
            name=tip,
            # a slender bar across the width: no inertia about its own axis (z), m w²/12 about x and y
            inertial=yourdfpy.Inertial(
                origin=np.eye(4), mass=mt, inertia=np.diag([mt * w**2 / 12, mt * w**2 / 12, 0.0])
            )
            if mt > 0
            else None,
            visuals=[
                yourdfpy.Visual(
                    name=f"{tip}_edge",
                    origin=np.eye(4),
                    geometry=yourdfpy.Geometry(box=yourdfpy.Box(size=np.array([0.03, 0.03, w]))),
                    material=tip_material,
                )
            ],
        )
    )
    joints.append(
        yourdfpy.Joint(name=f"{tip}_joint", type="fixed", parent=joint_parent, child=tip, origin=joint_origin)
    )
    return ChainElements(
        links=tuple(links),
        joints=tuple(joints),
        bending_joints=tuple(bending),
        torsion_joints=tuple(twisting),
        joints_in_chain_order=tuple(order),
        tip_link=tip,
        joint_positions_m=np.concatenate([[0.0], np.cumsum(lengths)[:-1]]),
    )


def chain_urdf_text(
    panel: PanelParams,
    n_joints: int,
    *,
    torsion: bool = False,
    prefix: str = "panel",
    segment_lengths_m: Sequence[float] | None = None,
) -> str:
    """A URDF of the chain alone, its root link ``<prefix>_root`` fixed (the clamped root)."""
    root = f"{prefix}_root"
    elements = chain_elements(
        panel, n_joints, torsion=torsion, prefix=prefix, parent=root, segment_lengths_m=segment_lengths_m
    )
    robot = yourdfpy.Robot(
        name=f"{prefix}_chain",
        links=[yourdfpy.Link(name=root), *elements.links],
        joints=list(elements.joints),
        materials=[_material(f"{prefix}_cells", PANEL_COLOR), _material(f"{prefix}_edge", TIP_COLOR)],
    )
    urdf = yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)
    return urdf_xml_text(urdf)
