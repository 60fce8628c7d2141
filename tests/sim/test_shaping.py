"""Input shaping (``controller.kind = "shaped"``): the ZV and ZVD shapers, the shaped profile, the trial."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import spacebot
from spacebot.dynamics import coupled_dynamics, mode_frequency_hz
from spacebot.errors import ParameterError
from spacebot.model.registry import beam_robot
from spacebot.sim.build import build_trial
from spacebot.sim.config import TrialConfig, robot_config, with_overrides
from spacebot.sim.run import run_trial
from spacebot.sim.shaping import ShapedProfile, Shaper, mode_damping_ratio, shaper_for, zv, zvd
from spacebot.sim.trajectory import QuinticProfile
from tests.conftest import assert_engines_agree, require_compiled

MODES = [(0.6, 0.0), (0.8, 0.05), (1.3, 0.2)]
"""(f [Hz], ζ) design points."""
Design = Callable[[float, float], Shaper]


@pytest.mark.parametrize("make", [zv, zvd])
@pytest.mark.parametrize(("f", "zeta"), MODES)
def test_amplitudes_positive_sum_to_one_and_cancel_the_mode(make: Design, f: float, zeta: float) -> None:
    s = make(f, zeta)
    assert all(a > 0 for a in s.amplitudes) and math.fsum(s.amplitudes) == pytest.approx(1.0, abs=1e-14)
    assert s.times_s[0] == 0.0
    t_d = 1.0 / (f * math.sqrt(1 - zeta**2))
    assert s.duration_s == pytest.approx(t_d / 2 if make is zv else t_d, rel=1e-14)
    assert s.residual(f, zeta) < 1e-12
    assert s.residual(1.3 * f, zeta) > 1e-3  # not zero everywhere
    # a single impulse leaves all of the vibration
    assert Shaper((0.0,), (1.0,), "zv", f, zeta).residual(1.7 * f, zeta) == pytest.approx(1.0)


@pytest.mark.parametrize(("f", "zeta"), MODES)
def test_zvd_is_flat_in_frequency_zv_is_not(f: float, zeta: float) -> None:
    """dV/dω = 0 at the design point for ZVD: the one-sided differences (V(f ± h) − V(f)) / h shrink with h
    (V ~ h²); ZV's tend to a non-zero slope (V ~ |h|)."""
    for make, flat in ((zvd, True), (zv, False)):
        s = make(f, zeta)
        for sign in (1.0, -1.0):
            slopes = [(s.residual(f + sign * h, zeta) - s.residual(f, zeta)) / h for h in (1e-3 * f, 1e-4 * f)]
            if flat:
                assert abs(slopes[1]) < 0.2 * abs(slopes[0]) and abs(slopes[1]) * f < 1e-3
            else:
                assert slopes[1] == pytest.approx(slopes[0], rel=0.05) and abs(slopes[1]) * f > 0.5


def test_zvd_is_robust_to_a_20_percent_frequency_error() -> None:
    """Singer & Seering's figure: at ±20 % ZVD leaves well under ZV's residual (about 0.1 against 0.3)."""
    f, zeta = 0.7, 0.01
    for ratio in (0.8, 1.2):
        v_zv, v_zvd = zv(f, zeta).residual(ratio * f, zeta), zvd(f, zeta).residual(ratio * f, zeta)
        assert v_zvd < 0.5 * v_zv and v_zvd < 0.11


def test_damped_oscillator_driven_by_the_shaped_profile_is_left_at_rest() -> None:
    """m ẍ + c ẋ + k x = −m a(t): a mode carried by the end point. After the shaped move ends the mode holds
    (near) no vibration; after the unshaped quintic ends it rings."""
    f, zeta = 0.9, 0.03
    omega = 2 * math.pi * f
    base = QuinticProfile(distance_m=0.2, duration_s=1.7)

    def residual_amplitude(profile: QuinticProfile | ShapedProfile) -> float:
        t_end = profile.duration_s
        sol = solve_ivp(
            lambda t, y: [y[1], -2 * zeta * omega * y[1] - omega**2 * y[0] - float(profile.acceleration(t))],
            (0.0, t_end),
            [0.0, 0.0],
            rtol=1e-11,
            atol=1e-13,
            max_step=0.005,
        )
        x, xdot = sol.y[:, -1]
        return math.hypot(x, (xdot + zeta * omega * x) / (omega * math.sqrt(1 - zeta**2)))  # the free decay's amplitude

    unshaped = residual_amplitude(base)
    assert unshaped > 1e-3  # the quintic alone rings (about 6 mm here)
    for make in (zv, zvd):
        assert residual_amplitude(ShapedProfile(base, make(f, zeta))) < 1e-5 * unshaped


@pytest.mark.parametrize("make", [zv, zvd])
def test_shaped_profile_is_consistent_and_reaches_the_goal(make: Design) -> None:
    base = QuinticProfile(distance_m=0.2, duration_s=3.0, direction=(0.0, 1.0, 0.0))
    p = ShapedProfile(base, make(0.8, 0.05))
    assert p.duration_s == pytest.approx(3.0 + p.shaper.duration_s)
    assert p.distance(0.0) == 0.0 and p.distance(-1.0) == 0.0
    assert p.distance(p.duration_s) == pytest.approx(0.2, abs=1e-15)
    assert p.distance(p.duration_s + 5) == pytest.approx(0.2, abs=1e-15)
    assert p.speed(p.duration_s) == 0.0 and p.speed(p.duration_s + 1) == 0.0
    assert float(p.distance(3.0)) < 0.2 - 1e-3  # still moving at t_f
    t = np.linspace(0.01, p.duration_s - 0.01, 400)
    h = 1e-6
    np.testing.assert_allclose((p.distance(t + h) - p.distance(t - h)) / (2 * h), p.speed(t), atol=1e-8)
    np.testing.assert_allclose((p.speed(t + h) - p.speed(t - h)) / (2 * h), p.acceleration(t), atol=1e-6)
    np.testing.assert_allclose(p.position(t, np.ones(3)), np.ones(3) + np.outer(p.distance(t), [0, 1, 0]))
    np.testing.assert_allclose(p.velocity(t)[:, 1], p.speed(t))
    assert np.all(p.speed(t) >= 0.0)  # positive impulses: no overshoot of a rest-to-rest quintic


def test_mode_damping_ratio_of_one_joint_and_of_a_chain(robot: spacebot.SpaceRobot) -> None:
    """One joint: D_f / (2 √(K_f Ĥ_f)). A chain (the beam plant's): the lowest mode's eigenvalue λ of the
    first-order system Ĥ_f φ̈ + D φ̇ + K φ = 0 has ζ = −Re λ / |λ| (the beam's damping is modal on a fixed base
    and light, so the modal ratio of the undamped mode is that mode's decay)."""
    q = robot.initial_configuration()
    H_f = coupled_dynamics(robot, q, np.zeros(robot.model.nv)).H_hat_f[0, 0]
    expected = robot.damping[0] / (2 * math.sqrt(robot.stiffness[0] * H_f))
    assert mode_damping_ratio(robot, q) == pytest.approx(expected, rel=1e-12)
    assert 0.0 < expected < 1.0
    beam = beam_robot(3)
    qb = beam.initial_configuration()
    M = coupled_dynamics(beam, qb, np.zeros(beam.model.nv)).H_hat_f
    n = beam.n_app
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ beam.stiffness_matrix, -Minv @ beam.damping_matrix]])
    lam = np.linalg.eigvals(A)
    slowest = lam[np.argmin(np.abs(lam))]
    assert abs(slowest) / (2 * math.pi) == pytest.approx(mode_frequency_hz(beam, qb), rel=1e-6)
    assert mode_damping_ratio(beam, qb) == pytest.approx(-slowest.real / abs(slowest), rel=1e-6)


def test_trial_uses_the_shaper_of_the_believed_model(robot: spacebot.SpaceRobot) -> None:
    """build_trial's profile is the quintic convolved with shaper_for's shaper, tuned on the model with
    model error; the desired-velocity table is that profile's; the controller's model is the locked one."""
    config = with_overrides(
        robot_config("paper"),
        {"duration_s": 1.0, "controller.kind": "shaped", "model_error.appendage_mass": 0.2},
    )
    s = build_trial(config, robot)
    shaper = shaper_for(config, robot)
    assert isinstance(s.log.profile, ShapedProfile) and s.log.profile.shaper == shaper
    assert shaper is not None and shaper.kind == "zvd"
    assert shaper_for(config) == shaper  # the config's robot, loaded
    believed = robot.perturbed(appendage_mass=0.2)
    assert shaper.frequency_hz == pytest.approx(mode_frequency_hz(believed, believed.initial_configuration()))
    assert shaper.frequency_hz < mode_frequency_hz(robot, robot.initial_configuration())  # heavier: slower
    dt = config.control_period_s
    t = np.arange(s.n_rows) * dt
    np.testing.assert_allclose(s.xdot_des_next[:, 0], s.log.profile.speed(t + dt), rtol=0, atol=0)
    assert s.controller.model_robot.n_app == 0
    assert shaper_for(with_overrides(config, {"controller.kind": "rigid"}), robot) is None
    zv_shaper = shaper_for(with_overrides(config, {"controller.shaper": "zv"}), robot)
    assert zv_shaper is not None and zv_shaper.duration_s == pytest.approx(shaper.duration_s / 2)
    assert "t_f + " in shaper.describe(config.trajectory.duration_s)


def test_shaping_cancels_the_mode_of_a_small_move(robot: spacebot.SpaceRobot) -> None:
    """The idealised trial (plant = the controller's model, ideal servo and sensors), a 2 cm move: nearly
    linear, so the shaped eq. (25) leaves the appendage (near) at rest after the shaped move ends, the
    unshaped one does not. (On the 20 cm move the coupling's dependence on the arm's configuration
    is no longer small and the shapers cancel only part of it.)"""
    config = with_overrides(
        TrialConfig(), {"duration_s": 5.0, "trajectory.distance_m": 0.02, "trajectory.duration_s": 2.0}
    )

    def ringing(kind: str, shaper: str = "zvd") -> float:
        tr = run_trial(with_overrides(config, {"controller.kind": kind, "controller.shaper": shaper}), robot=robot)
        last = tr.t >= 3.5  # after the ZVD move's end (t_f + 1.29 s)
        return float(np.sqrt(np.mean(np.square(tr.phi_f[last]))))

    rigid = ringing("rigid")
    assert rigid > 1e-4
    assert ringing("shaped", "zvd") < 0.02 * rigid and ringing("shaped", "zv") < 0.02 * rigid


def test_shaped_compiled_equals_python(robot: spacebot.SpaceRobot) -> None:
    """The default experiment (beam plant, velocity-loop servo, lab sensors), kind = shaped: both engines."""
    require_compiled()
    config = with_overrides(robot_config("paper"), {"duration_s": 1.5, "controller.kind": "shaped"})
    python = run_trial(config, engine="python", robot=robot)
    compiled = run_trial(config, engine="compiled", robot=robot)
    assert compiled.meta.engine == "compiled"
    assert_engines_agree(compiled, python, "shaped")
    assert np.ptp(python.phi_m, axis=0).max() > 1e-3


def test_config_validation() -> None:
    config = with_overrides(TrialConfig(), {"controller.kind": "shaped", "controller.shaper": "zv"})
    assert (config.controller.kind, config.controller.shaper) == ("shaped", "zv")
    assert TrialConfig().controller.shaper == "zvd"
    with pytest.raises(ParameterError, match=r"controller\.shaper.*did you mean 'zvd'"):
        with_overrides(TrialConfig(), {"controller.shaper": "ZVD"})
    with pytest.raises(ParameterError, match=r"controller\.kind.*did you mean 'shaped'"):
        with_overrides(TrialConfig(), {"controller.kind": "shapd"})
    for f, zeta in ((0.0, 0.1), (-1.0, 0.1), (math.nan, 0.1), (1.0, 1.0), (1.0, -0.1)):
        with pytest.raises(ParameterError):
            zvd(f, zeta)
    with pytest.raises(ParameterError, match="sum to 1"):
        Shaper((0.0, 1.0), (0.5, 0.6), "zv", 1.0, 0.0)
    with pytest.raises(ParameterError, match="start at 0"):
        Shaper((0.1, 1.0), (0.5, 0.5), "zv", 1.0, 0.0)
