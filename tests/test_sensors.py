"""Sensor models: ideal pass-through, noise statistics, quantisation, the fixed random stream."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spacebot.errors import ParameterError
from spacebot.model.params import PAPER_ROBOT
from spacebot.sim.sensors import (
    SENSOR_PRESETS,
    ChannelNoise,
    SensorParams,
    SensorReadings,
    SensorSuite,
    noise_columns,
    preset,
)

CHANNELS = ("encoder_angle", "encoder_rate", "gyro_angle", "gyro_rate", "ft_torque")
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
    """A plain reference: one standard_normal(n) per channel with std > 0, in the documented order."""
    params = SensorParams(
        encoder_angle=ChannelNoise(std=1e-3),
        encoder_rate=ChannelNoise(),  # std 0: draws nothing
        gyro_angle=ChannelNoise(std=2e-4, offset=1e-3),
        gyro_rate=ChannelNoise(std=3e-4),
        ft_torque=ChannelNoise(std=1.5e-3, offset=0.01),
    )
    seed = 42
    suite = SensorSuite(params, seed=seed)
    reference = np.random.default_rng(seed)
    for _ in range(10):
        truth = random_truth(rng, n_arm=3, n_app=2)
        got = readings_tuple(suite.read(*truth))
        for c, value, out in zip(CHANNELS, truth, got, strict=True):
            ch: ChannelNoise = getattr(params, c)
            want = value + ch.offset
            if ch.std > 0:
                want = want + ch.std * reference.standard_normal(value.shape)
            np.testing.assert_array_equal(out, want)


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
    assert lab.encoder_angle.quantum == pytest.approx(2.0 * math.pi / 16384.0)
    assert not any(getattr(lab, c).is_ideal for c in CHANNELS)
    assert all(getattr(preset("ideal"), c).is_ideal for c in CHANNELS)


def test_noise_table_holds_the_reads_stream(rng: np.random.Generator) -> None:
    """The table drawn up front gives, read by read, exactly what reading without it would draw."""
    params = SensorParams(
        encoder_angle=ChannelNoise(std=1e-3, quantum=1e-3),
        encoder_rate=ChannelNoise(),  # std 0: draws nothing, zero columns
        gyro_angle=ChannelNoise(std=2e-4, offset=1e-3),
        gyro_rate=ChannelNoise(std=3e-4),
        ft_torque=ChannelNoise(std=1.5e-3, offset=0.01, quantum=1.0 / 8000.0),
    )
    n_arm, n_app, n_reads = 3, 2, 40
    table = SensorSuite(params, seed=9).noise_table(n_reads, n_arm, n_app)
    assert table.shape == (n_reads, 2 * n_arm + 6 + n_app)
    columns = noise_columns(n_arm, n_app)
    assert list(columns) == list(CHANNELS)
    assert np.all(table[:, columns["encoder_rate"]] == 0.0)
    ft = table[:, columns["ft_torque"]]
    assert 0.5 * 1.5e-3 < ft.std() < 2.0 * 1.5e-3  # scaled by the channel's std
    lazy = SensorSuite(params, seed=9)
    tabled = SensorSuite(params, seed=123)  # its own generator is never used with a table
    for k in range(n_reads):
        truth = random_truth(rng, n_arm=n_arm, n_app=n_app)
        want = readings_tuple(lazy.read(*truth))
        got = readings_tuple(tabled.read(*truth, noise=table[k]))
        for g, w in zip(got, want, strict=True):
            np.testing.assert_array_equal(g, w)


def test_a_noise_row_of_the_wrong_width_is_refused() -> None:
    suite = SensorSuite(preset("lab"))
    row = suite.noise_table(1, 3, 1)[0]
    with pytest.raises(ParameterError, match="noise row has 9 values for a read of 13"):
        suite.read(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(1), noise=row[:9])
