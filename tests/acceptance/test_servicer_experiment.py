"""The servicers' default experiment on their truth plant (each panel the panel beam with its first four modes, the
arms' geared velocity loops, the flight sensors), judged against the bars it was designed to (printed here, not by
`spacebot compare`), and the reaction null space where it is well posed: the Panda's position task."""

from __future__ import annotations

import math

import pytest

from spacebot.analysis.clearance import trial_clearance
from spacebot.analysis.metrics import trial_metrics
from spacebot.analysis.stability import closed_loop_stability
from spacebot.model.registry import get_robot
from spacebot.sim.config import robot_config, with_overrides
from spacebot.sim.run import run_trial
from spacebot.sim.setup import plant_robot
from tests.conftest import assert_engines_agree, require_compiled

pytestmark = pytest.mark.slow

RESIDUAL_RIGID_MIN_M = 1e-3
"""(i)'s residual panel-tip RMS: a vibration worth suppressing."""
RESIDUAL_RATIO_MAX = 0.3
"""(ii)'s residual panel-tip RMS over (i)'s."""
ATTITUDE_RATIO_MAX = 0.5
"""(ii)'s base attitude oscillation over (i)'s."""
GOAL_AFTER_MAX_M = 1e-3
"""(ii)'s largest distance from the goal after t_f."""
LEAST_DAMPING_OF_OWN_MIN = 0.3
"""The loop's least damping ratio over the panels' own (`spacebot stability`): stable with margin."""
REACTIONLESS_DURING_RATIO_MAX = 0.3
"""The reaction null space's panel-tip RMS during the move over the rigid law's (position task)."""


@pytest.mark.parametrize(("name", "seed"), [("orbit-panda", 0), ("orbit-panda", 7), ("orbit-ur5", 0)])
def test_servicer_default_meets_every_target(name: str, seed: int, capsys: pytest.CaptureFixture[str]) -> None:
    config = with_overrides(robot_config(name), {"sensors.seed": seed})
    robot = get_robot(name)
    configs = {kind: with_overrides(config, {"controller.kind": kind}) for kind in ("rigid", "simultaneous")}
    trials = {kind: run_trial(c, robot=robot) for kind, c in configs.items()}
    rigid, simultaneous = (trial_metrics(trials[kind]) for kind in ("rigid", "simultaneous"))
    plant = plant_robot(config, robot)
    clearances = [trial_clearance(trials[kind], plant) for kind in trials]
    stability = closed_loop_stability(config, robot)
    own = config.plant.beam_damping_ratio
    assert isinstance(own, float)
    residual = simultaneous.residual_tip_rms_m / rigid.residual_tip_rms_m
    attitude = simultaneous.base_attitude_oscillation_rad / rigid.base_attitude_oscillation_rad
    with capsys.disabled():
        print(
            f"\n{name}, seed {seed}: (i) residual tip RMS {rigid.residual_tip_rms_m * 1e3:.2f} mm "
            f"(≥ {RESIDUAL_RIGID_MIN_M * 1e3:g}); (ii)/(i) {residual:.4f} (≤ {RESIDUAL_RATIO_MAX}); base attitude "
            f"(ii)/(i) {attitude:.3f} (≤ {ATTITUDE_RATIO_MAX}); (ii) within {simultaneous.goal_max_distance_after_m * 1e3:.3f} mm "
            f"of the goal after t_f (≤ {GOAL_AFTER_MAX_M * 1e3:g}); min clearance "
            f"{min(c.min_clearance_m for c in clearances) * 1e3:.2f} mm; least damping "
            f"{stability.least_damping_ratio:.5f} ({stability.worst.least_damped.name}, "
            f"{stability.worst.least_damped.frequency_hz:.2f} Hz; ≥ {LEAST_DAMPING_OF_OWN_MIN} × the panels' {own})"
        )
    assert plant.n_app == 8 and robot.n_app == 2  # the plant carries four modes per panel, the model one
    assert trials["simultaneous"].meta.model_appendage_joints == tuple(robot.appendage_joints)
    assert trials["simultaneous"].meta.appendage_joints == tuple(plant.appendage_joints)
    assert rigid.residual_tip_rms_m >= RESIDUAL_RIGID_MIN_M
    assert residual <= RESIDUAL_RATIO_MAX
    assert attitude <= ATTITUDE_RATIO_MAX
    assert simultaneous.goal_max_distance_after_m <= GOAL_AFTER_MAX_M
    assert not any(c.penetrating for c in clearances)
    assert stability.spectral_radius < 1.0
    assert stability.least_damping_ratio >= LEAST_DAMPING_OF_OWN_MIN * own


def test_reactionless_position_task_on_the_panda(capsys: pytest.CaptureFixture[str]) -> None:
    """`spacebot compare --robot orbit-panda --controllers rigid,reactionless --set controller.task_rows=[0,1,2]`:
    the position task leaves the Panda four free joints, enough to cancel the bus's reaction during the move."""
    robot = get_robot("orbit-panda")
    config = with_overrides(robot_config("orbit-panda"), {"controller.task_rows": [0, 1, 2]})
    rigid, reactionless = (
        trial_metrics(run_trial(with_overrides(config, {"controller.kind": kind}), robot=robot))
        for kind in ("rigid", "reactionless")
    )
    during = reactionless.tip_rms_during_move_m / rigid.tip_rms_during_move_m
    with capsys.disabled():
        print(
            f"\norbit-panda, position task: reactionless/rigid panel-tip RMS during the move {during:.5f} "
            f"(≤ {REACTIONLESS_DURING_RATIO_MAX}); within {reactionless.goal_max_distance_after_m * 1e3:.3f} mm of "
            f"the goal after t_f (≤ {GOAL_AFTER_MAX_M * 1e3:g}); the arm's peak rate "
            f"{reactionless.joint_rate_peak_radps:.2f} rad/s, travel {math.degrees(reactionless.joint_travel_rad):.0f}°"
        )
    assert during <= REACTIONLESS_DURING_RATIO_MAX
    assert reactionless.goal_max_distance_after_m <= GOAL_AFTER_MAX_M


@pytest.mark.parametrize(
    "overrides",
    [{}, {"controller.kind": "reactionless", "controller.task_rows": [0, 1, 2]}],
    ids=["default", "reactionless-position-task"],
)
def test_engines_agree_on_the_whole_servicer_trial(overrides: dict[str, object]) -> None:
    """The full 12 s trials above, the Python loop against the compiled one."""
    require_compiled()
    robot = get_robot("orbit-panda")
    config = with_overrides(robot_config("orbit-panda"), overrides)
    compiled = run_trial(config, robot=robot, engine="compiled")
    python = run_trial(config, robot=robot, engine="python")
    assert_engines_agree(compiled, python, f"orbit-panda {overrides or 'default'}")
