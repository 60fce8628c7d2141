"""The closed loop's linearisation (spacebot stability) against what is known: eq. (15)'s damping on the ideal
one-joint plant, the growth and the decay of a simulated trial, and the plant's own integration."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from spacebot.analysis.stability import (
    PeriodMap,
    at_rest,
    closed_loop_stability,
    linearise,
    modes_at_rest,
    noise_free_setup,
)
from spacebot.apps.cli import main
from spacebot.dynamics import coupled_dynamics
from spacebot.sim.config import TrialConfig, robot_config, with_overrides
from spacebot.sim.plant import LinearFlow, Plant


def _eq15(config: TrialConfig, q: np.ndarray, robot_D_c: float) -> tuple[float, float]:
    """(frequency [Hz], damping ratio) of Ĥ_f φ̈ + (D_c + D_f) φ̇ + K_f φ = 0 at the configuration q."""
    s = noise_free_setup(config)
    robot = s.robot
    H_f = coupled_dynamics(robot, q, np.zeros(robot.model.nv)).H_hat_f[0, 0]
    K, D = robot.stiffness[0], robot.damping[0] + robot_D_c
    omega_n = math.sqrt(K / H_f)
    zeta = D / (2.0 * math.sqrt(K * H_f))
    return omega_n * math.sqrt(1.0 - zeta**2) / (2.0 * math.pi), zeta


@pytest.mark.parametrize("D_c", [0.005, 0.02, 0.05])
def test_ideal_one_joint_loop_has_eq15s_damping(D_c: float) -> None:
    """The plant is the model, the servo ideal, the true φ̇_f fed back, eq. (17) alone with D_q = 0: eq. (14) makes
    the appendage eq. (15), Ĥ_f φ̈_f + (D_c + D_f) φ̇_f + K_f φ_f = 0. The linearised loop's appendage mode has its
    frequency and damping ratio to 1 % (the 2 ms sampling and the servo's hold are the rest)."""
    config = with_overrides(
        TrialConfig(),
        {"controller.kind": "suppression", "controller.D_c": D_c, "controller.D_q": 0.0, "controller.feedback": "true"},
    )
    q = noise_free_setup(config).plant.q.copy()
    point = modes_at_rest(config, q)
    appendage = [m for m in point.modes if m.name.startswith("appendage")]
    assert len(appendage) == 1, point.modes
    frequency, zeta = _eq15(config, q, D_c)
    assert appendage[0].frequency_hz == pytest.approx(frequency, rel=0.01)
    assert appendage[0].damping_ratio == pytest.approx(zeta, rel=0.01)
    assert point.spectral_radius < 1.0


def _mode_amplitude_growth(config: TrialConfig, seconds: float) -> tuple[float, float, float]:
    """Simulate the loop of ``config`` at rest at its initial pose after a small kick of its least damped mode's
    part, the noise off; return (the analysis's Re s of that mode, the simulated growth rate of its envelope, the
    mode's frequency). The kick: every appendage joint at 1e-4 rad, which excites every beam mode."""
    s = noise_free_setup(config)
    q = s.plant.q.copy()
    point = modes_at_rest(config, q)
    least = point.least_damped
    omega_n = 2.0 * math.pi * least.frequency_hz / math.sqrt(1.0 - least.damping_ratio**2)
    predicted = -least.damping_ratio * omega_n
    at_rest(s, q)
    loop = PeriodMap(s, s.n_rows - 1)
    x = loop.state()
    x[loop.blocks["pose"]][s.robot.app_v] = 1e-4  # a tangent of the revolute appendage joints: their angles
    steps = round(seconds / config.control_period_s)
    root = np.zeros(steps)
    for k in range(steps):
        x = loop.step(x)
        root[k] = x[loop.blocks["pose"]][s.robot.app_v] @ s.robot.stiffness_matrix[0]  # the root's spring moment
    # the least damped mode's band: a narrow FFT band around its frequency, then the envelope's log-slope
    t = np.arange(steps) * config.control_period_s
    spectrum = np.fft.rfft(root)
    freqs = np.fft.rfftfreq(steps, config.control_period_s)
    band = np.abs(freqs - least.frequency_hz) < 1.0
    analytic = np.fft.irfft(np.where(band, spectrum, 0.0) * 2.0, n=steps) + 1j * np.fft.irfft(
        np.where(band, -1j * spectrum, 0.0) * 2.0, n=steps
    )
    envelope = np.abs(analytic)
    keep = (t > 0.2 * seconds) & (t < 0.8 * seconds)  # away from the band-pass's edges
    slope = np.polyfit(t[keep], np.log(envelope[keep]), 1)[0]
    return predicted, float(slope), least.frequency_hz


@pytest.mark.slow
@pytest.mark.parametrize(
    ("cutoff_hz", "grows"),
    [(5.0, True), (2.0, False)],
    ids=["spillover into mode 2 grows", "the lower cutoff decays"],
)
def test_simulated_growth_and_decay_match_the_least_damped_mode(cutoff_hz: float, grows: bool) -> None:
    """On the beam plant the least damped closed-loop mode is the beam's second (12 Hz): with eq. (19)'s 5 Hz
    cutoff the loop feeds it back with a phase that makes it grow, with 2 Hz it decays. The simulated loop from a
    small kick shows that mode growing or decaying at the rate Re s the analysis gives, to 15 %."""
    config = with_overrides(
        robot_config("paper"),
        {"estimator.cutoff_hz": cutoff_hz, "controller.null_space": "paper", "duration_s": 4.0},
    )
    predicted, simulated, frequency = _mode_amplitude_growth(config, 8.0)
    assert 11.0 < frequency < 13.0
    assert (predicted > 0.0) == grows and (simulated > 0.0) == grows
    assert simulated == pytest.approx(predicted, rel=0.15)


def _plant_period_modes(plant: Plant) -> list[tuple[float, float]]:
    """(frequency [Hz], damping ratio) of every oscillatory mode of the plant's one-period map, the arm commanded
    to rest (the velocity loop holding it), by central differences."""
    model, q0 = plant.model, plant.q.copy()
    nv, n_arm = model.nv, plant.robot.n_arm

    def step(x: np.ndarray) -> np.ndarray:
        plant.q, plant.v, plant.servo_integral = (
            pin.integrate(model, q0, x[:nv]),
            x[nv : 2 * nv].copy(),
            x[2 * nv :].copy(),
        )
        plant.step(np.zeros(n_arm))
        return np.concatenate([pin.difference(model, q0, plant.q), plant.v, plant.servo_integral])

    n = 2 * nv + n_arm
    A = np.zeros((n, n))
    for j in range(n):
        dx = np.zeros(n)
        dx[j] = 1e-7
        A[:, j] = (step(dx) - step(-dx)) / 2e-7
    s = np.log(np.linalg.eigvals(A).astype(complex)) / plant.dt
    s = s[s.imag > 1.0]
    return sorted((float(v.imag / (2 * math.pi)), float(-v.real / abs(v))) for v in s)


@pytest.mark.slow
@pytest.mark.parametrize(("n_joints", "ratio"), [(4, 0.002), (4, 0.02), (8, 0.002)])
def test_plant_integration_keeps_every_modes_damping(n_joints: int, ratio: float) -> None:
    """The plant's own integration (one step of RK4 with the chain's fast modes exact per 2 ms) against the same
    plant integrated in 2 µs steps of plain RK4: below the control rate's Nyquist frequency (250 Hz) every mode of
    the free-floating robot, its arm held by the velocity loop, keeps its damping ratio to 10 % of itself; and plain
    RK4 at one step per period would not (its own damping of the beam's fourth mode, 77 Hz, is 0.6 %: more than
    10 % of any of these ratios, more than the whole of the lightest)."""
    config = with_overrides(
        robot_config("paper"), {"plant.beam_joints": n_joints, "plant.beam_damping_ratio": ratio, "duration_s": 0.01}
    )
    s = noise_free_setup(config)
    coarse = _plant_period_modes(s.plant)
    plain = Plant(s.robot, config.servo, config.control_period_s, substeps=1000)
    n = s.robot.n_app
    h = config.control_period_s / 1000
    kinematic = np.block([[np.eye(n), h * np.eye(n)], [np.zeros((n, n)), np.eye(n)]])  # u' = (φ̇, 0) alone: RK4
    plain.flow = LinearFlow(
        kinematic, np.block([[np.eye(n), 0.5 * h * np.eye(n)], [np.zeros((n, n)), np.eye(n)]]), np.zeros((n, 2 * n))
    )
    fine = _plant_period_modes(plain)
    assert len(coarse) == len(fine)
    below = [(c, f) for c, f in zip(coarse, fine, strict=True) if f[0] < 250.0]
    assert len(below) >= n_joints - (1 if n_joints == 8 else 0)
    for (f_c, z_c), (f_f, z_f) in below:
        assert f_c == pytest.approx(f_f, rel=1e-3)
        assert abs(z_c - z_f) <= 0.1 * z_f, (f_f, z_c, z_f)
    one_step = Plant(s.robot, config.servo, config.control_period_s, substeps=1)
    one_step.flow = LinearFlow(
        np.block([[np.eye(n), config.control_period_s * np.eye(n)], [np.zeros((n, n)), np.eye(n)]]),
        np.block([[np.eye(n), 0.5 * config.control_period_s * np.eye(n)], [np.zeros((n, n)), np.eye(n)]]),
        np.zeros((n, 2 * n)),
    )
    rk4 = _plant_period_modes(one_step)
    worst = max(abs(z_r - z_f) / z_f for (_, z_r), (f_f, z_f) in zip(rk4, fine, strict=True) if 60.0 < f_f < 100.0)
    assert worst > (1.0 if ratio < 0.005 else 0.1)


def test_stability_command_prints_every_mode_and_writes_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`spacebot stability` on a short trial: the table at both operating points, the verdict, and the JSON's keys."""
    out = tmp_path / "stability.json"
    assert main(["stability", "--duration", "4", "--set", "estimator.cutoff_hz=2", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert text.count("<- least damped") == 2 and "end of the move (t = 3 s" in text and "at rest (t = 4 s" in text
    assert "least damping ratio" in text and "law: eq. (18)" in text
    doc = json.loads(out.read_text())
    assert {"modes", "least_damping_ratio", "spectral_radius", "operating_points"} <= set(doc)
    assert all({"frequency_hz", "damping_ratio", "magnitude"} <= set(m) for m in doc["modes"])
    assert doc["least_damping_ratio"] == min(m["damping_ratio"] for m in doc["modes"])
    assert (doc["least_damping_ratio"] > 0) == (doc["spectral_radius"] < 1)


def test_linearisation_is_the_map_to_first_order() -> None:
    """A check of the finite differences: F(x0 + δ) − F(x0) against A δ for a random small δ, to 1e-4 of |A δ|."""
    config = with_overrides(robot_config("paper"), {"duration_s": 4.0, "estimator.cutoff_hz": 2.0})
    s = noise_free_setup(config)
    at_rest(s, s.plant.q.copy())
    A, loop = linearise(s, s.n_rows - 1)
    x0 = loop.state()
    f0 = loop.step(x0)
    rng = np.random.default_rng(7)
    delta = 1e-6 * rng.standard_normal(loop.size) * np.maximum(np.abs(x0), 1.0)
    np.testing.assert_allclose(loop.step(x0 + delta) - f0, A @ delta, atol=1e-4 * np.linalg.norm(A @ delta))


def test_closed_loop_stability_has_both_operating_points() -> None:
    result = closed_loop_stability(with_overrides(robot_config("paper"), {"duration_s": 4.0}))
    assert [p.label for p in result.points] == ["end of the move", "at rest"]
    assert [p.t_s for p in result.points] == [3.0, 4.0]
    assert result.least_damping_ratio == min(p.least_damped.damping_ratio for p in result.points)
