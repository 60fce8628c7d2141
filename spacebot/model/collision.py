"""Which bodies of a robot must not touch, and how far apart they are: Pinocchio's geometry model (coal).

The geometry is the URDF's ``<collision>`` elements (:func:`geometry_model`): boxes for the paper's robot
(:mod:`spacebot.model.urdf`), example-robot-data's collision meshes and boxes for the servicers
(:mod:`spacebot.model.orbit`). Each mesh is replaced by its convex hull (qhull, through coal): GJK on a hull
costs tens of µs where the mesh's bounding-volume tree costs up to 1 ms for two meshes 1 mm apart, the
distance is signed (EPA gives an overlap's depth, where two overlapping meshes read 0), and it errs on the
safe side, since a hull holds its mesh. At rest the Panda's hulls and meshes agree within 2 µm on all 188
pairs; the UR5's forearm and wrist hulls read up to 22 mm closer than their meshes (16 of 70 pairs).

A *body* is what moves as one: the links on one Pinocchio joint (the base carries every link fixed to it,
e.g. the Panda's ``panda_link0``; the last arm joint carries the hand and the locked fingers).

The pairs that must not touch (:func:`collision_pairs`), by the joints' roles in the companion file:

- the base and every arm body, the first one included (it is adjacent to the base, and the one that
  swings into it);
- two arm bodies that are not adjacent (neither is the other's parent joint);
- every arm body and every appendage body.

Adjacent arm bodies share a joint and touch by design, and the appendage's root sits on the base; those
pairs are left out, as are pairs on one body (they never move relative to each other).

Clearance of a pair of geometries, at configuration q, with d(q) its signed distance (coal; negative
when they overlap) and d₀ its distance at rest
(:meth:`SpaceRobot.initial_configuration <spacebot.model.robot.SpaceRobot.initial_configuration>`):

- apart at rest (d₀ ≥ :data:`CONTACT_TOLERANCE_M`): clearance = d; the pair collides when clearance ≤ 0;
- in contact at rest (d₀ < :data:`CONTACT_TOLERANCE_M`: a housing on its mount): clearance = d − d₀, the
  distance lost since rest; the pair collides when clearance < −:data:`CONTACT_TOLERANCE_M` (deeper than at
  rest by more than coal's scatter on touching shapes, about 1e-11 m).
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from spacebot.errors import ParameterError, URDFError
from spacebot.model.meshes import PACKAGE_PREFIX, example_robot_data_share
from spacebot.model.robot import SpaceRobot

CONTACT_TOLERANCE_M = 1e-6
"""Two geometries closer than this at rest are in contact at rest [m]; the depth beyond rest that counts
as a collision for such a pair."""

BASE_JOINT_ID = 1
"""The root joint (free flyer or planar): its body is the base."""


def geometry_model(robot: SpaceRobot, *, convex_hulls: bool = True) -> pin.GeometryModel:
    """The robot's collision geometry from its URDF text (``pin.buildGeomFromUrdfString``, COLLISION).

    ``convex_hulls`` replaces every mesh by its convex hull (the module docstring says why); ``False`` keeps
    the meshes as loaded (bounding-volume trees), for checks.

    ``package://example-robot-data/...`` meshes resolve in the installed example-robot-data
    (:func:`spacebot.model.meshes.example_robot_data_share`).

    Raises:
        URDFError: the URDF has no ``<collision>`` element, or a mesh cannot be loaded.
    """
    package_dirs = [str(example_robot_data_share())] if PACKAGE_PREFIX in robot.urdf_text else []
    try:
        geometry = pin.buildGeomFromUrdfString(
            robot.model, robot.urdf_text, pin.GeometryType.COLLISION, package_dirs=package_dirs
        )
    except (RuntimeError, ValueError) as exc:
        raise URDFError(f"Pinocchio cannot build the collision geometry of {robot!r}: {exc}") from exc
    if geometry.ngeoms == 0:
        raise URDFError(f"{robot!r} has no <collision> geometry; regenerate its URDF (scripts/make_urdf.py)")
    if convex_hulls:
        for g in geometry.geometryObjects:
            if isinstance(g.geometry, coal.BVHModelBase):
                g.geometry.buildConvexHull(True, "Qt")  # keep every hull face a triangle
                g.geometry = g.geometry.convex
    return geometry


def _adjacent(model: pin.Model, joint_a: int, joint_b: int) -> bool:
    return model.parents[joint_a] == joint_b or model.parents[joint_b] == joint_a


def collision_pairs(robot: SpaceRobot, geometry: pin.GeometryModel) -> list[tuple[int, int]]:
    """The geometry pairs (indices into ``geometry.geometryObjects``) that must not touch (module docstring)."""
    model = robot.model
    arm, appendage = set(robot.arm_joint_ids), set(robot.appendage_joint_ids)
    joints = [g.parentJoint for g in geometry.geometryObjects]
    pairs = []
    for a in range(len(joints)):
        for b in range(a + 1, len(joints)):
            ja, jb = joints[a], joints[b]
            if ja == jb:
                continue
            base_arm = BASE_JOINT_ID in (ja, jb) and (ja in arm or jb in arm)
            arm_arm = ja in arm and jb in arm and not _adjacent(model, ja, jb)
            arm_appendage = (ja in arm and jb in appendage) or (ja in appendage and jb in arm)
            if base_arm or arm_arm or arm_appendage:
                pairs.append((a, b))
    return pairs


@dataclass(frozen=True, eq=False)
class CollisionModel:
    """A robot's collision geometry, the pairs that must not touch, and their distances at rest.

    Attributes:
        robot: the robot whose model places the geometry.
        geometry: Pinocchio's geometry model, its collision pairs the ones of :func:`collision_pairs`.
        links: per pair, the two URDF links its geometries belong to (base or arm side first).
        geometry_names: per pair, the two geometry objects' names.
        rest_distance_m: per pair, the signed distance at rest d₀ [m] (read-only).
        contact_at_rest: per pair, whether d₀ < :data:`CONTACT_TOLERANCE_M` (read-only).
    """

    robot: SpaceRobot
    geometry: pin.GeometryModel
    links: tuple[tuple[str, str], ...]
    geometry_names: tuple[tuple[str, str], ...]
    rest_distance_m: np.ndarray
    contact_at_rest: np.ndarray

    @property
    def n_pairs(self) -> int:
        return len(self.links)

    @property
    def offsets_m(self) -> np.ndarray:
        """What a pair's distance is measured from [m]: d₀ for a pair in contact at rest, else 0."""
        return np.where(self.contact_at_rest, self.rest_distance_m, 0.0)

    def new_data(self) -> tuple[pin.Data, pin.GeometryData]:
        """Pinocchio data and geometry data of this model's own (never the robot's ``data``)."""
        return self.robot.model.createData(), pin.GeometryData(self.geometry)

    def distances(self, q: np.ndarray, data: tuple[pin.Data, pin.GeometryData] | None = None) -> np.ndarray:
        """The signed distance d(q) of every pair [m] (``pin.computeDistances``)."""
        return _distances(self.robot.model, self.geometry, self.new_data() if data is None else data, q)

    def clearances(self, distances_m: np.ndarray) -> np.ndarray:
        """Clearance of every pair from its distances (last axis): d, or d − d₀ for a pair in contact at rest."""
        return np.asarray(distances_m) - self.offsets_m

    def colliding(self, clearances_m: np.ndarray) -> np.ndarray:
        """Whether each pair collides (last axis): clearance ≤ 0, or < −tolerance for a pair in contact at rest."""
        clearances_m = np.asarray(clearances_m)
        return np.where(self.contact_at_rest, clearances_m < -CONTACT_TOLERANCE_M, clearances_m <= 0.0)


def _distances(
    model: pin.Model, geometry: pin.GeometryModel, data: tuple[pin.Data, pin.GeometryData], q: np.ndarray
) -> np.ndarray:
    model_data, geometry_data = data
    pin.computeDistances(model, model_data, geometry, geometry_data, np.asarray(q, dtype=float))
    return np.array([result.min_distance for result in geometry_data.distanceResults])


def _read_only(values: np.ndarray) -> np.ndarray:
    out = np.array(values)
    out.setflags(write=False)
    return out


def collision_model(
    robot: SpaceRobot, q_rest: np.ndarray | None = None, *, convex_hulls: bool = True
) -> CollisionModel:
    """The collision model of ``robot``; distances at rest taken at ``q_rest`` (default: the initial pose).

    ``convex_hulls``: see :func:`geometry_model`.

    Raises:
        URDFError: no collision geometry, or no pair to check (the robot has no arm link with geometry).
    """
    geometry = geometry_model(robot, convex_hulls=convex_hulls)
    pairs = collision_pairs(robot, geometry)
    if not pairs:
        raise URDFError(f"{robot!r}: no pair of bodies to check; do its arm links carry <collision> geometry?")
    model, objects = robot.model, geometry.geometryObjects
    arm_side = set(robot.arm_joint_ids) | {BASE_JOINT_ID}
    links, names = [], []
    for a, b in pairs:
        # the base or the arm first: (base, link1), (link1, link3), (link3, appendage_tip)
        if objects[a].parentJoint not in arm_side and objects[b].parentJoint in arm_side:
            a, b = b, a
        geometry.addCollisionPair(pin.CollisionPair(a, b))
        links.append((model.frames[objects[a].parentFrame].name, model.frames[objects[b].parentFrame].name))
        names.append((objects[a].name, objects[b].name))
    q_rest = robot.initial_configuration() if q_rest is None else np.asarray(q_rest, dtype=float)
    robot.check_state(q_rest)
    rest = _distances(model, geometry, (model.createData(), pin.GeometryData(geometry)), q_rest)
    return CollisionModel(
        robot=robot,
        geometry=geometry,
        links=tuple(links),
        geometry_names=tuple(names),
        rest_distance_m=_read_only(rest),
        contact_at_rest=_read_only(rest < CONTACT_TOLERANCE_M),
    )


def pair_index(collision: CollisionModel, link_a: str, link_b: str) -> list[int]:
    """The pairs between two links (either order); raises :class:`ParameterError` listing the links if none."""
    found = [k for k, pair in enumerate(collision.links) if set(pair) == {link_a, link_b}]
    if not found:
        known = sorted({name for pair in collision.links for name in pair})
        raise ParameterError(f"no checked pair between {link_a!r} and {link_b!r}; links in pairs: {', '.join(known)}")
    return found


__all__ = [
    "BASE_JOINT_ID",
    "CONTACT_TOLERANCE_M",
    "CollisionModel",
    "collision_model",
    "collision_pairs",
    "geometry_model",
    "pair_index",
]
