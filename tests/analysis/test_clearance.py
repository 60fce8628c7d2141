"""Collision distances against hand-placed configurations, the pairs that must not touch, the at-rest rule,
the servicers' meshes, and the clearance over a logged trial."""

from __future__ import annotations

import math
from dataclasses import replace

import coal
import numpy as np
import pytest
from lxml import etree

import spacebot
from spacebot.analysis.clearance import clearance_along, clearance_history, trial_clearance
from spacebot.errors import ParameterError
from spacebot.model.collision import (
    CONTACT_TOLERANCE_M,
    CollisionModel,
    collision_model,
    geometry_model,
    pair_index,
)
from spacebot.model.params import PAPER_ROBOT
from spacebot.model.robot import SpaceRobot
from spacebot.model.urdf import companion, urdf_text

ARM, BASE = PAPER_ROBOT.arm, PAPER_ROBOT.base
HALF_WIDTH = 0.3 * ARM.links[0].width_m  # link 1's box is 0.6 w wide
STANDOFF = -BASE.size_y_m / 2 - ARM.mount_xy_m[1]  # joint 1's axis below the base's -y face: 50 mm
CORNER_X = BASE.size_x_m / 2 - ARM.mount_xy_m[0]  # the base's +x/-y corner, beside joint 1: 50 mm
BRACKET_GAP = BASE.size_z_m / 2 - ARM.mount_bracket_thickness_m - HALF_WIDTH  # links above the bracket: 68 mm


@pytest.fixture(scope="module")
def paper() -> spacebot.SpaceRobot:
    return spacebot.load_robot()


def _link1_at(robot: SpaceRobot, angle_rad: float) -> np.ndarray:
    q = robot.initial_configuration()
    q[robot.arm_q[0]] = angle_rad
    return q


def _geometry_pair(collision: CollisionModel, first: str, second: str) -> int:
    (k,) = [i for i, names in enumerate(collision.geometry_names) if names == (first, second)]
    return k


def test_link1_against_the_base_at_hand_placed_angles(paper: SpaceRobot) -> None:
    """φ1 = 180° + α lays link 1 along the base's -y face (joint 1's zero is along -x): the box's upper face
    is the standoff minus its half-width below the face; tilting it up (α > 0) brings the base's corner to
    the face, until it cuts in: d = standoff cos α − corner_x sin α − w/2, signed. The shoulder's bracket
    lies under the links' plane: link 1 passes over it at the same height whatever its angle."""
    collision = collision_model(paper)
    assert len(pair_index(collision, "base", "link1")) == 2  # the base's box and the shoulder's bracket
    k = _geometry_pair(collision, "base_0", "link1_0")  # the base box, its first <collision>
    bracket = _geometry_pair(collision, "base_1", "link1_0")  # the bracket
    assert collision.rest_distance_m[k] == pytest.approx(STANDOFF, abs=1e-9)  # φ1 = 90°: the box's end face
    # tilted down: the box's corner at the joint end is the closest point
    alpha = math.radians(-10.0)
    gap = collision.distances(_link1_at(paper, math.pi + alpha))[k]
    assert gap == pytest.approx(STANDOFF - HALF_WIDTH * math.cos(alpha), abs=1e-9)
    signs = set()
    for degrees in (5.0, 20.0, 30.0, 45.0, 60.0):
        alpha = math.radians(degrees)
        expected = STANDOFF * math.cos(alpha) - CORNER_X * math.sin(alpha) - HALF_WIDTH
        d = collision.distances(_link1_at(paper, math.pi + alpha))
        assert d[k] == pytest.approx(expected, abs=1e-9), degrees
        assert d[bracket] == pytest.approx(BRACKET_GAP, abs=1e-9), degrees
        clearance = collision.clearances(d)
        assert collision.colliding(clearance)[k] == (expected <= 0)
        signs.add(expected > 0)
    assert signs == {True, False}  # the sweep crosses from clear to cutting into the base
    assert collision.rest_distance_m[bracket] == pytest.approx(BRACKET_GAP, abs=1e-9)


def test_pairs_are_the_ones_that_must_not_touch(paper: SpaceRobot) -> None:
    """Base–every arm link (link 1 included), link 1–link 3, every arm link–the appendage; no adjacent pair."""
    pairs = {frozenset(p) for p in collision_model(paper).links}
    arm = ("link1", "link2", "link3")
    expected = {frozenset(("base", a)) for a in arm} | {frozenset(("link1", "link3"))}
    expected |= {frozenset((a, b)) for a in arm for b in ("appendage_link", "appendage_tip")}
    assert pairs == expected
    for adjacent in (("link1", "link2"), ("link2", "link3"), ("base", "appendage_link"), ("base", "appendage_tip")):
        assert frozenset(adjacent) not in pairs
    with pytest.raises(ParameterError, match="links in pairs"):
        pair_index(collision_model(paper), "link1", "link2")


def test_a_pair_in_contact_at_rest_is_judged_against_its_rest_distance() -> None:
    """A shoulder moved 10 mm into the base: link 1's box overlaps it by 10 mm at rest (clearance 0, not a
    collision); turned along the face it cuts 22 mm deep, 12 mm deeper than at rest: a collision."""
    inside = 0.01
    mount = (ARM.mount_xy_m[0], -BASE.size_y_m / 2 + inside)
    params = replace(PAPER_ROBOT, arm=replace(ARM, mount_xy_m=mount))
    robot = SpaceRobot.from_description(urdf_text(params), companion(params))
    collision = collision_model(robot)
    (k,) = pair_index(collision, "base", "link1")
    assert collision.contact_at_rest[k] and collision.rest_distance_m[k] == pytest.approx(-inside, abs=1e-9)
    assert collision.contact_at_rest.sum() == 1
    rest = collision.clearances(collision.distances(robot.initial_configuration()))
    assert abs(rest[k]) < 1e-12 and not collision.colliding(rest).any()
    along = collision.distances(_link1_at(robot, math.pi))
    assert along[k] == pytest.approx(-(HALF_WIDTH + inside), abs=1e-9)  # the box's upper face 22 mm inside
    along = collision.clearances(along)
    assert along[k] == pytest.approx(-HALF_WIDTH, abs=1e-9)  # 12 mm deeper than at rest
    assert collision.colliding(along)[k]
    # a little deeper than at rest, but within the tolerance, is not a collision
    assert not collision.colliding(np.full(collision.n_pairs, -0.5 * CONTACT_TOLERANCE_M))[k]


@pytest.mark.parametrize(
    ("name", "mount", "first"),
    [("orbit-panda", "panda_link0", "panda_link1"), ("orbit-ur5", "base_link", "shoulder_link")],
)
def test_servicers_load_their_collision_meshes(name: str, mount: str, first: str) -> None:
    """Every <mesh> collision of the arm is loaded (example-robot-data's files), the bus and panels are boxes,
    the initial pose touches nothing, and the hulls never read farther than the meshes."""
    robot = spacebot.get_robot(name)
    meshes = geometry_model(robot, convex_hulls=False)
    root = etree.fromstring(robot.urdf_text.encode())
    n_mesh = sum(1 for c in root.iter("collision") for _ in c.iter("mesh"))
    loaded = [g for g in meshes.geometryObjects if isinstance(g.geometry, coal.BVHModelBase)]
    assert n_mesh >= 6 and len(loaded) == n_mesh and all(g.geometry.num_tris > 10 for g in loaded)
    boxes = {g.name for g in meshes.geometryObjects if isinstance(g.geometry, coal.Box)}
    assert {"bus_0", "panel_left_seg1_0", "panel_right_tip_0"} <= boxes
    hulls, mesh_model = collision_model(robot), collision_model(robot, convex_hulls=False)
    assert hulls.links == mesh_model.links
    assert np.all(hulls.rest_distance_m > 0.5e-3) and not hulls.contact_at_rest.any()
    assert np.all(hulls.rest_distance_m <= mesh_model.rest_distance_m + 2e-6)
    # the first arm link is checked against the whole base body: the bus and the arm's mount link
    assert ("bus", first) in hulls.links and (mount, first) in hulls.links


def test_adjacent_arm_bodies_are_never_paired() -> None:
    robot = spacebot.get_robot("orbit-panda")
    collision = collision_model(robot)
    model, objects = robot.model, collision.geometry.geometryObjects
    joints = [(objects[p.first].parentJoint, objects[p.second].parentJoint) for p in collision.geometry.collisionPairs]
    for ja, jb in joints:
        assert ja != jb
        if ja in robot.arm_joint_ids and jb in robot.arm_joint_ids:
            assert model.parents[ja] != jb and model.parents[jb] != ja
    arm = robot.arm_joint_ids
    assert {(ja, jb) for ja, jb in joints if ja in arm and jb in arm} == {
        (a, b) for i, a in enumerate(arm) for b in arm[i + 2 :]
    }


def test_trial_clearance_is_the_smallest_sampled_distance(paper: SpaceRobot) -> None:
    config = spacebot.with_overrides(spacebot.TrialConfig(), {"duration_s": 4.0})
    trial = spacebot.run_trial(config, robot=paper)
    collision = collision_model(paper)
    every_step = clearance_history(trial, paper, every=1, collision=collision)
    sampled = clearance_history(trial, paper, collision=collision)
    assert set(trial.t[::10]) <= set(sampled.t_s) and sampled.t_s[-1] == trial.t[-1]
    assert sampled.sample_period_s == pytest.approx(0.02)
    fine, coarse = every_step.summary(), sampled.summary()
    assert fine.min_clearance_m <= coarse.min_clearance_m <= fine.min_clearance_m + sampled.max_step_m
    # the reported pair and time give back the reported distance
    k = pair_index(collision, *coarse.pair)
    at = collision.distances(trial.q[np.flatnonzero(trial.t == coarse.t_s)[0]])
    assert min(collision.clearances(at)[k]) == pytest.approx(coarse.min_clearance_m, abs=1e-12)
    # no pair of the paper's robot touches at rest: penetration is a negative distance
    assert coarse.penetrating == (coarse.min_clearance_m <= 0) and coarse == trial_clearance(trial, paper)


def test_clearance_refuses_a_log_of_another_robot(paper: SpaceRobot) -> None:
    panda = spacebot.get_robot("orbit-panda")
    with pytest.raises(ParameterError, match="nq"):
        clearance_along(collision_model(paper), panda.initial_configuration()[None, :])
    with pytest.raises(ParameterError, match="another robot"):
        config = spacebot.with_overrides(spacebot.TrialConfig(), {"duration_s": 0.1})
        clearance_history(spacebot.run_trial(config, robot=paper), panda, collision=collision_model(paper))


@pytest.mark.parametrize("sensors", ["ideal", "lab"])
@pytest.mark.parametrize("appendage", ["virtual-joint", "beam"])
def test_the_paper_experiment_is_collision_free(paper: SpaceRobot, sensors: str, appendage: str) -> None:
    """(i) and (ii) of the paper's experiment, on either plant and either sensor set: no pair of bodies
    touches. The 5 cm shoulder standoff keeps the base's corner out of link 1's sweep, by more than the
    largest change of the clearance between two samples (so no overlap passes between them)."""
    from spacebot.sim.setup import plant_robot

    for kind in ("rigid", "simultaneous"):
        config = spacebot.with_overrides(
            spacebot.TrialConfig(),
            {"controller.kind": kind, "sensors.preset": sensors, "plant.appendage": appendage},
        )
        robot = plant_robot(config, paper)
        history = clearance_history(spacebot.run_trial(config, robot=paper), robot)
        summary = history.summary()
        assert not summary.penetrating, (kind, summary)
        assert summary.min_clearance_m > history.max_step_m > 0.0, (kind, summary)
