"""Shared fixtures: the paper's robot on both roots, random states stepped on the manifold, the scripts as modules."""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

# The matrices here are tiny: BLAS threads only fight over the two cores (set before numpy loads).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
import pytest  # noqa: E402

import spacebot  # noqa: E402


@pytest.fixture(scope="session")
def robot() -> spacebot.SpaceRobot:
    return spacebot.load_robot()


@pytest.fixture(scope="session")
def planar_robot() -> spacebot.SpaceRobot:
    return spacebot.load_robot(root="planar")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20260713)


SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"
"""The repository's scripts/ folder."""


def load_script(name: str) -> ModuleType:
    """``scripts/<name>.py`` imported as module ``name`` (registered in ``sys.modules``: dataclasses look it up)."""
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def random_state(robot: spacebot.SpaceRobot, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A random configuration near the experiment's (joints within ±0.6 rad) and a random velocity."""
    q = pin.integrate(robot.model, robot.initial_configuration(), rng.uniform(-0.6, 0.6, robot.model.nv))
    v = rng.uniform(-0.5, 0.5, robot.model.nv)
    return q, v


def require_compiled() -> None:
    """Skip unless the compiled engine is built; in CI (``CI`` set) a missing build is a failure."""
    from spacebot.sim.engine import BUILD_HINT, compiled_available

    if compiled_available():
        return
    message = f"the compiled engine is not built: {BUILD_HINT}"
    if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
        pytest.fail(message)
    pytest.skip(message)


ENGINE_TOLERANCE = 1e-9
"""Largest norm-wise relative difference allowed between the engines' logs in any array (engine.log_differences)."""


def assert_engines_agree(compiled: spacebot.Trial, python: spacebot.Trial, label: str) -> None:
    """The compiled and the Python log agree in every array to :data:`ENGINE_TOLERANCE`; prints the worst."""
    from spacebot.sim.engine import log_differences
    from spacebot.sim.trial import ARRAY_FIELDS

    differences = log_differences(compiled, python)
    assert set(differences) == set(ARRAY_FIELDS)
    worst = max(differences, key=differences.__getitem__)
    print(f"{label}: max relative difference {differences[worst]:.2e} ({worst})")
    assert differences[worst] <= ENGINE_TOLERANCE, differences


def synthetic_meta(t_f_s: float, mode_frequency_hz: float | None, **fields: Any) -> spacebot.TrialMeta:
    """A :class:`spacebot.TrialMeta` for made-up logs: a config whose motion lasts ``t_f_s`` (eq. 22),
    the appendage mode, and any other fields as given."""
    from spacebot.sim.config import TrajectoryConfig

    config = spacebot.TrialConfig(trajectory=TrajectoryConfig(duration_s=t_f_s))
    return spacebot.TrialMeta(config=config, mode_frequency_hz=mode_frequency_hz, **fields)


def synthetic_trial_log(t: np.ndarray, *, meta: spacebot.TrialMeta, **signals: np.ndarray) -> spacebot.Trial:
    """A :class:`spacebot.Trial` of the paper's robot from made-up signals (metrics and plot tests).

    The arrays no metric or plot reads (q, v, τ_m, momentum) default to zeros of the right shape.
    """
    from spacebot.sim.trial import Trial

    n = len(t)
    defaults = {"q": np.zeros((n, 11)), "v": np.zeros((n, 10)), "tau_m": np.zeros((n, 3)), "momentum": np.zeros((n, 6))}
    names = ("root", "arm_1", "arm_2", "arm_3", "appendage")
    return Trial(t=t, **{**defaults, **signals}, joint_names=names, meta=meta)


def one_error_line(err: str) -> str:
    """The single ``spacebot: error:`` line of ``err``; fails on a traceback or several errors."""
    assert "Traceback" not in err, err
    errors = [line for line in err.splitlines() if line.startswith("spacebot: error:")]
    assert len(errors) == 1, err
    return errors[0]


def forbid_simulation(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make any trial run fail the test: the check under test must come before the simulation."""

    def run_trial(*args: Any, **kwargs: Any) -> spacebot.Trial:
        raise AssertionError("a trial ran before the bad input was refused")

    monkeypatch.setattr("spacebot.sim.run.run_trial", run_trial)
