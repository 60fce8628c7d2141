"""The orbital servicers' arms: where each manipulator lives in example-robot-data, how spacebot drives it
(:class:`ArmSpec`, :data:`PANDA`, :data:`UR5`), and its URDF read as a yourdfpy robot (:func:`load_arm`)."""

from __future__ import annotations

import importlib.metadata
import io
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pinocchio as pin
import yourdfpy

from spacebot.errors import URDFError
from spacebot.model.meshes import example_robot_data_share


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
