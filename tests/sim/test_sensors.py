"""Sensor models: ideal pass-through, noise statistics, quantisation, the fixed random stream, the encoder
rate differenced from the quantised angles, the offsets' random walk, and the compiled read against its twin."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal

from spacebot.errors import ParameterError
from spacebot.model.params import PAPER_ROBOT
from spacebot.sim.sensors import (
    CHANNELS,
    SENSOR_PRESETS,
    ChannelNoise,
    SensorParams,
    SensorReadings,
    SensorSuite,
    noise_columns,
    preset,
    read_width,
)
from tests.conftest import require_compiled

DT = 0.002
READING_OF = {
    "encoder_angle": "phi_m",
    "encoder_rate": "phidot_m",
    "gyro_angle": "base_attitude",
    "gyro_rate": "base_rate",
    "ft_torque": "tau_ft",
}


def random_truth(rng: np.random.Generator, n_arm: int = 3, n_app: int = 1) -> tuple[np.ndarray, ...]:
    return (
        rng.uniform(-2.0, 2.0, n_arm),
        rng.uniform(-1.0, 1.0, n_arm),
        rng.uniform(-0.5, 0.5, 3),
        rng.uniform(-0.3, 0.3, 3),
        rng.uniform(-0.05, 0.05, n_app),
    )


def readings_tuple(r: SensorReadings) -> tuple[np.ndarray, ...]:
    return (r.phi_m, r.phidot_m, r.base_attitude, r.base_rate, r.tau_ft)


def test_ideal_preset_returns_inputs_exactly(rng: np.random.Generator) -> None:
    assert preset("ideal") == SensorParams()
    suite = SensorSuite(preset("ideal"), seed=3)
    for _ in range(5):
        truth = random_truth(rng, n_arm=3, n_app=2)
        out = readings_tuple(suite.read(*truth))
        for got, want in zip(out, truth, strict=True):
            assert got.dtype == np.float64
            assert np.array_equal(got, want)
            assert got is not want and not np.shares_memory(got, want)


def test_noise_statistics_match_std_and_offset(rng: np.random.Generator) -> None:
    stds = dict(zip(CHANNELS, (2e-3, 3e-2, 1e-4, 5e-4, 1.5e-3), strict=True))
    offsets = dict(zip(CHANNELS, (-0.01, 0.2, 3e-4, -2e-4, 0.01), strict=True))
    params = SensorParams(**{c: ChannelNoise(std=stds[c], offset=offsets[c]) for c in CHANNELS})
    suite = SensorSuite(params, seed=11)
    truth = random_truth(rng, n_arm=6, n_app=6)
    n_reads = 3000
    errors: dict[str, list[np.ndarray]] = {c: [] for c in CHANNELS}
    for _ in range(n_reads):
        r = suite.read(*truth)
        for c, value in zip(CHANNELS, truth, strict=True):
            errors[c].append(getattr(r, READING_OF[c]) - value)
    for c in CHANNELS:
        e = np.concatenate(errors[c])
        n = e.size
        assert abs(e.mean() - offsets[c]) < 4.0 * stds[c] / math.sqrt(n), c
        assert abs(e.std(ddof=1) - stds[c]) < 4.0 * stds[c] / math.sqrt(2.0 * n), c


def test_quantisation_puts_readings_on_the_grid(rng: np.random.Generator) -> None:
    q = 2.0 * math.pi / 16384.0
    params = SensorParams(
        encoder_angle=ChannelNoise(quantum=q),
        ft_torque=ChannelNoise(std=1.5e-3, offset=0.01, quantum=1.0 / 8000.0),
    )
    suite = SensorSuite(params, seed=5)
    for _ in range(50):
        truth = random_truth(rng, n_arm=4, n_app=3)
        r = suite.read(*truth)
        counts = r.phi_m / q
        np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-9)
        assert np.all(np.abs(r.phi_m - truth[0]) <= q / 2 * (1 + 1e-12))  # noise-free: nearest grid point
        ticks = r.tau_ft * 8000.0
        np.testing.assert_allclose(ticks, np.round(ticks), rtol=0, atol=1e-9)
        assert np.array_equal(r.phidot_m, truth[1])  # unquantised channels untouched


def test_same_seed_same_stream_different_seed_different(rng: np.random.Generator) -> None:
    truths = [random_truth(rng) for _ in range(20)]

    def stream(seed: int) -> np.ndarray:
        suite = SensorSuite(preset("lab"), seed=seed)
        return np.concatenate([np.concatenate(readings_tuple(suite.read(*t))) for t in truths])

    assert np.array_equal(stream(7), stream(7))
    assert not np.array_equal(stream(7), stream(8))


def test_draw_order_matches_documented_reference(rng: np.random.Generator) -> None:
    """A plain reference: one standard_normal(n) per channel with std > 0, then one per channel with
    drift > 0 (the walk's increments, × drift √Δt), in the documented order; the walks summed read by read."""
    params = SensorParams(
        encoder_angle=ChannelNoise(std=1e-3),
        encoder_rate=ChannelNoise(drift_per_sqrt_s=0.5),  # std 0: no white draw, but a walk
        gyro_angle=ChannelNoise(std=2e-4, offset=1e-3),
        gyro_rate=ChannelNoise(std=3e-4, drift_per_sqrt_s=0.1),
        ft_torque=ChannelNoise(std=1.5e-3, offset=0.01, drift_per_sqrt_s=2e-3),
    )
    seed = 42
    suite = SensorSuite(params, seed=seed, control_period_s=DT)
    reference = np.random.default_rng(seed)
    walks = {c: 0.0 for c in CHANNELS}
    for _ in range(10):
        truth = random_truth(rng, n_arm=3, n_app=2)
        got = readings_tuple(suite.read(*truth))
        white = {}
        for c, value in zip(CHANNELS, truth, strict=True):
            ch: ChannelNoise = getattr(params, c)
            white[c] = ch.std * reference.standard_normal(value.shape) if ch.std > 0 else 0.0
        for c, value in zip(CHANNELS, truth, strict=True):
            ch = getattr(params, c)
            if ch.drift_per_sqrt_s > 0:
                walks[c] = walks[c] + ch.drift_per_sqrt_s * math.sqrt(DT) * reference.standard_normal(value.shape)
        for c, value, out in zip(CHANNELS, truth, got, strict=True):
            ch = getattr(params, c)
            np.testing.assert_allclose(out, value + ch.offset + white[c] + walks[c], rtol=0, atol=1e-14)


def test_seed_none_is_random() -> None:
    truth = (np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(1))
    a = SensorSuite(preset("lab"), seed=None).read(*truth)
    b = SensorSuite(preset("lab"), seed=None).read(*truth)
    assert not np.array_equal(a.base_rate, b.base_rate)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"std": -1e-3}, "std"),
        ({"std": math.inf}, "std"),
        ({"quantum": -1e-4}, "quantum"),
        ({"quantum": math.nan}, "quantum"),
        ({"offset": math.nan}, "offset"),
        ({"offset": -math.inf}, "offset"),
        ({"drift_per_sqrt_s": -1e-4}, "drift_per_sqrt_s"),
        ({"drift_per_sqrt_s": math.inf}, "drift_per_sqrt_s"),
    ],
)
def test_bad_channel_raises_naming_the_field(kwargs: dict[str, float], field: str) -> None:
    with pytest.raises(ParameterError, match=field):
        ChannelNoise(**kwargs)


def test_sensor_params_rejects_non_channel() -> None:
    with pytest.raises(ParameterError, match="ft_torque"):
        SensorParams(ft_torque=1.5e-3)  # type: ignore[arg-type]


def test_unknown_preset_lists_valid_names() -> None:
    with pytest.raises(ParameterError, match="ideal") as info:
        preset("flight")
    for name in SENSOR_PRESETS:
        assert name in str(info.value)
    assert preset("lab") is SENSOR_PRESETS["lab"]


def test_lab_preset_is_plausible() -> None:
    """Lab F/T noise: visible on φ_f but well under the ~0.1 rad deflections of the 0.8 Hz mode."""
    lab = preset("lab")
    k_f = PAPER_ROBOT.appendage.stiffness_nm_per_rad
    assert lab.ft_torque.std / k_f < 0.01
    assert lab.ft_torque.std / k_f > 1e-4  # not ideal in disguise
    assert 0 < lab.ft_torque.offset / k_f < 0.05  # the paper's F/T "offset error"
    assert lab.ft_torque.drift_per_sqrt_s > 0  # the zero drifts: over a 10 s trial by less than the offset
    assert lab.ft_torque.drift_per_sqrt_s * math.sqrt(10.0) < lab.ft_torque.offset
    # a motor-side encoder behind the gear: 2000 counts a motor turn, 100 motor turns a joint turn
    assert lab.encoder_angle.quantum == pytest.approx(2.0 * math.pi / 200_000.0)
    assert lab.encoder_rate_window > 0 and lab.encoder_rate.is_ideal  # the rate is the angles' difference
    assert preset("servicer").encoder_rate_window > 0 and preset("servicer").encoder_rate.is_ideal
    assert not any(getattr(lab, c).is_ideal for c in CHANNELS if c != "encoder_rate")
    assert all(getattr(preset("ideal"), c).is_ideal for c in CHANNELS) and preset("ideal").is_ideal
    assert not lab.is_ideal


def test_noise_table_holds_the_reads_stream(rng: np.random.Generator) -> None:
    """The table drawn up front gives, read by read, exactly what reading without it would draw."""
    params = SensorParams(
        encoder_angle=ChannelNoise(std=1e-3, quantum=1e-3),
        encoder_rate=ChannelNoise(),  # std 0: draws nothing, zero columns
        gyro_angle=ChannelNoise(std=2e-4, offset=1e-3, drift_per_sqrt_s=1e-3),
        gyro_rate=ChannelNoise(std=3e-4),
        ft_torque=ChannelNoise(std=1.5e-3, offset=0.01, quantum=1.0 / 8000.0, drift_per_sqrt_s=5e-3),
        encoder_rate_window=3,  # the rate differenced from the angles: the suite's state must follow the table
    )
    n_arm, n_app, n_reads = 3, 2, 40
    table = SensorSuite(params, seed=9, control_period_s=DT).noise_table(n_reads, n_arm, n_app)
    assert table.shape == (n_reads, 2 * read_width(n_arm, n_app))
    columns = noise_columns(n_arm, n_app)
    assert list(columns) == [*CHANNELS, *(f"{c}_drift" for c in CHANNELS)]
    for zero in ("encoder_rate", "encoder_angle_drift", "encoder_rate_drift", "gyro_rate_drift"):
        assert np.all(table[:, columns[zero]] == 0.0), zero
    ft = table[:, columns["ft_torque"]]
    assert 0.5 * 1.5e-3 < ft.std() < 2.0 * 1.5e-3  # scaled by the channel's std
    ft_steps = table[:, columns["ft_torque_drift"]]
    assert 0.5 * 5e-3 * math.sqrt(DT) < ft_steps.std() < 2.0 * 5e-3 * math.sqrt(DT)  # by drift √Δt
    lazy = SensorSuite(params, seed=9, control_period_s=DT)
    tabled = SensorSuite(params, seed=123, control_period_s=DT)  # its own generator is never used with a table
    for k in range(n_reads):
        truth = random_truth(rng, n_arm=n_arm, n_app=n_app)
        want = readings_tuple(lazy.read(*truth))
        got = readings_tuple(tabled.read(*truth, noise=table[k]))
        for g, w in zip(got, want, strict=True):
            np.testing.assert_array_equal(g, w)


def test_a_noise_row_of_the_wrong_width_is_refused() -> None:
    suite = SensorSuite(preset("lab"))
    row = suite.noise_table(1, 3, 1)[0]
    with pytest.raises(ParameterError, match=r"noise row has 9 values for a read of 13 \(noise_table's width is 26\)"):
        suite.read(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(1), noise=row[:9])


@pytest.mark.parametrize("window", [-1, 2.0, True])
def test_bad_rate_window_raises_naming_the_field(window: object) -> None:
    with pytest.raises(ParameterError, match="encoder_rate_window"):
        SensorParams(encoder_rate_window=window)  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------------------
# The encoder rate differenced from the quantised angles


def _rates(params: SensorParams, angles: np.ndarray, true_rates: np.ndarray | None = None) -> np.ndarray:
    """The φ̇_m readings of successive reads of ``angles`` (n_reads × n_arm), the other channels at zero."""
    suite = SensorSuite(params, seed=1, control_period_s=DT)
    rates = np.zeros_like(true_rates) if true_rates is not None else np.zeros_like(angles)
    zeros3, ft = np.zeros(3), np.zeros(1)
    for k, phi in enumerate(angles):
        v = true_rates[k] if true_rates is not None else np.zeros(len(phi))
        rates[k] = suite.read(phi, v, zeros3, zeros3, ft).phidot_m
    return rates


@pytest.mark.parametrize("window", [1, 4, 8])
def test_differenced_rate_of_a_ramp_is_within_a_quantum_over_the_window(window: int, rng: np.random.Generator) -> None:
    """A constant rate v: each quantised angle is within q/2 of the truth, so once the window holds the
    ramp the reading is within q / (N Δt) of v, and over many reads its mean converges on v."""
    q = 2.0 * math.pi / 200_000.0
    params = SensorParams(encoder_angle=ChannelNoise(quantum=q), encoder_rate_window=window)
    v = rng.uniform(-0.5, 0.5, 4)
    n = 2000
    t = np.arange(n) * DT
    angles = rng.uniform(-1.0, 1.0, 4) + np.outer(t, v)
    rates = _rates(params, angles, np.tile(v, (n, 1)))
    error = rates[window:] - v  # the first N reads difference over the first reading
    bound = q / (window * DT)
    assert np.abs(error).max() <= bound * (1.0 + 1e-9)
    assert np.abs(error).max() > 0.3 * bound  # the quantum shows: not the true rate passed through
    assert np.all(np.abs(error.mean(axis=0)) < 0.05 * bound)  # quantisation errors telescope


def test_differenced_rate_is_its_transfer_function_and_delay() -> None:
    """Unquantised angles through the reader are the FIR (1 − z^−N) / (N Δt) of scipy.signal, started
    from a window filled with the first reading; its group delay is N/2 periods, and a sinusoid comes
    out as scipy.signal.freqz's gain and phase of that filter say."""
    window = 5
    b = np.zeros(window + 1)
    b[0], b[-1] = 1.0 / (window * DT), -1.0 / (window * DT)
    params = SensorParams(encoder_rate_window=window)
    n = 600
    t = np.arange(n) * DT
    freq_hz = 3.0
    omega = 2.0 * math.pi * freq_hz
    angles = np.column_stack([0.3 * np.sin(omega * t) + 0.1, 0.05 * t**2 - 0.2])
    got = _rates(params, angles)
    padded = np.vstack([np.tile(angles[0], (window, 1)), angles])  # the window before the first read
    want = scipy.signal.lfilter(b, [1.0], padded, axis=0)[window:]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert np.all(got[0] == 0.0)  # the first read has no history: zero

    w = np.array([0.05, 0.2, 0.5]) * math.pi  # rad/sample, away from the filter's zeros
    _, delay = scipy.signal.group_delay((b, [1.0]), w=w)
    np.testing.assert_allclose(delay, window / 2.0, rtol=1e-9)
    _, h = scipy.signal.freqz(b, [1.0], worN=[omega * DT])
    steady = t >= window * DT
    expected = 0.3 * np.imag(h[0] * np.exp(1j * omega * t[steady]))  # the response to 0.3 sin(ωt)
    np.testing.assert_allclose(got[steady, 0], expected, rtol=0, atol=1e-9)
    # that is the true rate late by N Δt / 2, with the moving average's gain sin(x)/x, x = ω N Δt / 2
    x = omega * window * DT / 2.0
    late = 0.3 * omega * math.sin(x) / x * np.cos(omega * (t[steady] - window * DT / 2.0))
    np.testing.assert_allclose(got[steady, 0], late, rtol=0, atol=1e-9)
    # a parabola's derivative is read exactly at the window's middle: 0.1 (t − N Δt / 2)
    np.testing.assert_allclose(got[steady, 1], 0.1 * (t[steady] - window * DT / 2.0), rtol=0, atol=1e-12)


def test_differenced_rate_at_rest_is_exactly_zero(rng: np.random.Generator) -> None:
    """An arm at rest reads exactly zero rate, whatever the true-rate argument (it is not used), and the
    white-noise channel it replaces would not."""
    q = 2.0 * math.pi / 16384.0
    angles = np.tile(rng.uniform(-2.0, 2.0, 3), (50, 1))
    noisy_rate = np.tile(rng.uniform(-1.0, 1.0, 3), (50, 1))
    differenced = SensorParams(encoder_angle=ChannelNoise(quantum=q), encoder_rate_window=4)
    assert np.all(_rates(differenced, angles, noisy_rate) == 0.0)
    white = SensorParams(encoder_angle=ChannelNoise(quantum=q), encoder_rate=ChannelNoise(std=0.01))
    assert np.all(_rates(white, angles, 0.0 * noisy_rate) != 0.0)


def test_reset_starts_the_window_and_the_walks_again(rng: np.random.Generator) -> None:
    params = SensorParams(
        encoder_angle=ChannelNoise(quantum=1e-4),
        ft_torque=ChannelNoise(std=1e-3, drift_per_sqrt_s=1e-2),
        encoder_rate_window=3,
    )
    suite = SensorSuite(params, seed=4, control_period_s=DT)
    table = suite.noise_table(12, 3, 1)
    truths = [random_truth(rng, n_arm=3, n_app=1) for _ in range(12)]
    first = [readings_tuple(suite.read(*truth, noise=table[k])) for k, truth in enumerate(truths)]
    suite.reset()
    again = [readings_tuple(suite.read(*truth, noise=table[k])) for k, truth in enumerate(truths)]
    for a, b in zip(first, again, strict=True):
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
    with pytest.raises(ParameterError, match="reset"):
        suite.read(*random_truth(rng, n_arm=2, n_app=1))


# --------------------------------------------------------------------------------------------------
# The offsets' random walk


def test_drift_variance_grows_linearly_in_time() -> None:
    """Var b_k = (k + 1) Δt drift² over many independent walks (one F/T value each, seeded), each
    within four standard errors of a sample variance, √(2 / (n − 1)); and the walks' increments are
    uncorrelated with the previous ones (a random walk, not a ramp)."""
    drift, n_walks, n_reads = 2e-3, 2000, 400
    params = SensorParams(ft_torque=ChannelNoise(drift_per_sqrt_s=drift))
    suite = SensorSuite(params, seed=2026, control_period_s=DT)
    table = suite.noise_table(n_reads, 1, n_walks)
    zeros = np.zeros(1), np.zeros(1), np.zeros(3), np.zeros(3), np.zeros(n_walks)
    walks = np.array([suite.read(*zeros, noise=row).tau_ft for row in table])  # the reading is the walk alone
    tolerance = 4.0 * math.sqrt(2.0 / (n_walks - 1))
    for k in (0, 49, 199, 399):
        expected = (k + 1) * DT * drift**2
        assert abs(walks[k].var() / expected - 1.0) < tolerance, k
    steps = np.diff(walks, axis=0)
    lag1 = float(np.mean(steps[1:] * steps[:-1]) / np.mean(steps**2))
    assert abs(lag1) < 4.0 / math.sqrt(steps[1:].size)


# --------------------------------------------------------------------------------------------------
# The compiled read against this module's


@pytest.mark.parametrize("name", ["lab", "servicer", "ideal"])
def test_compiled_sensor_read_equals_python(name: str, rng: np.random.Generator) -> None:
    """The C++ read (``_core.twins.Sensors``) of the spec the loop gets equals :meth:`SensorSuite.read`
    read by read, window, walks and quantisation included, and its motion-capture read :meth:`SensorSuite.mocap_read`."""
    require_compiled()
    from spacebot.sim.engine import _channel, load_core

    core = load_core()
    n_arm, n_ft, n_reads = 3, 2, 200
    params = preset(name)
    python = SensorSuite(params, seed=5, control_period_s=DT)
    table = python.noise_table(n_reads, n_arm, n_ft)
    columns = noise_columns(n_arm, n_ft)
    mocap = python.mocap_table(n_reads)
    spec = core.SensorSpec(
        mocap_position=_channel(core, params.mocap.position, mocap.noise[:, :3], np.zeros((0, 0))),
        mocap_attitude=_channel(core, params.mocap.attitude, mocap.noise[:, 3:], np.zeros((0, 0))),
        mocap_source=mocap.source.tolist(),
        **{
            c: _channel(core, getattr(params, c), table[:, columns[c]], table[:, columns[f"{c}_drift"]])
            for c in CHANNELS
        },
        encoder_rate_window=params.encoder_rate_window,
    )
    cpp = core.twins.Sensors(spec, n_reads, n_arm, n_ft, DT)
    phi = rng.uniform(-1.0, 1.0, n_arm) + np.cumsum(rng.uniform(-1e-3, 1e-3, (n_reads, n_arm)), axis=0)
    for k in range(n_reads):
        truth = (
            phi[k],
            rng.uniform(-1, 1, n_arm),
            rng.uniform(-0.5, 0.5, 3),
            np.zeros(3),
            rng.uniform(-0.1, 0.1, n_ft),
        )
        want = python.read(*truth, noise=table[k])
        got = cpp.read(k, truth[0], truth[1], truth[2], truth[4])
        for g, w in zip(got, (want.phi_m, want.phidot_m, want.base_attitude, want.tau_ft), strict=True):
            np.testing.assert_array_equal(g, w)
        pose = rng.uniform(-1, 1, 3), rng.uniform(-0.5, 0.5, 3)
        for g, w in zip(cpp.mocap(k, *pose), python.mocap_read(*pose, mocap.noise[k]), strict=True):
            np.testing.assert_array_equal(g, w)
