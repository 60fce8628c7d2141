"""The compiled engine on the 3-D servicers (the Panda's 6-D task, the UR5's 3-D task, one F/T reading per
panel), on their beam plants with the arms' drives and on the controller's model, and with the model-based
observer.

Each trial runs in both engines and the logs agree array by array to 1e-9 (``engine.log_differences``),
as tests/sim/test_compiled.py holds the paper's robot. Short trials: a 0.1 m move in 0.5 s, 1 s in all.
"""

from __future__ import annotations

import numpy as np
import pytest

import spacebot
from spacebot.model.panels import panel_layouts
from spacebot.model.registry import get_robot
from spacebot.sim import engine
from spacebot.sim.build import build_trial
from spacebot.sim.config import TrialConfig, with_overrides
from spacebot.sim.run import run_trial
from spacebot.sim.setup import default_config, plant_robot
from tests.conftest import assert_engines_agree, ideal_config, require_compiled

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


MODEL_PLANT = {"plant.appendage": "virtual-joint"}
"""The plant is the controller's model (one joint per panel), as the observer needs."""

CASES: dict[str, tuple[str, dict[str, object]]] = {
    f"{name}-{kind}-{sensors}": (name, {"controller.kind": kind, "sensors.preset": sensors})
    for name in ROBOTS
    for kind in ("rigid", "simultaneous")
    for sensors in ("ideal", "lab", "servicer")
}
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
# the position task alone: a 7-joint arm with four free joints, the reaction null space well posed
for kind in ("rigid", "simultaneous", "reactionless", "shaped"):
    CASES[f"orbit-panda-{kind}-position-task"] = (
        "orbit-panda",
        {"controller.kind": kind, "controller.task_rows": [0, 1, 2]},
    )
CASES["orbit-ur5-reactionless"] = ("orbit-ur5", {"controller.kind": "reactionless"})
# two modes per panel, one damping ratio each; the ideal and lag servos
CASES["orbit-ur5-beam2-lag"] = (
    "orbit-ur5",
    {"plant.beam_joints": 2, "plant.beam_damping_ratio": [0.01, 0.02], "servo.model": "lag"},
)
CASES["orbit-panda-beam3-ideal-servo"] = ("orbit-panda", {"plant.beam_joints": 3, "servo.model": "ideal"})
CASES["orbit-panda-observer-simultaneous-lab"] = (
    "orbit-panda",
    {"estimator.kind": "observer", "sensors.preset": "lab", **MODEL_PLANT},
)
CASES["orbit-ur5-observer-rigid-lab"] = (
    "orbit-ur5",
    {"estimator.kind": "observer", "controller.kind": "rigid", "sensors.preset": "lab", **MODEL_PLANT},
)
CASES["orbit-ur5-observer-simultaneous-lab-model-error"] = (
    "orbit-ur5",
    {
        "estimator.kind": "observer",
        "sensors.preset": "lab",
        "model_error.appendage_mass": -0.2,
        "model_error.stiffness": 0.1,
        **MODEL_PLANT,
    },
)

# the velocity-loop servo of the config's motor on the controller's model, the base's drift, eq. (17)'s
# literal reference on the arm's drives
CASES["orbit-panda-model-plant-motor-drift-lab"] = (
    "orbit-panda",
    {
        "servo.motor_torque_nm": 1.0,
        "plant.base_force_n": [0.05, 0.0, 0.02],
        "plant.base_torque_nm": [0.0, 0.01, 0.01],
        "sensors.preset": "lab",
        **MODEL_PLANT,
    },
)
CASES["orbit-ur5-velocity-loop-measured"] = ("orbit-ur5", {"controller.rate_reference": "measured"})


QUICK_CASES = ("orbit-panda-simultaneous-servicer", "orbit-ur5-rigid-servicer")
"""The cases the quick subset (``-m "not slow"``) keeps: both laws, one on each servicer, with its flight sensors."""


@pytest.mark.parametrize("case", [c if c in QUICK_CASES else pytest.param(c, marks=pytest.mark.slow) for c in CASES])
def test_compiled_equals_python_3d(case: str, robots: dict[str, spacebot.SpaceRobot]) -> None:
    name, overrides = CASES[case]
    config, robot = _short(name, **overrides), robots[name]
    python = run_trial(config, engine="python", robot=robot)
    compiled = run_trial(config, engine="compiled", robot=robot)
    assert compiled.meta.engine == "compiled" and python.meta.engine == "python"
    assert len(compiled) == len(python) == config.n_steps + 1
    panels, plant = len(panel_layouts(robot)), plant_robot(config, robot)
    assert compiled.tau_ft.shape == (config.n_steps + 1, panels) and compiled.phi_f_est.shape[1] == plant.n_app
    assert_engines_agree(compiled, python, case)
    # the trial did something: the arm moved and the panels bent (hardly, under the reaction null space)
    bent = 1e-7 if config.controller.kind == "reactionless" else 1e-5
    assert np.ptp(python.phi_m, axis=0).max() > 1e-2 and np.abs(python.phi_f).max() > bent


def test_compiled_feeds_back_only_the_measured_roots(robots: dict[str, spacebot.SpaceRobot]) -> None:
    """Eq. (19) on each panel's root joint from its one F/T reading, the root row of the beam plant's coupled
    K φ + D φ̇ (ideal sensors); the other joints' estimates stay zero."""
    panda = robots["orbit-panda"]
    config = _short("orbit-panda", **{"sensors.preset": "ideal", "servo.model": "ideal"})
    tr = run_trial(config, engine="compiled", robot=panda)
    plant = plant_robot(config, panda)
    roots = [plant.appendage_joints.index(p.joints[0]) for p in panel_layouts(plant)]
    others = [i for i in range(plant.n_app) if i not in roots]
    assert others and np.all(tr.phi_f_est[:, others] == 0.0) and np.all(tr.phidot_f_est[:, others] == 0.0)
    np.testing.assert_allclose(tr.phi_f_est[:, roots], tr.tau_ft / panda.stiffness, rtol=1e-15)
    K, D = plant.stiffness_matrix[roots], plant.damping_matrix[roots]
    np.testing.assert_allclose(tr.tau_ft, tr.phi_f @ K.T + tr.phidot_f @ D.T, rtol=1e-9, atol=1e-12)
    assert np.abs(tr.phidot_f_est[:, roots]).max() > 0.0


@pytest.mark.parametrize("name", ROBOTS)
def test_compiled_3d_trial_conserves_momentum(name: str, robots: dict[str, spacebot.SpaceRobot]) -> None:
    """Zero gravity, no external wrench: linear and angular momentum stay at their initial zero. On the controller's
    model and on the beam plant to 1e-9 of the arm's momentum; on the beam plant, whose fast modes the plant
    integrates exactly on a fixed base while the base's reaction to them is RK4's, a step half as long divides the
    drift by more than 10 (RK4's fourth order). The ideal servo: the velocity loop's rotor inertia is Pinocchio's armature, whose
    spin the bodies' momentum does not count."""
    robot = robots[name]

    def drift_and_scale(**overrides: object) -> tuple[float, float]:
        over = {"sensors.preset": "lab", "servo.model": "ideal", **overrides}
        tr = run_trial(_short(name, **over), engine="compiled", robot=robot)
        arm_mass = sum(robot.model.inertias[j].mass for j in robot.arm_joint_ids)
        scale = arm_mass * float(np.linalg.norm(tr.xdot_e, axis=1).max())  # the arm's momentum scale [kg m/s]
        return float(np.abs(tr.momentum - tr.momentum[0]).max()), scale

    model, scale = drift_and_scale(**MODEL_PLANT)
    beam, _ = drift_and_scale()
    fine, _ = drift_and_scale(substeps=2)
    print(
        f"{name}: momentum drift {model:.1e} (model), {beam:.1e} / {fine:.1e} (beam, 1 / 2 substeps), scale {scale:.2f}"
    )
    assert scale > 1.0 and model <= 1e-9 * scale
    assert beam <= 1e-9 * scale and fine < beam / 10.0


def test_compiled_is_the_default_for_3d(robots: dict[str, spacebot.SpaceRobot]) -> None:
    panda = robots["orbit-panda"]
    config = _short("orbit-panda", duration_s=0.05)
    assert engine.compiled_unsupported(build_trial(config, panda)) is None
    assert run_trial(config, robot=panda).meta.engine == "compiled"
    assert run_trial(_short("orbit-ur5", duration_s=0.05), robot=robots["orbit-ur5"]).meta.engine == "compiled"


@pytest.mark.slow
def test_compiled_observer_on_the_paper_robot() -> None:
    """Every joint measured, the lab sensors' 0.01 N m F/T offset: the logs agree, and the observer's φ_f,
    which estimates the offset as its bias state, is closer to the true angle than eq. (19)'s."""
    robot = spacebot.load_robot()
    config = with_overrides(ideal_config(duration_s=2.0), {"estimator.kind": "observer", "sensors.preset": "lab"})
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
    config = _short(
        "orbit-ur5", duration_s=0.3, **{"estimator.kind": "observer", "sensors.preset": "lab", **MODEL_PLANT}
    )
    s = build_trial(config, robots["orbit-ur5"], "compiled")
    loop = engine.CompiledLoop(s)
    assert loop.run(s.n_rows) == s.n_rows
    first = s.trial()
    loop.reset()
    assert loop.run(s.n_rows) == s.n_rows
    for name in ("phi_f_est", "phidot_f_est", "q"):
        np.testing.assert_array_equal(getattr(s.trial(), name), getattr(first, name), err_msg=name)
