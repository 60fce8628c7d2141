"""The compiled engine on the 3-D servicers (the Panda's 6-D task, the UR5's 3-D task, one F/T reading per
panel) and with the model-based observer.

Each trial runs in both engines and the logs agree array by array to 1e-9 (``engine.log_differences``),
as tests/test_compiled.py holds the paper's robot. Short trials: a 0.1 m move in 0.5 s, 1 s in all.
"""

from __future__ import annotations

import numpy as np
import pytest

import spacebot
from spacebot.model.panels import panel_layouts
from spacebot.model.registry import get_robot
from spacebot.sim import engine
from spacebot.sim.config import TrialConfig, with_overrides
from spacebot.sim.run import run_trial
from spacebot.sim.setup import default_config, prepare_trial
from tests.conftest import assert_engines_agree, require_compiled

ROBOTS = ("orbit-panda", "orbit-ur5")


@pytest.fixture(autouse=True)
def compiled() -> None:
    """The extension built (else skipped, saying how to build it; in CI a failure)."""
    require_compiled()


@pytest.fixture(scope="module")
def robots() -> dict[str, spacebot.SpaceRobot]:
    return {name: get_robot(name) for name in ROBOTS}


def _short(name: str, **overrides: object) -> TrialConfig:
    """A short trial of robot ``name``: a 0.1 m move in 0.5 s, 1 s in all (its own gains and path direction)."""
    base = {"duration_s": 1.0, "trajectory.duration_s": 0.5, "trajectory.distance_m": 0.1}
    return with_overrides(default_config(name), {**base, **overrides})


CASES: dict[str, tuple[str, dict[str, object]]] = {
    f"{name}-{kind}-{sensors}": (name, {"controller.kind": kind, "sensors.preset": sensors})
    for name in ROBOTS
    for kind in ("rigid", "simultaneous")
    for sensors in ("ideal", "lab")
}
CASES["orbit-panda-simultaneous-servicer"] = ("orbit-panda", {"sensors.preset": "servicer"})  # rate differenced
CASES["orbit-panda-model-error"] = (
    "orbit-panda",
    {
        "sensors.preset": "lab",
        "model_error.stiffness": -0.2,
        "model_error.appendage_mass": 0.15,
        "model_error.base_inertia": 0.1,
    },
)
CASES["orbit-ur5-suppression"] = (
    "orbit-ur5",
    {"duration_s": 0.5, "initial_appendage_rad": 0.01, "controller.kind": "suppression"},
)
CASES["orbit-panda-observer-simultaneous-lab"] = (
    "orbit-panda",
    {"estimator.kind": "observer", "sensors.preset": "lab"},
)
CASES["orbit-ur5-observer-rigid-lab"] = (
    "orbit-ur5",
    {"estimator.kind": "observer", "controller.kind": "rigid", "sensors.preset": "lab"},
)
CASES["orbit-ur5-observer-simultaneous-ideal-model-error"] = (
    "orbit-ur5",
    {"estimator.kind": "observer", "model_error.appendage_mass": -0.2, "model_error.stiffness": 0.1},
)

# the velocity-loop servo (a motor sized for these arms' torques), the base's drift, eq. (17)'s literal reference
CASES["orbit-panda-velocity-loop-drift-lab"] = (
    "orbit-panda",
    {
        "servo.model": "velocity-loop",
        "servo.motor_torque_nm": 1.0,
        "plant.base_force_n": [0.05, 0.0, 0.02],
        "plant.base_torque_nm": [0.0, 0.01, 0.01],
        "sensors.preset": "lab",
    },
)
CASES["orbit-ur5-velocity-loop-measured"] = (
    "orbit-ur5",
    {"servo.model": "velocity-loop", "servo.motor_torque_nm": 1.0, "controller.rate_reference": "measured"},
)


@pytest.mark.parametrize("case", list(CASES))
def test_compiled_equals_python_3d(case: str, robots: dict[str, spacebot.SpaceRobot]) -> None:
    name, overrides = CASES[case]
    config, robot = _short(name, **overrides), robots[name]
    python = run_trial(config, engine="python", robot=robot)
    compiled = run_trial(config, engine="compiled", robot=robot)
    assert compiled.meta.engine == "compiled" and python.meta.engine == "python"
    assert len(compiled) == len(python) == config.n_steps + 1
    panels = len(panel_layouts(robot))
    assert compiled.tau_ft.shape == (config.n_steps + 1, panels) and compiled.phi_f_est.shape[1] == robot.n_app
    assert_engines_agree(compiled, python, case)
    # the trial did something: the arm moved and the panels bent
    assert np.ptp(python.phi_m, axis=0).max() > 1e-2 and np.abs(python.phi_f).max() > 1e-5


def test_compiled_feeds_back_only_the_measured_roots(robots: dict[str, spacebot.SpaceRobot]) -> None:
    """Eq. (19) on each panel's root joint from its one F/T reading; the other joints' estimates stay zero."""
    panda = robots["orbit-panda"]
    tr = run_trial(_short("orbit-panda"), engine="compiled", robot=panda)
    roots = [panda.appendage_joints.index(p.joints[0]) for p in panel_layouts(panda)]
    others = [i for i in range(panda.n_app) if i not in roots]
    assert others and np.all(tr.phi_f_est[:, others] == 0.0) and np.all(tr.phidot_f_est[:, others] == 0.0)
    np.testing.assert_allclose(tr.phi_f_est[:, roots], tr.tau_ft / panda.stiffness[roots], rtol=1e-15)
    np.testing.assert_allclose(
        tr.tau_ft, panda.stiffness[roots] * tr.phi_f[:, roots] + panda.damping[roots] * tr.phidot_f[:, roots]
    )
    assert np.abs(tr.phidot_f_est[:, roots]).max() > 0.0


@pytest.mark.parametrize("name", ROBOTS)
def test_compiled_3d_trial_conserves_momentum(name: str, robots: dict[str, spacebot.SpaceRobot]) -> None:
    """Zero gravity, no external wrench: linear and angular momentum stay at their initial zero."""
    robot = robots[name]
    tr = run_trial(_short(name, **{"sensors.preset": "lab"}), engine="compiled", robot=robot)
    arm_mass = sum(robot.model.inertias[j].mass for j in robot.arm_joint_ids)
    scale = arm_mass * float(np.linalg.norm(tr.xdot_e, axis=1).max())  # the arm's momentum scale [kg m/s]
    drift = float(np.abs(tr.momentum - tr.momentum[0]).max())
    print(f"{name}: momentum drift {drift:.2e} against the arm's {scale:.2f} kg m/s ({drift / scale:.1e})")
    assert scale > 1.0 and drift <= 1e-9 * scale


def test_compiled_is_the_default_for_3d(robots: dict[str, spacebot.SpaceRobot]) -> None:
    panda = robots["orbit-panda"]
    config = _short("orbit-panda", duration_s=0.05)
    assert engine.compiled_unsupported(prepare_trial(config, panda)) is None
    assert run_trial(config, robot=panda).meta.engine == "compiled"
    assert run_trial(_short("orbit-ur5", duration_s=0.05), robot=robots["orbit-ur5"]).meta.engine == "compiled"


def test_compiled_observer_on_the_paper_robot() -> None:
    """Every joint measured, the lab sensors' 0.01 N m F/T offset: the logs agree, and the observer's φ_f,
    which estimates the offset as its bias state, is closer to the true angle than eq. (19)'s."""
    robot = spacebot.load_robot()
    config = with_overrides(TrialConfig(duration_s=2.0), {"estimator.kind": "observer", "sensors.preset": "lab"})
    python = run_trial(config, engine="python", robot=robot)
    compiled = run_trial(config, robot=robot)
    assert compiled.meta.engine == "compiled"
    assert_engines_agree(compiled, python, "paper observer")
    eq19 = run_trial(with_overrides(config, {"estimator.kind": "eq19"}), robot=robot)
    late = slice(len(compiled) // 2, None)
    observer_error = np.abs(compiled.phi_f_est[late] - compiled.phi_f[late]).mean()
    eq19_error = np.abs(eq19.phi_f_est[late] - eq19.phi_f[late]).mean()
    assert observer_error < 0.5 * eq19_error


def test_reset_restores_the_observer(robots: dict[str, spacebot.SpaceRobot]) -> None:
    """CompiledLoop.reset puts the observer back to its prior and its initial discretisation."""
    config = _short("orbit-ur5", duration_s=0.3, **{"estimator.kind": "observer", "sensors.preset": "lab"})
    s = prepare_trial(config, robots["orbit-ur5"], "compiled")
    loop = engine.CompiledLoop(s)
    assert loop.run(s.n_rows) == s.n_rows
    first = s.trial()
    loop.reset()
    assert loop.run(s.n_rows) == s.n_rows
    for name in ("phi_f_est", "phidot_f_est", "q"):
        np.testing.assert_array_equal(getattr(s.trial(), name), getattr(first, name), err_msg=name)
