"""The committed URDF is exactly what the generator writes from spacebot.model.params, is valid, and collides
as it is drawn."""

from __future__ import annotations

import numpy as np
import yourdfpy

from spacebot.model.params import PAPER_ROBOT
from spacebot.model.urdf import build_urdf
from tests.conftest import ROOT, load_script


def test_committed_files_match_generator() -> None:
    make_urdf = load_script("make_urdf")
    for path, text in make_urdf.generated_files().items():
        assert path.exists(), f"{path.name} missing: run python scripts/make_urdf.py"
        assert path.read_text() == text, f"{path.name} is stale: run python scripts/make_urdf.py"
    assert make_urdf.main(["--check"]) == 0


def test_yourdfpy_validates_and_every_link_has_visuals() -> None:
    urdf = yourdfpy.URDF.load(str(ROOT / "urdf" / "paper_robot.urdf"), load_meshes=False)
    assert urdf.validate()
    for link in urdf.robot.links:
        assert link.visuals, f"link {link.name} has no visual geometry"
        for visual in link.visuals:
            assert visual.material is not None and visual.material.color is not None


def test_masses_and_lengths_are_table_one() -> None:
    urdf = yourdfpy.URDF.load(str(ROOT / "urdf" / "paper_robot.urdf"), load_meshes=False)
    mass = {link.name: link.inertial.mass for link in urdf.robot.links if link.inertial is not None}
    assert mass["base"] == 8.170
    assert (mass["link1"], mass["link2"], mass["link3"]) == (0.555, 0.621, 0.267)
    app = PAPER_ROBOT.appendage
    assert np.isclose(mass["appendage_link"], app.tip_mass_kg + app.beam_mass_kg)
    joints = {j.name: j for j in urdf.robot.joints}
    assert np.isclose(joints["arm_joint2"].origin[0, 3], 0.120)
    assert np.isclose(joints["arm_joint3"].origin[0, 3], 0.120)
    assert np.isclose(joints["end_point_joint"].origin[0, 3], 0.067)
    for name in ("arm_joint1", "arm_joint2", "arm_joint3", "appendage_joint"):
        assert np.allclose(joints[name].axis, [0, 0, 1])


def _box_elements(elements: list) -> dict[str, tuple[tuple[float, ...], tuple[float, ...]]]:
    """name → (box size, origin translation) of a link's visuals or collisions that are boxes."""
    return {
        e.name: (tuple(e.geometry.box.size), tuple(np.asarray(e.origin)[:3, 3]))
        for e in elements
        if e.geometry.box is not None
    }


def test_collision_boxes_are_the_visual_boxes_of_every_body() -> None:
    """The base, each arm link's body, the appendage strip and the tip cube collide as they are drawn."""
    urdf = yourdfpy.URDF.load(str(ROOT / "urdf" / "paper_robot.urdf"), load_meshes=False)
    links = {link.name: link for link in urdf.robot.links}
    colliding = {name for name, link in links.items() if link.collisions}
    assert colliding == {"base", "link1", "link2", "link3", "appendage_link", "appendage_tip"}
    for name in colliding:
        collisions = _box_elements(links[name].collisions)
        assert len(collisions) == len(links[name].collisions), f"{name}: a collision that is not a box"
        visuals = _box_elements(links[name].visuals)
        assert collisions == {k: visuals[k] for k in collisions}, name
    base = PAPER_ROBOT.base
    assert _box_elements(links["base"].collisions)["base_body"][0] == (base.size_x_m, base.size_y_m, base.size_z_m)
    # an arm link's box runs from its joint to the next: length l_i, centred at l_i / 2
    for i, link in enumerate(PAPER_ROBOT.arm.links, start=1):
        (size, origin), *_ = _box_elements(links[f"link{i}"].collisions).values()
        assert np.isclose(size[0], link.length_m) and np.isclose(origin[0], link.length_m / 2)


def test_chain_robot_segments_all_collide() -> None:
    robot = build_urdf(PAPER_ROBOT, 3).robot
    colliding = sorted(link.name for link in robot.links if link.collisions)
    assert colliding == sorted(
        ["base", "link1", "link2", "link3", "appendage_link1", "appendage_link2", "appendage_link3", "appendage_tip"]
    )
