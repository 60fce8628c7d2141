"""``spacebot bench`` runs through and writes its figures; the chain robots of its scaling are sound.

No timing is asserted: the benchmark prints figures, the tests check that it produces them.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import spacebot
from spacebot.apps.bench import PHASES, BenchOptions, chain_robot, chain_stiffness_factor
from spacebot.apps.cli import main
from spacebot.dynamics import coupled_dynamics
from spacebot.model.params import PAPER_ROBOT
from tests.conftest import load_script, require_compiled


def _check_document(doc: dict) -> None:
    assert set(doc["us_per_step"]) == {"compiled", "compiled_1", "python", "cpp"}
    assert doc["us_per_step"]["cpp"] is None and doc["cpp_error"] is None  # --no-cpp
    for engine in ("compiled", "compiled_1", "python"):
        assert doc["us_per_step"][engine] > 0
    assert {"compiled", "python"} <= set(doc["realtime_factor"])
    assert doc["cores"] == os.cpu_count()
    assert set(doc["phases_us_per_step"]) == {"compiled", "python"}
    for phases in doc["phases_us_per_step"].values():
        assert set(phases) == set(PHASES)
    assert [(row["n_app"], row["nv"]) for row in doc["scaling"]] == [(1, 10), (1, 10), (2, 11), (4, 13)]
    assert {"compiled/cpp", "python/cpp", "python/compiled"} <= set(doc["ratios"])


def test_bench_quick_writes_the_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    require_compiled()
    out = tmp_path / "bench.json"
    assert main(["bench", "--quick", "--no-cpp", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "µs per control step" in printed and "virtual joints" in printed
    _check_document(json.loads(out.read_text()))


def test_bench_script(tmp_path: Path) -> None:
    require_compiled()
    module = load_script("bench")
    out = tmp_path / "b.json"
    assert module.main(["--quick", "--no-cpp", "--json", str(out)]) == 0
    _check_document(json.loads(out.read_text()))


def test_bench_help(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["bench", "--help"])
    out = capsys.readouterr().out
    assert info.value.code == 0 and "--json" in out
    defaults = BenchOptions()  # the help states the defaults the benchmark runs with
    assert f"(default: {defaults.repeats})" in out and f"(default: {defaults.duration_s:g} s)" in out


@pytest.mark.parametrize("n_joints", [1, 2, 4])
def test_chain_has_the_static_tip_stiffness_and_mass(n_joints: int, tmp_path: Path) -> None:
    """The tip compliance Σ J_i² / k_i of the chain is l_f² / K_f, the single virtual joint's."""
    robot = chain_robot(n_joints, tmp_path)
    paper = spacebot.load_robot()
    assert robot.n_app == n_joints and robot.model.nv == paper.model.nv - 1 + n_joints
    assert robot.total_mass_kg == pytest.approx(paper.total_mass_kg, rel=1e-12)
    np.testing.assert_allclose(
        robot.stiffness, PAPER_ROBOT.appendage.stiffness_nm_per_rad * chain_stiffness_factor(n_joints)
    )
    q = robot.initial_configuration()
    tip = robot.model.getFrameId("appendage_tip")
    J = pin.computeFrameJacobian(robot.model, robot.data, q, tip, pin.LOCAL_WORLD_ALIGNED)
    lateral = J[1, robot.app_v]  # the appendage points along +x: a tip force along y bends it
    compliance = float(np.sum(lateral**2 / robot.stiffness))
    lf, k_f = PAPER_ROBOT.appendage.length_m, PAPER_ROBOT.appendage.stiffness_nm_per_rad
    assert compliance == pytest.approx(lf**2 / k_f, rel=1e-12)


def test_one_joint_chain_is_the_paper_robot(tmp_path: Path, rng: np.random.Generator) -> None:
    robot, paper = chain_robot(1, tmp_path), spacebot.load_robot()
    for _ in range(3):
        phi = rng.uniform(-0.5, 0.5, 4)
        q, qp = robot.initial_configuration(), paper.initial_configuration()
        q[robot.arm_q], qp[paper.arm_q] = phi[:3], phi[:3]
        q[robot.app_q], qp[paper.app_q] = phi[3], phi[3]
        a = coupled_dynamics(robot, q, np.zeros(robot.model.nv))
        b = coupled_dynamics(paper, qp, np.zeros(paper.model.nv))
        np.testing.assert_allclose(a.H_hat, b.H_hat, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(a.J_g, b.J_g, rtol=1e-12, atol=1e-15)
