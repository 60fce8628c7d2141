"""scripts/robustness.py runs through: every case, both robots, both null spaces, its table, JSON and plot."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from tests.conftest import load_script


def test_cases_vary_one_parameter_at_a_time() -> None:
    cases = load_script("robustness").cases(0.2)
    assert cases[0] == ("none", 0.0) and len(cases) == 7
    assert {p for p, _ in cases[1:]} == {"stiffness", "appendage_mass", "base_inertia"}
    assert sorted(e for _, e in cases[1:]) == pytest.approx([-0.2] * 3 + [0.2] * 3)


@pytest.mark.slow
def test_runs_through(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    script = load_script("robustness")
    out = tmp_path / "rob"
    assert script.main(["--robots", "paper", "orbit-panda", "--duration", "0.6", "--out", str(out)]) == 0
    doc = json.loads((out / "robustness.json").read_text())
    assert len(doc) == 28 and {row["robot"] for row in doc} == {"paper", "orbit-panda"}
    assert {row["null_space"] for row in doc} == {"paper", "authority"}
    assert all(math.isfinite(row["ratio"]) and row["rigid_tip_rms_m"] > 0.0 for row in doc)
    # the wrong model changes the controller's trial, never the plant of the rigid baseline's nominal case
    nominal = {(row["robot"], row["null_space"]): row for row in doc if row["case"] == "nominal"}
    wrong = [row for row in doc if row["case"] != "nominal"]
    key = ("robot", "null_space")
    assert all(
        row["simultaneous_tip_rms_m"] != nominal[tuple(row[k] for k in key)]["simultaneous_tip_rms_m"] for row in wrong
    )
    # (i) is run once per case: both null spaces read the same rigid baseline
    rigid = {(row["robot"], row["case"]): set() for row in doc}
    for row in doc:
        rigid[row["robot"], row["case"]].add(row["rigid_tip_rms_m"])
    assert all(len(values) == 1 for values in rigid.values())
    assert (out / "robustness.png").stat().st_size > 0
    assert "stiffness +20%" in capsys.readouterr().out


def test_case_reads_gamma_and_goal_after_t_f() -> None:
    """A case past t_f reports the smallest γ after t_f (a share of eq. 16's coupling, in (0, 1)) and the largest
    distance from the goal after t_f, at least the final one; a trial ending before t_f leaves both NaN."""
    from spacebot.analysis.metrics import trial_metrics
    from spacebot.model.registry import get_robot
    from spacebot.sim.config import with_overrides
    from spacebot.sim.run import run_trial
    from spacebot.sim.setup import default_config

    script = load_script("robustness")
    robot = get_robot("paper")
    base = with_overrides(default_config("paper"), {"duration_s": 3.4})
    (case,) = script.run_case("paper", "stiffness", -0.2, base, robot, ["authority"])
    assert 0.0 < case.simultaneous_min_gamma < 1.0
    final = trial_metrics(run_trial(with_overrides(base, {"model_error.stiffness": -0.2}), robot=robot))
    assert case.simultaneous_goal_error_m == final.goal_max_distance_after_m >= final.final_goal_error_m
    (short,) = script.run_case("paper", "none", 0.0, with_overrides(base, {"duration_s": 0.5}), robot, ["paper"])
    assert math.isnan(short.simultaneous_min_gamma) and math.isnan(short.simultaneous_goal_error_m)


@pytest.mark.slow
def test_position_gain_runs_each_case_per_gain(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``--position-gain 0 2``: every case once per gain, both laws with that gain, and a clearance per row."""
    script = load_script("robustness")
    out = tmp_path / "rob"
    argv = ["--robots", "paper", "--null-spaces", "authority", "--position-gain", "0", "2", "--duration", "0.4"]
    assert script.main([*argv, "--out", str(out)]) == 0
    doc = json.loads((out / "robustness.json").read_text())
    assert len(doc) == 14 and sorted({row["position_gain_per_s"] for row in doc}) == [0.0, 2.0]
    assert all(
        math.isfinite(row["simultaneous_min_clearance_m"]) and not row["simultaneous_penetrating"] for row in doc
    )
    by_gain = {g: {row["case"]: row for row in doc if row["position_gain_per_s"] == g} for g in (0.0, 2.0)}
    # the gain reaches (i) as well: its trial differs from the open-loop one under a wrong model
    assert by_gain[2.0]["base_inertia -20%"]["rigid_tip_rms_m"] != by_gain[0.0]["base_inertia -20%"]["rigid_tip_rms_m"]
    text = capsys.readouterr().out
    assert "K_p [1/s]" in text and "(ii) min clearance [mm]" in text


def test_position_feedback_brings_the_end_point_to_the_goal_under_a_wrong_model() -> None:
    """Eq. (18) resolves ẋ_e^d through the wrong model's Jacobian: open loop the end point ends off the goal; with
    K_p (x_e^d − x̂_e), x̂_e from the motion capture and the encoders, the error decays as exp(−K_p t)."""
    from spacebot.model.registry import get_robot
    from spacebot.sim.config import with_overrides
    from spacebot.sim.setup import default_config

    script = load_script("robustness")
    robot = get_robot("paper")
    base = with_overrides(default_config("paper"), {"duration_s": 5.0})  # t_f = 3 s
    (open_loop,) = script.run_case("paper", "base_inertia", -0.2, base, robot, ["authority"], 0.0)
    (closed,) = script.run_case("paper", "base_inertia", -0.2, base, robot, ["authority"], 2.0)
    assert open_loop.position_gain_per_s == 0.0 and closed.position_gain_per_s == 2.0
    assert closed.simultaneous_goal_error_m < 0.5 * open_loop.simultaneous_goal_error_m
    assert closed.rigid_goal_error_m < 0.5 * open_loop.rigid_goal_error_m


def test_targets_judge_every_case_of_a_group() -> None:
    """Each group (robot, null space, K_p) is judged on its worst case; a NaN (diverged) case fails what it reads."""
    script = load_script("robustness")
    Case = script.Case

    def case(error: float, tip: float, goal_m: float, gamma: float, gain: float = 0.0) -> object:
        return Case(
            "paper", "authority", "stiffness", error, 2e-3, tip, goal_m, gamma, gain, rigid_goal_error_m=2 * goal_m
        )

    results = [
        case(0.0, 1e-4, 3e-4, 0.02),
        case(-0.2, 5e-4, 4e-3, 0.006),
        case(0.0, 1e-4, 2e-4, 0.02, gain=3.0),
        case(-0.2, math.nan, math.nan, math.nan, gain=3.0),
    ]
    judged = {g: {t.name: t for t in ts} for g, ts in script.targets(results).items()}
    open_loop = judged["paper, authority"]
    assert open_loop["tip_ratio_in_every_case"].holds and open_loop["tip_ratio_in_every_case"].value == 0.25
    assert (
        open_loop["gamma_after_t_f_above_floor"].holds
        and "stiffness -20%" in open_loop["gamma_after_t_f_above_floor"].figure
    )
    assert (
        not open_loop["goal_within_1_mm_after_t_f"].holds
        and "4 mm (stiffness -20%) ≤ 1 mm; (i) worst 8 mm" in open_loop["goal_within_1_mm_after_t_f"].figure
    )
    diverged = judged["paper, authority, K_p = 3/s"]
    assert not any(diverged[n].holds for n in ("tip_ratio_in_every_case", "gamma_after_t_f_above_floor"))
    assert diverged["no_penetration"].holds
