"""The compiled engine against the Python reference: the same trial, log array by log array, to 1e-9.

Skipped (with the build command) where the extension is not built; in CI (``CI=true``) a missing
extension is a failure, not a skip.
"""

from __future__ import annotations

import numpy as np
import pytest

import spacebot
from spacebot.errors import SpacebotError
from spacebot.sim import engine, extension
from spacebot.sim.build import build_trial
from spacebot.sim.config import TrialConfig, with_overrides
from spacebot.sim.engine import CompiledLoop, run_compiled
from spacebot.sim.run import run_trial
from spacebot.sim.trial import ARRAY_FIELDS, TrialInterrupted
from tests.conftest import assert_engines_agree, ideal_config, require_compiled


@pytest.fixture(autouse=True)
def compiled() -> None:
    require_compiled()


def _config(**overrides: object) -> TrialConfig:
    return with_overrides(ideal_config(), dict(overrides))


def _random_gains_config() -> TrialConfig:
    """Gains, filter, model error and relaxation drawn at random (seeded), with the lab sensors."""
    rng = np.random.default_rng(5)
    return _config(
        duration_s=3.0,
        **{
            "controller.D_c": float(rng.uniform(0.5, 8.0)),
            "controller.D_q": float(rng.uniform(0.0, 2.0)),
            "controller.relaxation": True,
            "controller.relaxation_gamma": float(rng.uniform(0.01, 0.05)),
            "controller.singular_value_threshold": float(rng.uniform(0.01, 0.05)),
            "estimator.cutoff_hz": float(rng.uniform(3.0, 12.0)),
            "estimator.order": 1,
            "model_error.stiffness": float(rng.uniform(-0.2, 0.2)),
            "model_error.appendage_mass": float(rng.uniform(-0.2, 0.2)),
            "model_error.base_inertia": float(rng.uniform(-0.2, 0.2)),
            "sensors.preset": "lab",
            "sensors.seed": int(rng.integers(1000)),
        },
    )


CASES: dict[str, TrialConfig] = {
    "rigid-ideal": _config(**{"controller.kind": "rigid"}),
    "simultaneous-ideal": _config(),
    "rigid-lab": _config(**{"controller.kind": "rigid", "sensors.preset": "lab"}),
    "simultaneous-lab": _config(**{"sensors.preset": "lab"}),
    "suppression": _config(
        duration_s=4.0, initial_appendage_rad=0.05, **{"controller.kind": "suppression", "controller.D_c": 0.05}
    ),
    "random-gains": _random_gains_config(),
    "lag-servo-limits": _config(
        duration_s=3.0,
        **{
            "servo.model": "lag",
            "servo.rate_limit_radps": 0.4,
            "servo.torque_limit_nm": 0.02,
            "sensors.preset": "lab",
            "controller.rate_reference": "measured",  # the command reference winds up on a rate limit
        },
    ),
    "planar-substeps-true-feedback": _config(
        duration_s=2.0, root="planar", substeps=2, **{"controller.feedback": "true"}
    ),
    # the beam plant: the chain in the plant, the single virtual joint in the controller and estimator
    "beam-simultaneous-lab": _config(
        duration_s=3.0, **{"plant.appendage": "beam", "plant.beam_joints": 4, "sensors.preset": "lab"}
    ),
    "beam-rigid": _config(duration_s=2.0, **{"plant.appendage": "beam", "controller.kind": "rigid"}),
    "beam-model-error-lag": _config(
        duration_s=2.0,
        **{
            "plant.appendage": "beam",
            "plant.beam_joints": 3,
            "model_error.stiffness": 0.1,
            "model_error.appendage_mass": -0.1,
            "servo.model": "lag",
        },
    ),
    "beam-planar-true-feedback": _config(
        duration_s=2.0,
        root="planar",
        **{"plant.appendage": "beam", "plant.beam_joints": 2, "controller.feedback": "true"},
    ),
    # the velocity-loop servo (torque-driven joints, armature, ABA), eq. (17)'s reference rates, the base's drift
    "velocity-loop-lab": _config(duration_s=3.0, **{"servo.model": "velocity-loop", "sensors.preset": "lab"}),
    "velocity-loop-saturated": _config(
        duration_s=2.0,
        **{"servo.model": "velocity-loop", "servo.motor_torque_nm": 2e-4, "servo.bandwidth_hz": 30.0},
    ),
    "beam-velocity-loop-lab": _config(
        duration_s=2.0, **{"plant.appendage": "beam", "servo.model": "velocity-loop", "sensors.preset": "lab"}
    ),
    # the default experiment on eight joints with a damping ratio per mode: full K and D, six modes exact (Lawson)
    "beam8-modal-damping-default": _config(
        duration_s=3.5,
        **{
            "robot": "paper",
            "plant.beam_joints": 8,
            "plant.beam_damping_ratio": [0.002, 0.003, 0.004, 0.005, 0.006, 0.008, 0.01, 0.02],
        },
    ),
    "lag-measured-reference": _config(
        duration_s=2.0, **{"servo.model": "lag", "controller.rate_reference": "measured", "sensors.preset": "lab"}
    ),
    "drift-lag": _config(
        duration_s=2.0,
        **{
            "servo.model": "lag",
            "plant.base_force_n": [0.01, -0.005, 0.002],
            "plant.base_torque_nm": [0.0, 1e-3, 2e-3],
        },
    ),
    "planar-drift-velocity-loop": _config(
        duration_s=2.0,
        root="planar",
        **{
            "servo.model": "velocity-loop",
            "plant.base_force_n": [0.01, -0.005, 0.0],
            "plant.base_torque_nm": [0, 0, 2e-3],
        },
    ),
    # the authority-aware null space (γ_0 = 1: the term acts at every step), on the controller's own model
    # with ideal sensors and on the beam plant with lab sensors
    "authority-ideal": _config(
        duration_s=3.0,
        **{
            "controller.null_space": "authority",
            "controller.authority_gain_radps2": 4.0,
            "controller.authority_gamma": 1.0,
        },
    ),
    "beam-authority-lab": _config(
        duration_s=2.5,
        **{
            "plant.appendage": "beam",
            "sensors.preset": "lab",
            "servo.model": "velocity-loop",
            "controller.null_space": "authority",
            "controller.authority_gamma": 1.0,
        },
    ),
}


@pytest.fixture(scope="module")
def robots() -> dict[str, spacebot.SpaceRobot]:
    return {"free-flyer": spacebot.load_robot(), "planar": spacebot.load_robot(root="planar")}


QUICK_CASES = ("beam-rigid", "beam-simultaneous-lab")
"""The cases the quick subset (``-m "not slow"``) keeps: both paper laws on the default plant and sensors."""


@pytest.mark.parametrize("case", [c if c in QUICK_CASES else pytest.param(c, marks=pytest.mark.slow) for c in CASES])
def test_compiled_equals_python(case: str, robots: dict[str, spacebot.SpaceRobot]) -> None:
    config = CASES[case]
    robot = robots[config.root]
    python = run_trial(config, engine="python", robot=robot)
    compiled = run_trial(config, engine="compiled", robot=robot)
    assert compiled.meta.engine == "compiled" and python.meta.engine == "python"
    assert len(compiled) == len(python) == config.n_steps + 1
    assert_engines_agree(compiled, python, case)
    # the trial did something: the arm moved and the appendage vibrated
    assert np.ptp(python.phi_m, axis=0).max() > 1e-3 and np.abs(python.phi_f).max() > 1e-4


def test_limits_and_lag_are_active(robots: dict[str, spacebot.SpaceRobot]) -> None:
    """The limits case exercises the saturated branches: torques at the limit, commands above the rate limit."""
    tr = run_trial(CASES["lag-servo-limits"], engine="compiled", robot=robots["free-flyer"])
    assert np.abs(tr.tau_m).max() == pytest.approx(0.02, rel=1e-9)  # 0.029 N m without the limit
    assert np.abs(tr.qdot_m_cmd).max() > 0.4 and np.abs(tr.phidot_m).max() <= 0.4 * (1 + 1e-12)


def test_chunk_size_does_not_change_the_trial(robots: dict[str, spacebot.SpaceRobot]) -> None:
    config = _config(duration_s=1.0, **{"sensors.preset": "lab"})
    logs = []
    for chunk in (1, 7, 5000):
        s = build_trial(config, robots["free-flyer"], "compiled")
        run_compiled(s, None, None, chunk_steps=chunk)
        logs.append(s.trial())
    for other in logs[1:]:
        for name in ARRAY_FIELDS:
            np.testing.assert_array_equal(getattr(other, name), getattr(logs[0], name), err_msg=name)


def test_progress_and_observer_between_chunks(robots: dict[str, spacebot.SpaceRobot]) -> None:
    config = _config(duration_s=1.0)
    seen: list[tuple[float, np.ndarray]] = []
    done: list[tuple[int, int]] = []
    tr = run_trial(
        config,
        engine="compiled",
        robot=robots["free-flyer"],
        observer=lambda t, q: seen.append((t, q.copy())),
        progress=lambda k, n: done.append((k, n)),
    )
    times = [t for t, _ in seen]
    assert len(seen) == config.n_steps // engine.CHUNK_STEPS and np.all(np.diff(times) > 0)
    assert times[-1] == pytest.approx(config.duration_s)
    np.testing.assert_allclose(seen[0][1], tr.q[engine.CHUNK_STEPS], rtol=0, atol=1e-15)
    assert done[-1] == (config.n_steps, config.n_steps) and len(done) >= 2


def test_interrupt_and_reset(robots: dict[str, spacebot.SpaceRobot]) -> None:
    def stop(t: float, q: np.ndarray) -> None:
        if t >= 0.3:
            raise KeyboardInterrupt

    with pytest.raises(TrialInterrupted) as info:
        run_trial(_config(duration_s=1.0), engine="compiled", robot=robots["free-flyer"], observer=stop)
    assert not info.value.trial.complete and len(info.value.trial) == 150

    s = build_trial(_config(duration_s=0.5), robots["free-flyer"], "compiled")
    loop = CompiledLoop(s)
    assert loop.run(s.n_rows) == s.n_rows
    first = s.trial()
    loop.reset()
    loop.profile = True
    assert loop.run(s.n_rows) == s.n_rows
    np.testing.assert_array_equal(s.trial().q, first.q)
    phases = loop.phase_ns
    assert set(phases) == {"sense", "dynamics", "law", "plant"} and all(v > 0 for v in phases.values())


def test_compiled_is_the_default(robots: dict[str, spacebot.SpaceRobot]) -> None:
    assert engine.default_engine() == "compiled"
    assert run_trial(_config(duration_s=0.1), robot=robots["free-flyer"]).meta.engine == "compiled"
    with pytest.raises(SpacebotError, match="compiled, python"):
        run_trial(_config(duration_s=0.1), engine="fortran")


def test_unbuilt_extension(monkeypatch: pytest.MonkeyPatch, robots: dict[str, spacebot.SpaceRobot]) -> None:
    """Without the extension the default falls back to python; asking for compiled says how to build it."""

    def missing(name: str) -> None:
        raise ImportError(f"No module named {name!r}")

    monkeypatch.setattr(extension, "_core", None)
    monkeypatch.setattr(extension.importlib, "import_module", missing)
    assert not engine.compiled_available()
    assert run_trial(_config(duration_s=0.1), robot=robots["free-flyer"]).meta.engine == "python"
    with pytest.raises(SpacebotError, match=r"not built .*pip install -e \."):
        run_trial(_config(duration_s=0.1), engine="compiled", robot=robots["free-flyer"])


@pytest.mark.parametrize("n_joints", [2, 4])
def test_compiled_equals_python_on_chains(n_joints: int, tmp_path) -> None:
    """Appendages of several virtual joints (Ĥ_fm wide for 2, tall for 4: both pseudo-inverse branches)."""
    from spacebot.apps.bench import chain_robot

    robot = chain_robot(n_joints, tmp_path)
    config = _config(duration_s=1.0, initial_appendage_rad=0.02, **{"sensors.preset": "lab"})
    python = run_trial(config, engine="python", robot=robot)
    compiled = run_trial(config, engine="compiled", robot=robot)
    assert_engines_agree(compiled, python, f"chain of {n_joints}")
    assert python.phi_f.shape == (config.n_steps + 1, n_joints)
