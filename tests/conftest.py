"""Shared fixtures: the paper's robot on both roots, random states stepped on the manifold, the scripts as modules."""

from __future__ import annotations

import importlib.util
import math
import os
import struct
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


ROOT = Path(__file__).resolve().parent.parent
"""The repository's root folder."""
SCRIPTS = ROOT / "scripts"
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


# The synthetic trials of the paper's experiment: their period, length, mode, t_f and appendage length.
DT = 0.002
N = 5001  # 10 s at 2 ms
F_MODE = 0.8
T_F = 3.0
L_F = 0.3


def damped(t: np.ndarray, zeta: float, f_hz: float = F_MODE) -> np.ndarray:
    """x = e^{−ζωt} sin(ω_d t): zero at t = 0, unit initial slope scale."""
    w = 2 * math.pi * f_hz
    return np.exp(-zeta * w * t) * np.sin(w * math.sqrt(1 - zeta**2) * t)


def synthetic_trial(
    *,
    position_amplitude_m: float,
    tip_amplitude_m: float,
    tip_zeta: float,
    yaw_amplitude_rad: float,
    arm_rate_after_radps: float,
    estimator_lag_samples: int = 5,
    n: int = N,
    meta: spacebot.TrialMeta | None = None,
) -> spacebot.Trial:
    """A trial with every field filled: x_e = x_e^d + a decaying oscillation, a damped tip, a drifting
    and vibrating base, an arm that moves during the motion (and after t_f at the given rate)."""
    t = np.arange(n) * DT
    from spacebot.sim.trajectory import QuinticProfile

    profile = QuinticProfile(distance_m=0.2, duration_s=T_F)
    start = np.array([0.3, 0.1, 0.0])
    x_des = profile.position(t, start)
    xdot_des = profile.velocity(t)
    w = 2 * math.pi * F_MODE
    err = position_amplitude_m * np.exp(-0.1 * t) * np.sin(w * t)
    derr = position_amplitude_m * np.exp(-0.1 * t) * (w * np.cos(w * t) - 0.1 * np.sin(w * t))
    x_e = x_des + np.column_stack([err, 0.5 * err, np.zeros(n)])
    xdot_e = xdot_des + np.column_stack([derr, 0.5 * derr, np.zeros(n)])

    tip = tip_amplitude_m * damped(t, tip_zeta)
    phi_f = (tip / L_F)[:, None]
    phidot_f = np.gradient(phi_f[:, 0], DT)[:, None]
    lag = estimator_lag_samples
    phidot_f_est = np.concatenate([np.zeros(lag), phidot_f[: n - lag, 0]])[:, None]

    yaw = 0.002 * t + yaw_amplitude_rad * damped(t, tip_zeta)
    base_attitude = np.column_stack([np.zeros(n), np.zeros(n), yaw])

    moving = np.clip(t / T_F, 0, 1)
    phi_m = np.radians([90.0, -45.0, -45.0]) + np.outer(moving, [0.3, -0.5, 0.2])
    phidot_m = np.outer((t < T_F) / T_F, [0.3, -0.5, 0.2])
    after = t >= T_F
    phidot_m[after, 2] = arm_rate_after_radps * math.sqrt(2) * np.sin(w * t[after])
    phi_m[:, 2] += np.cumsum(phidot_m[:, 2] * after) * DT
    return synthetic_trial_log(
        t,
        x_e=x_e,
        x_e_des=x_des,
        xdot_e=xdot_e,
        xdot_e_des=xdot_des,
        phi_m=phi_m,
        phidot_m=phidot_m,
        phi_f=phi_f,
        phidot_f=phidot_f,
        phi_f_est=phi_f.copy(),
        phidot_f_est=phidot_f_est,
        tau_ft=0.556 * phi_f,
        tip_deflection=tip[:, None],
        base_attitude=base_attitude,
        qdot_m_cmd=phidot_m.copy(),
        meta=synthetic_meta(T_F, F_MODE) if meta is None else meta,
    )


def rigid_trial() -> spacebot.Trial:
    """Experiment (i): larger end-point errors, a lightly damped appendage, the arm stops at t_f."""
    return synthetic_trial(
        position_amplitude_m=5e-3, tip_amplitude_m=0.02, tip_zeta=0.005, yaw_amplitude_rad=0.01, arm_rate_after_radps=0
    )


def simultaneous_trial() -> spacebot.Trial:
    """Experiment (ii): smaller errors, a well damped appendage, the arm keeps moving after t_f."""
    return synthetic_trial(
        position_amplitude_m=5e-4, tip_amplitude_m=0.02, tip_zeta=0.1, yaw_amplitude_rad=0.01, arm_rate_after_radps=0.02
    )


def png_size(path: Path) -> tuple[int, int]:
    """Width and height of a PNG file, read from its header."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    width, height = struct.unpack(">II", data[16:24])
    return width, height
