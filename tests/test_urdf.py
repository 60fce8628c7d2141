"""The committed URDF is exactly what the generator writes from spacebot.model.params, and is valid."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yourdfpy

from spacebot.model.params import PAPER_ROBOT
from tests.conftest import load_script

ROOT = Path(__file__).resolve().parent.parent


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
