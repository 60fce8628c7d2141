"""Generate the paper robot's URDF and its passive-joint companion from :mod:`spacebot.model.params`,
and the same robot with its appendage cut into a chain of N virtual joints (for the benchmark).

The URDF carries geometry, masses and inertias; URDF has no field for a joint's stiffness, so the
passive (virtual) joints' K_f and D_f, and the roles of the joints, go to a companion JSON file
next to the URDF (``<name>.spacebot.json``, :class:`~spacebot.model.companion.Companion`), which
:func:`spacebot.load_robot` reads.

Every URDF writer of spacebot (this module, :mod:`spacebot.model.multimode`, :mod:`spacebot.model.orbit`)
builds yourdfpy objects and serialises them with :func:`urdf_xml_text` (lxml, yourdfpy's own XML library).

Collision geometry: every body the robot could hit itself with carries its visual box as a ``<collision>``
(the base, each arm link's body, each appendage segment's strip and the tip-mass cube), which
:mod:`spacebot.model.collision` reads. The joint cylinders and the end-point sphere are drawn only: the
cylinders are the joints' axes drawn 40 mm wide. The shoulder stands 5 cm off the base's -y face on a
bracket plate along the base's bottom, below the links' plane, and a column up to joint 1's motor
(:func:`_mount_bracket`; the plate is a collision box of the base, the column is drawn only), so the links
sweep over the bracket, never through it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import yourdfpy
from lxml import etree

from spacebot.errors import ParameterError, URDFError
from spacebot.files import write_text_atomic
from spacebot.model.companion import COMPANION_SUFFIX, Companion, PassiveJoint
from spacebot.model.params import PAPER_ROBOT, LinkParams, RobotParams
from spacebot.model.robot import ROOTS, Root, SpaceRobot, load_robot

ARM_JOINT_NAMES = ("arm_joint1", "arm_joint2", "arm_joint3")
APPENDAGE_JOINT_NAME = "appendage_joint"
END_POINT_FRAME = "end_point"
APPENDAGE_TIP_FRAME = "appendage_tip"
PAPER_DESCRIPTION = "the paper's air-bed robot: 8.2 kg base, 3-joint planar arm, one virtual-joint appendage (Fig. 3)"

__all__ = [
    "APPENDAGE_JOINT_NAME",
    "APPENDAGE_TIP_FRAME",
    "ARM_JOINT_NAMES",
    "COMPANION_SUFFIX",
    "END_POINT_FRAME",
    "appendage_joint_names",
    "build_urdf",
    "chain_robot",
    "chain_stiffness_factor",
    "companion",
    "companion_text",
    "urdf_text",
    "urdf_xml_text",
]


def urdf_xml_text(urdf: yourdfpy.URDF) -> str:
    """The URDF file's text of a yourdfpy model: the one serialiser of every spacebot URDF writer."""
    return etree.tostring(urdf.write_xml(), pretty_print=True, xml_declaration=True, encoding="utf-8").decode()


def appendage_joint_names(n_joints: int = 1) -> tuple[str, ...]:
    """The appendage's joints: ``appendage_joint`` alone, or ``appendage_joint1`` … for a chain."""
    if n_joints == 1:
        return (APPENDAGE_JOINT_NAME,)
    return tuple(f"{APPENDAGE_JOINT_NAME}{i}" for i in range(1, n_joints + 1))


def _segment_end_frames(n_joints: int) -> tuple[str, ...]:
    return (*(f"appendage_seg{i}_end" for i in range(1, n_joints)), APPENDAGE_TIP_FRAME)


def _segment_lengths(length_m: float, n_joints: int, lengths: Sequence[float] | None) -> tuple[float, ...]:
    if lengths is None:
        return (length_m / n_joints,) * n_joints
    out = tuple(float(x) for x in lengths)
    if len(out) != n_joints or not all(x > 0 for x in out) or not math.isclose(sum(out), length_m, rel_tol=1e-12):
        raise ParameterError(f"need {n_joints} positive segment lengths summing to l_f = {length_m} m, got {list(out)}")
    return out


def chain_stiffness_factor(n_joints: int) -> float:
    """k / K_f for a chain of ``n_joints`` equal segments with equal joint stiffness k.

    A tip force F on a chain of rigid segments of length l_f/N bends joint i (from the root,
    i = 0 … N−1, lever arm d_i = (N − i) l_f / N) by F d_i / k; the tip moves Σ θ_i d_i = F Σ d_i² / k.
    The single virtual joint moves F l_f² / K_f, so the same static tip stiffness needs
    k = K_f Σ (d_i / l_f)² = K_f (N + 1)(2N + 1) / (6N).
    """
    if isinstance(n_joints, bool) or not isinstance(n_joints, int) or n_joints < 1:
        raise ParameterError(f"a chain needs at least one joint, got {n_joints!r}")
    return (n_joints + 1) * (2 * n_joints + 1) / (6 * n_joints)


_COLORS = {
    "base": (0.55, 0.57, 0.60, 1.0),
    "link": (0.95, 0.55, 0.10, 1.0),
    "joint": (0.15, 0.15, 0.18, 1.0),
    "panel": (0.20, 0.35, 0.80, 1.0),
    "tip": (0.85, 0.10, 0.10, 1.0),
    "end_point": (0.10, 0.75, 0.20, 1.0),
}


def _pose(x: float = 0.0, y: float = 0.0, z: float = 0.0, yaw: float = 0.0) -> np.ndarray:
    """Homogeneous transform of a planar pose (translation, then rotation about z)."""
    c, s = math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    T[:3, 3] = [x, y, z]
    return T


def _box_inertia(mass: float, sx: float, sy: float, sz: float) -> np.ndarray:
    return np.diag([mass * (sy**2 + sz**2) / 12, mass * (sx**2 + sz**2) / 12, mass * (sx**2 + sy**2) / 12])


def _material(name: str) -> yourdfpy.Material:
    return yourdfpy.Material(name=name, color=yourdfpy.Color(rgba=np.array(_COLORS[name])))


def _visual(name: str, geometry: yourdfpy.Geometry, origin: np.ndarray, color: str) -> yourdfpy.Visual:
    return yourdfpy.Visual(name=name, origin=origin, geometry=geometry, material=_material(color))


def _collision(name: str, geometry: yourdfpy.Geometry, origin: np.ndarray) -> yourdfpy.Collision:
    return yourdfpy.Collision(name=name, origin=origin, geometry=geometry)


def _box(sx: float, sy: float, sz: float) -> yourdfpy.Geometry:
    return yourdfpy.Geometry(box=yourdfpy.Box(size=np.array([sx, sy, sz])))


def _cylinder(radius: float, length: float) -> yourdfpy.Geometry:
    return yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=radius, length=length))


def _arm_link(name: str, link: LinkParams) -> yourdfpy.Link:
    com = link.com_fraction * link.length_m
    w = link.width_m
    body, body_origin = _box(link.length_m, 0.6 * w, 0.6 * w), _pose(link.length_m / 2)
    return yourdfpy.Link(
        name=name,
        inertial=yourdfpy.Inertial(
            origin=_pose(com), mass=link.mass_kg, inertia=_box_inertia(link.mass_kg, link.length_m, w, w)
        ),
        visuals=[
            _visual(f"{name}_body", body, body_origin, "link"),
            _visual(f"{name}_motor", _cylinder(0.5 * w, 1.2 * w), _pose(), "joint"),
        ],
        collisions=[_collision(f"{name}_body", body, body_origin)],
    )


def _mount_bracket(params: RobotParams) -> tuple[yourdfpy.Geometry, np.ndarray, yourdfpy.Geometry, np.ndarray] | None:
    """The standoff that holds the shoulder off the base's -y face: a plate and a column (geometry, origin each),
    or None when joint 1's motor housing sits on the face itself.

    The plate runs along the base's bottom from the face to the far side of joint 1's motor housing, as wide
    as the housing: the links sweep over it, never through it, and it is part of the base's collision
    geometry. The column rises from the plate to the housing, coaxial with joint 1 and narrower than the
    housing; link 1 turns on it the way adjacent links turn on their shared joint, so it is drawn only, like
    the joint cylinders.
    """
    base, arm = params.base, params.arm
    w = arm.links[0].width_m
    x, y = arm.mount_xy_m
    near, far = -base.size_y_m / 2, y - 0.5 * w  # the face; the housing's far side
    if y >= near - 0.5 * w or abs(x) > base.size_x_m / 2:  # the housing on the face, or off the face
        return None
    t, bottom, housing = arm.mount_bracket_thickness_m, -base.size_z_m / 2, -0.6 * w
    column = housing - (bottom + t)
    return (
        _box(w, near - far, t),
        _pose(x, (near + far) / 2, bottom + t / 2),
        _cylinder(0.4 * w, column),
        _pose(x, y, bottom + t + column / 2),
    )


def _appendage(
    params: RobotParams, n_joints: int, segment_lengths_m: Sequence[float] | None = None
) -> tuple[list[yourdfpy.Link], list[yourdfpy.Joint]]:
    """The appendage as ``n_joints`` rigid segments (one: the virtual-joint link of eq. 1-3), of equal length
    unless ``segment_lengths_m`` (root to tip, summing to l_f) says otherwise.

    The beam's mass is spread along the segments by length, the tip mass sits at the end of the last; each
    segment is a rod (no inertia about its own axis) plus, on the last, the tip cube by the parallel-axis rule.
    """
    app = params.appendage
    lengths = _segment_lengths(app.length_m, n_joints, segment_lengths_m)
    mt, tip = app.tip_mass_kg, app.tip_size_m
    links: list[yourdfpy.Link] = []
    joints: list[yourdfpy.Joint] = []
    names, ends = appendage_joint_names(n_joints), _segment_end_frames(n_joints)
    parent, origin = "base", _pose(*app.mount_xy_m, yaw=app.mount_yaw_rad)
    for i, (joint_name, end, seg) in enumerate(zip(names, ends, lengths, strict=True), start=1):
        ms = app.beam_mass_kg / n_joints if segment_lengths_m is None else app.beam_mass_kg * seg / app.length_m
        last = i == n_joints
        link_name = "appendage_link" if n_joints == 1 else f"appendage_link{i}"
        beam = "appendage_beam" if n_joints == 1 else f"appendage_beam{i}"
        m_tip = mt if last else 0.0
        mass = ms + m_tip
        com = (ms * seg / 2 + m_tip * seg) / mass
        # rotational inertia about the segment's centre of mass: the rod, and the tip cube
        inertia = np.diag([0.0, ms * seg**2 / 12, ms * seg**2 / 12]) + ms * np.diag([0, 1, 1]) * (seg / 2 - com) ** 2
        if last:
            inertia = inertia + (_box_inertia(mt, tip, tip, tip) + mt * np.diag([0, 1, 1]) * (seg - com) ** 2)
        strip = _box(seg, 0.006, app.beam_width_m)
        links.append(
            yourdfpy.Link(
                name=link_name,
                inertial=yourdfpy.Inertial(origin=_pose(com), mass=mass, inertia=inertia),
                visuals=[_visual(beam, strip, _pose(seg / 2), "panel")],
                collisions=[_collision(beam, strip, _pose(seg / 2))],
            )
        )
        if last:
            cube = _box(tip, tip, tip)
            end_link = yourdfpy.Link(
                name=end,
                visuals=[_visual("tip_mass", cube, _pose(), "tip")],
                collisions=[_collision("tip_mass", cube, _pose())],
            )
        else:
            end_link = yourdfpy.Link(
                name=end, visuals=[_visual(f"{end}_hinge", _cylinder(0.004, app.beam_width_m), _pose(), "joint")]
            )
        links.append(end_link)
        joints.append(
            yourdfpy.Joint(
                name=joint_name,
                type="revolute",
                parent=parent,
                child=link_name,
                origin=origin,
                axis=np.array([0.0, 0.0, 1.0]),
                limit=yourdfpy.Limit(effort=10.0, velocity=10.0, lower=-app.joint_limit_rad, upper=app.joint_limit_rad),
            )
        )
        joints.append(yourdfpy.Joint(name=f"{end}_joint", type="fixed", parent=link_name, child=end, origin=_pose(seg)))
        parent, origin = link_name, _pose(seg)
    return links, joints


def build_urdf(
    params: RobotParams = PAPER_ROBOT, n_appendage_joints: int = 1, segment_lengths_m: Sequence[float] | None = None
) -> yourdfpy.URDF:
    """The robot of Fig. 3 as a yourdfpy model: base, 3-link arm, virtual-joint appendage.

    ``n_appendage_joints`` > 1 cuts the appendage into that many segments, of equal length (:func:`chain_robot`)
    or of ``segment_lengths_m`` (the beam plant, :mod:`spacebot.model.beam`).
    """
    chain_stiffness_factor(n_appendage_joints)  # checks the count
    base, arm = params.base, params.arm
    links = [
        yourdfpy.Link(
            name="base",
            inertial=yourdfpy.Inertial(
                origin=_pose(),
                mass=base.mass_kg,
                inertia=_box_inertia(base.mass_kg, base.size_x_m, base.size_y_m, base.size_z_m),
            ),
            visuals=[_visual("base_body", _box(base.size_x_m, base.size_y_m, base.size_z_m), _pose(), "base")],
            collisions=[_collision("base_body", _box(base.size_x_m, base.size_y_m, base.size_z_m), _pose())],
        )
    ]
    bracket = _mount_bracket(params)
    if bracket is not None:
        plate, plate_origin, column, column_origin = bracket
        links[0].visuals += [
            _visual("shoulder_bracket", plate, plate_origin, "base"),
            _visual("shoulder_column", column, column_origin, "joint"),
        ]
        links[0].collisions.append(_collision("shoulder_bracket", plate, plate_origin))
    # The appendage comes first in the file on purpose: index sets must come from joint names.
    app_links, joints = _appendage(params, n_appendage_joints, segment_lengths_m)
    links += app_links
    parent, origin = "base", _pose(*arm.mount_xy_m, yaw=arm.mount_yaw_rad)
    for i, (jname, link) in enumerate(zip(ARM_JOINT_NAMES, arm.links, strict=True), start=1):
        lname = f"link{i}"
        links.append(_arm_link(lname, link))
        joints.append(
            yourdfpy.Joint(
                name=jname,
                type="revolute",
                parent=parent,
                child=lname,
                origin=origin,
                axis=np.array([0.0, 0.0, 1.0]),
                limit=yourdfpy.Limit(effort=5.0, velocity=3.0, lower=-arm.joint_limit_rad, upper=arm.joint_limit_rad),
            )
        )
        parent, origin = lname, _pose(link.length_m)
    links.append(
        yourdfpy.Link(
            name=END_POINT_FRAME,
            visuals=[
                _visual(
                    "end_point_marker", yourdfpy.Geometry(sphere=yourdfpy.Sphere(radius=0.012)), _pose(), "end_point"
                )
            ],
        )
    )
    joints.append(
        yourdfpy.Joint(name="end_point_joint", type="fixed", parent=parent, child=END_POINT_FRAME, origin=origin)
    )
    materials = [_material(name) for name in _COLORS]
    robot = yourdfpy.Robot(name=params.name, links=links, joints=joints, materials=materials)
    return yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)


def urdf_text(
    params: RobotParams = PAPER_ROBOT, n_appendage_joints: int = 1, segment_lengths_m: Sequence[float] | None = None
) -> str:
    """The URDF file's text (:func:`build_urdf`), validated by yourdfpy."""
    model = build_urdf(params, n_appendage_joints, segment_lengths_m)
    if not model.validate():
        raise URDFError(f"yourdfpy rejects the generated URDF of {params.name!r}: {model.errors}")
    return urdf_xml_text(model)


def companion(params: RobotParams = PAPER_ROBOT, n_appendage_joints: int = 1) -> Companion:
    """The companion: joint roles and the passive joints' stiffness and damping (eq. 5).

    A chain's joints each get k = K_f · :func:`chain_stiffness_factor` (the chain's static tip stiffness
    is the single joint's) and the damping D_f scaled by the same factor.
    """
    app = params.appendage
    factor = chain_stiffness_factor(n_appendage_joints) if n_appendage_joints > 1 else 1.0
    passive = PassiveJoint(app.stiffness_nm_per_rad * factor, round(app.damping_nms_per_rad, 12) * factor)
    return Companion(
        arm_joints=ARM_JOINT_NAMES,
        end_point_frame=END_POINT_FRAME,
        passive_joints={name: passive for name in appendage_joint_names(n_appendage_joints)},
        appendage_tip_frames=_segment_end_frames(n_appendage_joints),
        initial_arm_angles_deg=params.arm.initial_angles_deg,
        description=PAPER_DESCRIPTION
        if n_appendage_joints == 1
        else f"the paper's robot, its appendage a chain of {n_appendage_joints} virtual joints",
        roots=ROOTS,
        task_rows=(0, 1),
    )


def companion_text(params: RobotParams = PAPER_ROBOT) -> str:
    """The companion file's text of the paper's robot."""
    return companion(params).to_json()


def chain_robot(n_joints: int, folder: Path, root: Root = "free-flyer") -> SpaceRobot:
    """The paper's robot with its appendage a chain of ``n_joints`` virtual joints, written into ``folder``.

    Joints are ``appendage_joint1`` … (``appendage_joint`` for one joint: then the file is the paper
    robot's, with the same dynamics); frames ``appendage_seg{i}_end`` mark each segment's end and
    ``appendage_tip`` the last. Writes ``paper_robot_chain<N>.urdf`` and its companion, and loads them.
    """
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"paper_robot_chain{n_joints}.urdf"
    write_text_atomic(path, urdf_text(PAPER_ROBOT, n_joints))
    companion(PAPER_ROBOT, n_joints).write(path)
    return load_robot(path, root=root)
