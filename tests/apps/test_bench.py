"""``spacebot bench`` runs through and writes its figures; the chain robots of its scaling are sound.

No timing is asserted: the benchmark prints figures, the tests check that it produces them.
"""

from __future__ import annotations

import json
import math
import os
import statistics
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import spacebot
from spacebot.apps.bench import PHASES, BenchOptions, chain_robot, chain_stiffness_factor
from spacebot.apps.cli import main
from spacebot.apps.cli.bench import format_targets, judge
from spacebot.dynamics import coupled_dynamics
from spacebot.model.params import PAPER_ROBOT
from tests.conftest import load_script, require_compiled


def _check_document(doc: dict, printed: str | None = None) -> None:
    """The figures are there, finite and positive, and consistent with each other and with the printed table."""
    us, runs = doc["us_per_step"], doc["us_per_step_all"]
    assert us["cpp"] is None and doc["cpp_error"] is None and "cpp" not in runs  # --no-cpp
    assert doc["repeats"] == 1 and doc["cores"] == os.cpu_count()
    for engine in ("compiled", "compiled_1", "compiled_run_trial", "python"):
        assert math.isfinite(us[engine]) and us[engine] > 0, engine
        assert len(runs[engine]) == doc["repeats"] and us[engine] == pytest.approx(statistics.median(runs[engine]))
    dt_us = doc["trial"]["control_period_s"] * 1e6
    assert doc["trial"]["n_steps"] == round(doc["trial"]["duration_s"] / doc["trial"]["control_period_s"])
    for engine in ("compiled", "python", "compiled_run_trial"):  # real time × = the control period over the µs per step
        assert doc["realtime_factor"][engine] == pytest.approx(dt_us / us[engine])
    assert doc["realtime_factor"]["cpp"] is None
    ratios = doc["ratios"]
    assert ratios["compiled/cpp"] is None and ratios["python/cpp"] is None and ratios["compiled_run_trial/cpp"] is None
    for ratio, engine in (("python/compiled", "python"), ("compiled_run_trial/compiled", "compiled_run_trial")):
        per_round = [p / c for p, c in zip(runs[engine], runs["compiled"], strict=True)]
        assert ratios[ratio] == pytest.approx(statistics.median(per_round)), ratio
    assert list(doc["run_trial_ms"]) == ["setup", "loop", "trial"] and min(doc["run_trial_ms"].values()) > 0
    assert set(doc["phases_us_per_step"]) == {"compiled", "python"}
    for engine, phases in doc["phases_us_per_step"].items():
        assert list(phases) == list(PHASES), engine
        assert all(math.isfinite(v) and v > 0 for v in phases.values()), (engine, phases)
    assert [(row["n_app"], row["nv"]) for row in doc["scaling"]] == [(1, 10), (1, 10), (2, 11), (4, 13)]
    for row in doc["scaling"]:
        assert row["compiled"] > 0 and row["python"] > 0, row
    assert doc["machine"]["pinocchio_headers"].count(".") == 2
    judged = {row["target"].split(": ")[1]: row for row in doc["targets"]}
    assert judged["realtime >= 150"]["value"] == pytest.approx(doc["realtime_factor"]["compiled"])
    assert judged["realtime >= 150"]["met"] == (doc["realtime_factor"]["compiled"] >= 150)
    assert judged["python/cpp <= 40"]["met"] is None and judged["compiled/cpp <= 1.2"]["met"] is None
    if printed is not None:  # the table prints these very figures
        rows = {line.split(" | ")[0].strip("| "): line for line in printed.splitlines() if line.startswith("| ")}
        assert f"| {us['compiled']:.1f} |" in rows["compiled engine from Python, 100 steps per call"]
        assert f"| {us['python']:.1f} |" in rows["Python engine (the reference)"]
        assert f"| {dt_us / us['python']:.0f} |" in rows["Python engine (the reference)"]
        assert "[?] Python reference vs the standalone C++ loop: python/cpp <= 40" in printed
        assert f"| {us['compiled_run_trial']:.1f} |" in rows["run_trial(engine='compiled') end to end"]
        speed = 100 / ratios["compiled_run_trial/compiled"]
        assert f"end to end runs at {speed:.0f} % of the loop's speed" in printed
        for row in doc["scaling"]:
            assert f"| {row['python'] / row['compiled']:.1f} |" in rows[row["robot"]]


def test_bench_quick_writes_the_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    require_compiled()
    out = tmp_path / "bench.json"
    assert main(["bench", "--quick", "--no-cpp", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "µs per control step" in printed and "virtual joints" in printed
    _check_document(json.loads(out.read_text()), printed)


def test_bench_script(tmp_path: Path) -> None:
    require_compiled()
    module = load_script("bench")
    out = tmp_path / "b.json"
    assert module.main(["--quick", "--no-cpp", "--json", str(out)]) == 0
    _check_document(json.loads(out.read_text()))


def test_targets_are_judged_at_their_bounds() -> None:
    """cli.bench.judge: a ratio at its bound meets it, just above does not; a figure not measured is None."""
    doc = {"ratios": {"compiled/cpp": 1.2, "python/cpp": 40.01}, "realtime_factor": {"compiled": 149.9}}
    met = {row["target"].split(": ")[1]: row["met"] for row in judge(doc)}
    assert met == {"compiled/cpp <= 1.2": True, "realtime >= 150": False, "python/cpp <= 40": False}
    doc["ratios"] = {"compiled/cpp": None, "python/cpp": None}
    assert [row["met"] for row in judge(doc)] == [None, False, None]
    assert "[?]" in format_targets(judge(doc)) and "[ ]" in format_targets(judge(doc))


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
