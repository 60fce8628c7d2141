"""The default experiment on the physical beam, judged against the bars it was designed to (the targets of
``tests/acceptance/targets.py``, printed here, not by `spacebot compare`): every claim and target, a stable loop, and
an arm that stops when there is nothing to suppress."""

from __future__ import annotations

import math

import pytest

from spacebot.analysis.claims import rest_trial_config
from spacebot.analysis.stability import closed_loop_stability
from spacebot.model.registry import get_robot
from spacebot.sim.config import robot_config, with_overrides
from spacebot.sim.run import run_trial
from spacebot.sim.setup import plant_robot
from tests.acceptance.targets import KINDS, experiment_verdict

TRAVEL_RATIO_BOUND = 2.0
"""(ii)'s joint travel over (i)'s."""
REST_TRAVEL_AFTER_BOUND_DEG = 10.0
"""The rest trial's joint travel after t_f."""

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("seed", [0, 7])
def test_default_experiment_meets_every_bar(seed: int, capsys: pytest.CaptureFixture[str]) -> None:
    base = with_overrides(robot_config("paper"), {"sensors.seed": seed})
    robot = get_robot("paper")
    configs = {kind: with_overrides(base, {"controller.kind": kind}) for kind in KINDS}
    trials = {kind: run_trial(configs[kind], robot=robot) for kind in KINDS}
    rest = run_trial(rest_trial_config(configs["simultaneous"]), robot=robot)
    verdict = experiment_verdict(trials, rest, {kind: plant_robot(configs[kind], robot) for kind in KINDS})
    m = verdict.metrics
    travel = m["simultaneous"].joint_travel_rad / m["rigid"].joint_travel_rad
    rest_after = math.degrees(m["rest"].joint_travel_after_rad)
    with capsys.disabled():
        print(
            f"\nseed {seed}: every claim and target {'hold' if verdict.passed else 'do NOT hold: ' + str(verdict.failed())}"
            f"; (ii)'s travel {travel:.2f} × (i)'s (≤ {TRAVEL_RATIO_BOUND}), the rest trial's after t_f "
            f"{rest_after:.1f}° (≤ {REST_TRAVEL_AFTER_BOUND_DEG}°), the servos' work {m['simultaneous'].mechanical_work_j:.3f} J "
            f"against (i)'s {m['rigid'].mechanical_work_j:.3f} J"
        )
    assert verdict.passed, verdict.failed()
    assert travel <= TRAVEL_RATIO_BOUND
    assert rest_after <= REST_TRAVEL_AFTER_BOUND_DEG


@pytest.mark.parametrize(
    "overrides",
    [{}, {"plant.beam_joints": 8, "plant.beam_damping_ratio": 0.002}, {"plant.beam_damping_ratio": 0.02}],
    ids=["default", "N=8, 0.2 %", "2 %"],
)
def test_default_loop_is_stable_with_the_beams_own_damping(overrides: dict[str, object]) -> None:
    """`spacebot stability` on the default experiment: every mode decays, and none is left with less damping than
    the beam's own (the loop takes none away from the modes it does not suppress)."""
    config = with_overrides(robot_config("paper"), overrides)
    result = closed_loop_stability(config)
    own = config.plant.beam_damping_ratio
    assert isinstance(own, float)
    assert result.spectral_radius < 1.0
    assert result.least_damping_ratio >= 0.95 * own, (result.least_damping_ratio, result.worst.least_damped)
