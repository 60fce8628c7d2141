"""The acceptance bars of ``tests/acceptance/targets.py``: judged at their bounds on made-up metrics, then on the
experiments they are set for (the idealised experiment, the baselines on the default experiment).

The default experiment's own verdict (two sensor seeds, every claim and target) is ``tests/acceptance/test_default_experiment.py``.
"""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from spacebot.analysis.claims import format_claim, rest_trial_config
from spacebot.analysis.metrics import TrialMetrics, trial_metrics
from spacebot.model.registry import get_robot
from spacebot.sim.config import IDEAL_OVERRIDES, TrialConfig, robot_config, with_overrides
from spacebot.sim.run import run_trial
from spacebot.sim.setup import plant_robot
from tests.acceptance.targets import (
    BASELINE_TARGETS,
    DEFAULT_TARGETS,
    IDEAL_TARGETS,
    KINDS,
    config_position_gain_per_s,
    evaluate_baseline_targets,
    evaluate_targets,
    experiment_verdict,
)

pytestmark = pytest.mark.slow


def _metrics_with(**values: float) -> TrialMetrics:
    return TrialMetrics(**{**dict.fromkeys(TrialMetrics.__dataclass_fields__, 1.0), **values})


def test_targets_pass_and_fail_at_their_bars() -> None:
    rigid = _metrics_with(
        residual_tip_rms_m=0.01, base_attitude_oscillation_rad=0.01, velocity_rms_error_after_mps=1e-3
    )
    good = _metrics_with(
        residual_tip_rms_m=0.002, base_attitude_oscillation_rad=0.004, velocity_rms_error_after_mps=7e-4,
        goal_max_distance_after_m=9e-4,
    )  # fmt: skip
    results = {
        t.name: t for t in evaluate_targets(DEFAULT_TARGETS, rigid, good, penetrating=False, min_clearance_m=0.02)
    }
    assert all(t.holds for t in results.values()), results
    assert results["residual_tip_vibration"].value == pytest.approx(0.2)
    # the idealised experiment's tip bar is 0.05; a penetration fails its target; n/a when not checked
    ideal = {t.name: t for t in evaluate_targets(IDEAL_TARGETS, rigid, good, penetrating=True)}
    assert ideal["residual_tip_vibration"].holds is False and ideal["no_penetration"].holds is False
    unchecked = {t.name: t.holds for t in evaluate_targets(DEFAULT_TARGETS, rigid, good)}
    assert unchecked["no_penetration"] is None
    far = replace(good, goal_max_distance_after_m=1.1e-3, velocity_rms_error_after_mps=9e-4)
    failed = {t.name: t.holds for t in evaluate_targets(DEFAULT_TARGETS, rigid, far, penetrating=False)}
    assert not failed["goal_within_1_mm_after_t_f"] and not failed["velocity_error_after_t_f"]


def test_baseline_targets_pass_fail_and_are_na_without_their_controller() -> None:
    rigid = _metrics_with(tip_rms_during_move_m=0.01, residual_tip_rms_m=0.01, final_goal_error_m=1e-3)
    good = {
        "rigid": rigid,
        "reactionless": _metrics_with(tip_rms_during_move_m=0.0055, final_goal_error_m=4.9e-3),
        "shaped": _metrics_with(residual_tip_rms_m=0.0045, final_goal_error_m=2e-3),
        "simultaneous": _metrics_with(
            residual_tip_rms_m=0.0025, goal_max_distance_last_2s_m=1.5e-4, final_goal_error_m=1e-4
        ),
    }
    names = [t.name for t in BASELINE_TARGETS]
    # suppression alone (eq. 17) has no end-point task: the 5 mm bar leaves it out
    results = {
        t.name: t
        for t in evaluate_baseline_targets(
            {**good, "suppression": _metrics_with(final_goal_error_m=0.3)}, position_gain_per_s=2.0
        )
    }
    assert list(results) == names and all(t.holds for t in results.values()), results
    assert results["reactionless_tip_during_move"].value == pytest.approx(0.55)
    assert results["every_controller_ends_within_5_mm"].figure == "worst reactionless 4.9 mm ≤ 5 mm"
    bad = {
        **good,
        "reactionless": _metrics_with(tip_rms_during_move_m=0.0065, final_goal_error_m=1e-3),
        "shaped": _metrics_with(residual_tip_rms_m=0.0055, final_goal_error_m=5.1e-3),
        "simultaneous": _metrics_with(residual_tip_rms_m=0.0035, goal_max_distance_last_2s_m=2.5e-4),
    }
    assert not any(t.holds for t in evaluate_baseline_targets(bad, position_gain_per_s=2.0))
    # K_p = 0: the K_p targets are n/a; a controller not run: its target is n/a, and says which
    only = {t.name: t for t in evaluate_baseline_targets({"rigid": rigid, "simultaneous": good["simultaneous"]})}
    assert [only[n].holds for n in names] == [None, None, True, None, None]
    assert only["shaped_residual_vibration"].figure == "n/a: shaped not run"
    assert format_claim(only["simultaneous_holds_goal_with_K_p"]).startswith("  [n/a] simultaneous_holds_goal")


def test_position_gain_is_read_from_the_config_when_it_has_one() -> None:
    from types import SimpleNamespace

    from spacebot.sim.config import ControllerConfig

    assert config_position_gain_per_s(None) == 0.0
    assert config_position_gain_per_s(TrialConfig()) == 0.0  # the paper: no position feedback
    assert config_position_gain_per_s(TrialConfig(controller=ControllerConfig(position_gain_per_s=2.0))) == 2.0
    with_gain = SimpleNamespace(controller=SimpleNamespace(position_gain_per_s=2.0))
    assert config_position_gain_per_s(with_gain) == 2.0  # type: ignore[arg-type]


def test_every_target_is_na_when_a_trial_ends_before_t_f() -> None:
    full = _metrics_with()
    short = _metrics_with(**{name: math.nan for name in ("velocity_rms_error_after_mps", "position_oscillation_after_m",
                                                       "goal_max_distance_after_m", "arm_rate_rms_after_radps")})  # fmt: skip
    targets = evaluate_targets(DEFAULT_TARGETS, short, full, penetrating=False, min_clearance_m=0.01)
    assert [t.holds for t in targets if t.name != "no_penetration"] == [None] * (len(targets) - 1)


def test_the_idealised_experiment_meets_its_targets(capsys: pytest.CaptureFixture[str]) -> None:
    """``spacebot compare --ideal``: plant = model, ideal servo and sensors; every claim and the idealised targets."""
    base = with_overrides(robot_config("paper"), dict(IDEAL_OVERRIDES))
    robot = get_robot("paper")
    configs = {kind: with_overrides(base, {"controller.kind": kind}) for kind in KINDS}
    trials = {kind: run_trial(configs[kind], robot=robot) for kind in KINDS}
    rest = run_trial(rest_trial_config(configs["simultaneous"]), robot=robot)
    verdict = experiment_verdict(trials, rest, {k: plant_robot(configs[k], robot) for k in KINDS}, IDEAL_TARGETS)
    with capsys.disabled():
        print("\nthe idealised experiment:")
        for judged in (*verdict.claims, *verdict.targets):
            print(format_claim(judged))
    assert verdict.passed, verdict.failed()


KNOWN_MISSES = {
    "reactionless_tip_during_move": "along the paper's path γ stays small, so the exactly reactionless motion meets "
    "the task's conflict early and gives way (docs/guides/baselines.md)"
}
"""The baselines' targets the default experiment misses, and why: judged and shown, expected to fail."""


@pytest.mark.parametrize("position_gain_per_s", [0.0, 2.0])
def test_the_baselines_meet_their_targets_on_the_default_experiment(
    position_gain_per_s: float, capsys: pytest.CaptureFixture[str]
) -> None:
    """``spacebot compare --controllers rigid,simultaneous,reactionless,shaped`` (with K_p = 2 /s: rigid and
    simultaneous only, the targets of the end-point position gain)."""
    base = with_overrides(robot_config("paper"), {"controller.position_gain_per_s": position_gain_per_s})
    kinds = ("rigid", "simultaneous", "reactionless", "shaped") if position_gain_per_s == 0 else KINDS
    robot = get_robot("paper")
    metrics = {
        kind: trial_metrics(run_trial(with_overrides(base, {"controller.kind": kind}), robot=robot)) for kind in kinds
    }
    judged = evaluate_baseline_targets(metrics, position_gain_per_s=config_position_gain_per_s(base))
    with capsys.disabled():
        print(f"\nthe baselines, K_p = {position_gain_per_s:g} /s:")
        for target in judged:
            print(format_claim(target))
    applicable = [t for t in judged if t.holds is not None]
    assert applicable, judged
    assert {t.name for t in applicable if not t.holds} == {t.name for t in applicable if t.name in KNOWN_MISSES}
