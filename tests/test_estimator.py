"""Eq. (19) and the filtered derivative: sinusoid tracking, Butterworth identity, the delay/noise trade-off."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from spacebot.errors import ParameterError, StateError
from spacebot.estimator import AppendageEstimator, low_pass_coefficients
from spacebot.model.params import PAPER_ROBOT
from spacebot.sim.sensors import SensorSuite, preset

DT = 0.002  # the paper's 2 ms control loop
K_F = PAPER_ROBOT.appendage.stiffness_nm_per_rad
F_MODE = 0.8  # Hz, the appendage mode


def run(estimator: AppendageEstimator, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Feed a (n_steps, n_app) torque history; return the (φ_f, φ̇_f) histories."""
    out = [estimator.update(row) for row in tau]
    return np.array([o[0] for o in out]), np.array([o[1] for o in out])


@pytest.mark.parametrize(("order", "cutoff_hz"), [(2, 5.0), (2, 10.0), (2, 20.0), (1, 20.0)])
def test_sinusoid_rate_is_the_derivative_shifted_by_the_group_delay(order: int, cutoff_hz: float) -> None:
    amplitude = 0.08
    w = 2 * math.pi * F_MODE
    t = np.arange(2500) * DT
    est = AppendageEstimator(np.array([K_F]), DT, cutoff_hz, order)
    phi_hat, rate = run(est, (K_F * amplitude * np.sin(w * t))[:, None])
    np.testing.assert_allclose(phi_hat[:, 0], amplitude * np.sin(w * t), rtol=0, atol=1e-15)  # eq. (19)

    settled = t >= 1.0
    delay = est.group_delay_s(F_MODE)
    expected = amplitude * w * np.cos(w * (t - delay))
    error = np.abs(rate[settled, 0] - expected[settled]).max()
    assert error < 0.02 * amplitude * w

    # the amplitude gain at f, from a least-squares fit of the settled output
    basis = np.column_stack([np.sin(w * t[settled]), np.cos(w * t[settled])])
    coef, *_ = np.linalg.lstsq(basis, rate[settled, 0], rcond=None)
    gain = math.hypot(*coef) / (amplitude * w)
    assert gain == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("cutoff_hz", [0.5, 2.0, 5.0, 20.0, 100.0, 240.0])
def test_coefficients_match_scipy_butterworth(order: int, cutoff_hz: float) -> None:
    b, a = low_pass_coefficients(cutoff_hz, DT, order)
    b_ref, a_ref = signal.butter(order, cutoff_hz, btype="low", analog=False, fs=1 / DT)
    assert a[0] == 1.0
    np.testing.assert_allclose(b, b_ref, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(a, a_ref, rtol=1e-10, atol=1e-14)
    f = np.linspace(0.0, 0.999 * 0.5 / DT, 512)
    _, h = signal.freqz(b, a, worN=f, fs=1 / DT)
    _, h_ref = signal.freqz(b_ref, a_ref, worN=f, fs=1 / DT)
    np.testing.assert_allclose(h, h_ref, rtol=0, atol=1e-9)
    assert b.sum() / a.sum() == pytest.approx(1.0, abs=1e-9)  # DC gain (a.sum() ~ 1e-5 at 0.5 Hz: round-off)
    _, h_c = signal.freqz(b, a, worN=[cutoff_hz], fs=1 / DT)
    assert abs(h_c[0]) == pytest.approx(1 / math.sqrt(2), abs=1e-12)  # pre-warped: -3 dB exactly at f_c


def test_matches_slow_reference_on_an_arbitrary_signal(rng: np.random.Generator) -> None:
    """The fast update against lfilter on the backward difference (zero rate at the first sample)."""
    k = np.array([K_F, 1.7])
    tau = np.cumsum(rng.normal(0.0, 1e-3, (600, 2)), axis=0) + 0.02
    for order in (1, 2):
        est = AppendageEstimator(k, DT, 7.0, order)
        phi_hat, rate = run(est, tau)
        phi = tau / k
        diff = np.vstack([np.zeros((1, 2)), np.diff(phi, axis=0) / DT])
        np.testing.assert_allclose(rate, signal.lfilter(est.b, est.a, diff, axis=0), rtol=0, atol=1e-12)
        np.testing.assert_allclose(phi_hat, phi, rtol=1e-15)


@pytest.mark.parametrize("order", [1, 2])
def test_constant_input_gives_zero_rate_from_the_first_sample(order: int) -> None:
    est = AppendageEstimator(np.array([K_F, 2.0]), DT, 5.0, order)
    tau = np.array([0.01, -0.3])  # e.g. the F/T offset plus a static deflection
    for _ in range(50):
        phi, rate = est.update(tau)
        assert np.array_equal(rate, np.zeros(2))
        np.testing.assert_allclose(phi, tau / np.array([K_F, 2.0]), rtol=1e-15)
    est.reset()  # after a reset a new constant level is again the steady state
    for _ in range(5):
        assert np.array_equal(est.update(np.array([0.05, 0.1]))[1], np.zeros(2))


def test_reset_forgets_the_state() -> None:
    est = AppendageEstimator(np.array([K_F]), DT, 5.0)
    first = run(est, np.linspace(0.0, 0.05, 40)[:, None])[1]
    est.reset()
    again = run(est, np.linspace(0.0, 0.05, 40)[:, None])[1]
    assert np.array_equal(first, again)
    assert np.abs(first).max() > 0.1  # the ramp did move the estimate


def test_outputs_do_not_alias_the_state() -> None:
    est = AppendageEstimator(np.array([K_F]), DT, 5.0)
    phi, rate = est.update(np.array([0.01]))
    phi[:] = 100.0
    rate[:] = 100.0
    assert np.array_equal(est.update(np.array([0.01]))[1], [0.0])


@pytest.mark.parametrize("order", [1, 2])
def test_group_delay_matches_scipy_and_the_phase_slope(order: int) -> None:
    est = AppendageEstimator(np.array([K_F]), DT, 5.0, order)
    f = np.array([0.0, 0.3, 0.8, 3.0, 20.0, 120.0])
    _, gd = signal.group_delay((est.b, est.a), w=f, fs=1 / DT)
    got = np.array([est.group_delay_s(x) for x in f])
    np.testing.assert_allclose(got, gd * DT + DT / 2, rtol=1e-9)
    # independent check: −dθ/dω of the full path (1 − z⁻¹)/Δt · b/a, by central differences
    b_full = np.convolve([1.0, -1.0], est.b) / DT
    h = 1e-4
    for x in (0.8, 3.0, 20.0):
        _, hz = signal.freqz(b_full, est.a, worN=[x - h, x + h], fs=1 / DT)
        slope = -(np.unwrap(np.angle(hz))[1] - np.unwrap(np.angle(hz))[0]) / (2 * math.pi * 2 * h)
        assert est.group_delay_s(x) == pytest.approx(slope, rel=1e-6)
    # order 2 well below the cutoff: √2 / ω_c plus half a sample
    if order == 2:
        assert est.group_delay_s(0.0) == pytest.approx(math.sqrt(2) / (2 * math.pi * 5.0) + DT / 2, rel=0.01)


def test_noise_and_delay_trade_off_monotonically(capsys: pytest.CaptureFixture[str]) -> None:
    """Lab F/T noise (with offset and quantisation) on a still appendage: lower cutoff, less noise, more delay."""
    suite = SensorSuite(preset("lab"), seed=1)
    n = 5000
    tau = np.array(
        [suite.read(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(1)).tau_ft for _ in range(n)]
    )
    cutoffs = [2.0, 5.0, 10.0, 20.0]
    rows = []
    for fc in cutoffs:
        est = AppendageEstimator(np.array([K_F]), DT, fc)
        phi_hat, rate = run(est, tau)
        # analytic output std of white noise: σ_φ √(Σ h²), h the impulse response of (1 − z⁻¹)/Δt · b/a
        impulse = signal.lfilter(np.convolve([1.0, -1.0], est.b) / DT, est.a, np.eye(1, 4000)[0])
        sigma_phi = preset("lab").ft_torque.std / K_F
        rows.append((fc, est.group_delay_s(F_MODE), rate[500:, 0].std(), sigma_phi * math.sqrt(np.sum(impulse**2))))
        assert phi_hat[:, 0].std() == pytest.approx(sigma_phi, rel=0.05)
        assert phi_hat[:, 0].mean() == pytest.approx(preset("lab").ft_torque.offset / K_F, rel=0.05)
        assert abs(rate[500:, 0].mean()) < 0.2 * rate[500:, 0].std()  # the offset does not reach φ̇_f
    with capsys.disabled():
        print("\n cutoff [Hz]  delay at 0.8 Hz [ms]  φ̇_f noise std [rad/s]  (white-noise theory)")
        for fc, delay, std, theory in rows:
            print(f"   {fc:5.1f}        {delay * 1e3:7.2f}              {std:.4f}             ({theory:.4f})")
    delays = np.array([r[1] for r in rows])
    stds = np.array([r[2] for r in rows])
    assert np.all(np.diff(delays) < 0)  # delay grows as the cutoff falls
    assert np.all(np.diff(stds) > 0)  # noise falls as the cutoff falls
    for _, _, std, theory in rows:
        assert std == pytest.approx(theory, rel=0.15)


def test_vector_input_is_elementwise() -> None:
    k = np.array([K_F, 1.3])
    t = np.arange(800) * DT
    phi = np.column_stack([0.05 * np.sin(2 * math.pi * 0.8 * t), 0.02 * np.cos(2 * math.pi * 2.1 * t) + 0.01])
    both = run(AppendageEstimator(k, DT, 8.0), phi * k)
    for j in range(2):
        single = run(AppendageEstimator(k[j : j + 1], DT, 8.0), phi[:, j : j + 1] * k[j])
        np.testing.assert_array_equal(both[0][:, j], single[0][:, 0])
        np.testing.assert_array_equal(both[1][:, j], single[1][:, 0])


def test_scalar_stiffness_is_one_joint() -> None:
    est = AppendageEstimator(K_F, DT, 5.0)  # type: ignore[arg-type]
    assert est.update(np.array([0.0556]))[0] == pytest.approx([0.1])


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"stiffness_nm_per_rad": np.array([0.556, 0.0])}, "stiffness"),
        ({"stiffness_nm_per_rad": np.array([-1.0])}, "stiffness"),
        ({"stiffness_nm_per_rad": np.array([math.nan])}, "stiffness"),
        ({"stiffness_nm_per_rad": np.array([])}, "stiffness"),
        ({"stiffness_nm_per_rad": np.ones((2, 2))}, "stiffness"),
        ({"control_period_s": 0.0}, "control_period_s"),
        ({"control_period_s": -DT}, "control_period_s"),
        ({"cutoff_hz": 0.0}, "cutoff_hz"),
        ({"cutoff_hz": -5.0}, "cutoff_hz"),
        ({"cutoff_hz": 250.0}, "Nyquist"),
        ({"cutoff_hz": math.inf}, "cutoff_hz"),
        ({"order": 3}, "order"),
        ({"order": 0}, "order"),
    ],
)
def test_bad_arguments_raise(kwargs: dict[str, object], word: str) -> None:
    args: dict[str, object] = {"stiffness_nm_per_rad": np.array([K_F]), "control_period_s": DT, "cutoff_hz": 5.0}
    args.update(kwargs)
    with pytest.raises(ParameterError, match=word):
        AppendageEstimator(**args)  # type: ignore[arg-type]


def test_bad_calls_raise() -> None:
    est = AppendageEstimator(np.array([K_F, 1.0]), DT, 5.0)
    with pytest.raises(StateError, match="shape"):
        est.update(np.array([0.1]))
    for f in (-1.0, 250.0, math.nan):
        with pytest.raises(ParameterError, match="frequency_hz"):
            est.group_delay_s(f)
    with pytest.raises(ParameterError, match="order"):
        low_pass_coefficients(5.0, DT, 4)
