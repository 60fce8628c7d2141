"""Generate the paper robot's URDF and its passive-joint companion from :mod:`spacebot.model.params`.

The URDF carries geometry, masses and inertias; URDF has no field for a joint's stiffness, so the
passive (virtual) joints' K_f and D_f, and the roles of the joints, go to a companion JSON file
next to the URDF (``<name>.spacebot.json``), which :func:`spacebot.load_robot` reads.
"""

from __future__ import annotations

import json
import math

import numpy as np
import yourdfpy
from lxml import etree

from spacebot.model.params import PAPER_ROBOT, LinkParams, RobotParams

ARM_JOINT_NAMES = ("arm_joint1", "arm_joint2", "arm_joint3")
APPENDAGE_JOINT_NAME = "appendage_joint"
END_POINT_FRAME = "end_point"
APPENDAGE_TIP_FRAME = "appendage_tip"
COMPANION_SUFFIX = ".spacebot.json"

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


def _box(sx: float, sy: float, sz: float) -> yourdfpy.Geometry:
    return yourdfpy.Geometry(box=yourdfpy.Box(size=np.array([sx, sy, sz])))


def _cylinder(radius: float, length: float) -> yourdfpy.Geometry:
    return yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=radius, length=length))


def _arm_link(name: str, link: LinkParams) -> yourdfpy.Link:
    com = link.com_fraction * link.length_m
    w = link.width_m
    return yourdfpy.Link(
        name=name,
        inertial=yourdfpy.Inertial(
            origin=_pose(com), mass=link.mass_kg, inertia=_box_inertia(link.mass_kg, link.length_m, w, w)
        ),
        visuals=[
            _visual(f"{name}_body", _box(link.length_m, 0.6 * w, 0.6 * w), _pose(link.length_m / 2), "link"),
            _visual(f"{name}_motor", _cylinder(0.5 * w, 1.2 * w), _pose(), "joint"),
        ],
    )


def build_urdf(params: RobotParams = PAPER_ROBOT) -> yourdfpy.URDF:
    """The robot of Fig. 3 as a yourdfpy model: base, 3-link arm, virtual-joint appendage."""
    base, arm, app = params.base, params.arm, params.appendage
    links = [
        yourdfpy.Link(
            name="base",
            inertial=yourdfpy.Inertial(
                origin=_pose(),
                mass=base.mass_kg,
                inertia=_box_inertia(base.mass_kg, base.size_x_m, base.size_y_m, base.size_z_m),
            ),
            visuals=[_visual("base_body", _box(base.size_x_m, base.size_y_m, base.size_z_m), _pose(), "base")],
        )
    ]
    # The appendage comes first in the file on purpose: index sets must come from joint names.
    lf, ms, mt, tip = app.length_m, app.beam_mass_kg, app.tip_mass_kg, app.tip_size_m
    m_app = ms + mt
    com = (ms * lf / 2 + mt * lf) / m_app
    # Rotational inertia about the link's centre of mass: beam rod + tip cube (parallel axis).
    i_beam = np.diag([0.0, ms * lf**2 / 12, ms * lf**2 / 12]) + ms * np.diag([0, 1, 1]) * (lf / 2 - com) ** 2
    i_tip = _box_inertia(mt, tip, tip, tip) + mt * np.diag([0, 1, 1]) * (lf - com) ** 2
    links.append(
        yourdfpy.Link(
            name="appendage_link",
            inertial=yourdfpy.Inertial(origin=_pose(com), mass=m_app, inertia=i_beam + i_tip),
            visuals=[
                _visual("appendage_beam", _box(lf, 0.006, app.beam_width_m), _pose(lf / 2), "panel"),
            ],
        )
    )
    links.append(
        yourdfpy.Link(name=APPENDAGE_TIP_FRAME, visuals=[_visual("tip_mass", _box(tip, tip, tip), _pose(), "tip")])
    )
    joints = [
        yourdfpy.Joint(
            name=APPENDAGE_JOINT_NAME,
            type="revolute",
            parent="base",
            child="appendage_link",
            origin=_pose(*app.mount_xy_m, yaw=app.mount_yaw_rad),
            axis=np.array([0.0, 0.0, 1.0]),
            limit=yourdfpy.Limit(effort=10.0, velocity=10.0, lower=-app.joint_limit_rad, upper=app.joint_limit_rad),
        )
    ]
    joints.append(
        yourdfpy.Joint(
            name="appendage_tip_joint",
            type="fixed",
            parent="appendage_link",
            child=APPENDAGE_TIP_FRAME,
            origin=_pose(lf),
        )
    )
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


def urdf_text(params: RobotParams = PAPER_ROBOT) -> str:
    """The URDF file's text, validated by yourdfpy."""
    model = build_urdf(params)
    if not model.validate():
        raise ValueError(f"yourdfpy rejects the generated URDF of {params.name!r}")
    return etree.tostring(model.write_xml(), pretty_print=True, xml_declaration=True, encoding="utf-8").decode()


def companion_text(params: RobotParams = PAPER_ROBOT) -> str:
    """The companion JSON: joint roles and the passive joints' stiffness and damping (eq. 5)."""
    app = params.appendage
    doc = {
        "comment": "spacebot companion of the URDF beside it: roles of joints and passive-joint parameters",
        "arm_joints": list(ARM_JOINT_NAMES),
        "end_point_frame": END_POINT_FRAME,
        "appendage_tip_frames": [APPENDAGE_TIP_FRAME],
        "initial_arm_angles_deg": list(params.arm.initial_angles_deg),
        "passive_joints": {
            APPENDAGE_JOINT_NAME: {
                "stiffness_nm_per_rad": app.stiffness_nm_per_rad,
                "damping_nms_per_rad": round(app.damping_nms_per_rad, 12),
            }
        },
    }
    return json.dumps(doc, indent=2) + "\n"
