"""Sensor models sampled at the 500 Hz control instants: arm encoders, base gyroscope, F/T sensor.

Every channel is the true value plus three imperfections (:class:`ChannelNoise`)::

    reading = value + offset + std * N(0, 1)          then, when quantum > 0,
    reading = quantum * round(reading / quantum)      (numpy rounding: half to even)

**Random stream.** A :class:`SensorSuite` owns one ``np.random.default_rng(seed)`` (PCG64). Each
read draws ``standard_normal(n)`` once per channel whose ``std > 0``, in this fixed order (channels
with ``std == 0`` draw nothing):

1. encoder angle (n_arm), 2. encoder rate (n_arm), 3. gyro angle (3), 4. gyro rate (3), 5. F/T (n_app).

A trial draws the whole table up front with :meth:`SensorSuite.noise_table`: one row per read,
columns in the order above (:func:`noise_columns`), each draw already scaled by its channel's
``std`` and zero for noise-free channels. The table consumes the generator read by read in that
order, so it holds exactly the draws that successive :meth:`SensorSuite.read` calls would make;
both loop engines (Python and compiled) take their noise from the same table, and the same seed
gives the same readings in either. No engine reimplements the generator.

**F/T sensor convention.** The sensor sits between the base and the appendage and measures the
reaction torque the appendage exerts on the base about the virtual joint's axis::

    τ_ft = K_f φ_f + D_f φ̇_f   (= −τ_f of eq. 5)

so that eq. (19), φ_f = τ_ft / K_f, holds with the paper's sign. The caller passes this true
torque; the sensor only adds its imperfections.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

from spacebot.errors import ParameterError


@dataclass(frozen=True)
class ChannelNoise:
    """The imperfections of one sensor channel, all in the channel's own units (rad, rad/s, N m).

    Attributes:
        std: standard deviation of the additive white Gaussian noise, >= 0.
        offset: constant bias added to every reading.
        quantum: quantisation step (resolution) of the reading, >= 0; 0 means no quantisation.
    """

    std: float = 0.0
    offset: float = 0.0
    quantum: float = 0.0

    def __post_init__(self) -> None:
        for name in ("std", "offset", "quantum"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ParameterError(f"ChannelNoise.{name} must be finite, got {value}")
        if self.std < 0.0:
            raise ParameterError(f"ChannelNoise.std must be >= 0, got {self.std}")
        if self.quantum < 0.0:
            raise ParameterError(f"ChannelNoise.quantum must be >= 0 (0 = no quantisation), got {self.quantum}")

    @property
    def is_ideal(self) -> bool:
        """True when the channel returns its input unchanged."""
        return self.std == 0.0 and self.offset == 0.0 and self.quantum == 0.0


@dataclass(frozen=True)
class SensorParams:
    """The imperfections of every channel; the default is ideal (noise-free) sensors.

    Attributes:
        encoder_angle: arm joint angles φ_m [rad].
        encoder_rate: arm joint rates φ̇_m [rad/s].
        gyro_angle: base attitude, roll-pitch-yaw [rad].
        gyro_rate: base angular velocity [rad/s].
        ft_torque: F/T sensor torque about each virtual joint axis, τ_ft [N m].
    """

    encoder_angle: ChannelNoise = ChannelNoise()
    encoder_rate: ChannelNoise = ChannelNoise()
    gyro_angle: ChannelNoise = ChannelNoise()
    gyro_rate: ChannelNoise = ChannelNoise()
    ft_torque: ChannelNoise = ChannelNoise()

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, ChannelNoise):
                raise ParameterError(f"SensorParams.{f.name} must be a ChannelNoise, got {type(value).__name__}")


_ENCODER_QUANTUM_RAD = 2.0 * math.pi / 16384.0
"""A 4096-line encoder read in x4 quadrature: 16384 counts per revolution, 3.83e-4 rad."""

SENSOR_PRESETS: dict[str, SensorParams] = {
    "ideal": SensorParams(),
    "lab": SensorParams(
        encoder_angle=ChannelNoise(quantum=_ENCODER_QUANTUM_RAD),
        encoder_rate=ChannelNoise(std=0.01),
        gyro_angle=ChannelNoise(std=1e-4),
        gyro_rate=ChannelNoise(std=1e-4),
        ft_torque=ChannelNoise(std=1.5e-3, offset=0.01, quantum=1.0 / 8000.0),
    ),
    "servicer": SensorParams(
        encoder_angle=ChannelNoise(quantum=2.0 * math.pi / 2**20),
        encoder_rate=ChannelNoise(std=2e-4),
        gyro_angle=ChannelNoise(std=2e-5),
        gyro_rate=ChannelNoise(std=5e-6),
        ft_torque=ChannelNoise(std=2e-5, offset=2e-4, quantum=1e-6),
    ),
}
"""Named sensor sets.

``"ideal"``: every channel returns the true value.

``"lab"``: plausible values for the small air-bed robot of the paper (assumed, not from the paper):

- encoder angle: 4096-line encoders read in x4 quadrature, quantum 2π/16384 = 3.83e-4 rad, no noise.
- encoder rate: std 0.01 rad/s. Differencing that quantised angle at 500 Hz gives
  √2 · (q/√12) / Δt = 0.078 rad/s; servo drives average the count over ~8 periods (16 ms), which
  brings it to ≈ 0.01 rad/s, applied as continuous (unquantised) white noise.
- gyro: a fibre-optic gyro; angle random walk ~3.5e-6 rad/s/√Hz over a 250 Hz band gives
  ≈ 6e-5 rad/s, rounded up to a rate std of 1e-4 rad/s; the attitude output std is 1e-4 rad
  (no drift modelled).
- F/T: an ATI Mini40-class sensor: torque resolution 1/8000 N m (the quantum), raw torque noise
  std 1.5e-3 N m and a 0.01 N m offset (the paper: the F/T sensor "often has offset error").
  With K_f = 0.556 N m/rad that is 2.7e-3 rad of φ_f noise and an 0.018 rad offset, against
  deflections up to ~0.1 rad of the 0.8 Hz mode: visible, not swamping. Differentiated raw at
  500 Hz it would be √2 · 2.7e-3 / 2 ms ≈ 1.9 rad/s of φ̇_f noise, hence the low-pass in
  :mod:`spacebot.estimator`.

``"servicer"``: plausible flight-grade values for the orbital servicers of :mod:`spacebot.model.orbit`
(assumed). The ``lab`` F/T sensor does not suit them: the arm's motion loads a 300 kg bus's panel
roots with moments of ~1e-3 N m, as small as that sensor's noise.

- encoders: 20-bit absolute encoders on the joints' output side (space arms use them: no
  homing after a power cycle), quantum 2π/2²⁰ = 6.0e-6 rad; the rate differenced at 500 Hz and
  averaged over 8 periods like ``lab``'s, √2 · (q/√12) / 16 ms ≈ 1.5e-4 rad/s, rounded up to a
  std of 2e-4 rad/s. (``lab``'s 0.01 rad/s passes straight into eq. (17)'s φ̇_m and shakes the
  panels more than the motion does.)
- gyro: a navigation-grade gyro (angle random walk ~1e-3 deg/√h, 2.9e-7 rad/√s, over a 250 Hz
  band ≈ 4.6e-6 rad/s, rounded up to a rate std of 5e-6 rad/s); attitude from the star tracker
  blended with it, std 2e-5 rad (4 arcsec).
- panel-root moment: strain-gauge bridges on each panel's yoke read by a 24-bit ADC at 500 Hz,
  range ±1 N m: noise std 2e-5 N m (2e-5 of the range), quantum 1e-6 N m, offset 2e-4 N m (the
  bridge's thermal zero drift). With the root joints' K ≈ 315 N m/rad that is 6e-8 rad of noise
  against deflections of ~4e-6 rad.
"""

SENSOR_PRESET_NAMES: tuple[str, ...] = tuple(SENSOR_PRESETS)
"""The names of :data:`SENSOR_PRESETS`, for the config's and the CLI's choices."""


def preset(name: str) -> SensorParams:
    """The sensor set called ``name`` in :data:`SENSOR_PRESETS`."""
    try:
        return SENSOR_PRESETS[name]
    except KeyError:
        raise ParameterError(
            f"unknown sensor preset {name!r}; choose one of {', '.join(sorted(SENSOR_PRESETS))}"
        ) from None


class SensorReadings(NamedTuple):
    """What the controller sees at one control instant (an immutable record of arrays).

    Attributes:
        phi_m: arm joint angles from the encoders, (n_arm,) [rad].
        phidot_m: arm joint rates from the encoders, (n_arm,) [rad/s].
        base_attitude: base roll-pitch-yaw from the gyroscope, (3,) [rad].
        base_rate: base angular velocity from the gyroscope, (3,) [rad/s].
        tau_ft: F/T torque about each virtual joint axis, τ_ft = K_f φ_f + D_f φ̇_f, (n_app,) [N m].
    """

    phi_m: np.ndarray
    phidot_m: np.ndarray
    base_attitude: np.ndarray
    base_rate: np.ndarray
    tau_ft: np.ndarray


_Channel = tuple[float, float, float]


@functools.lru_cache(maxsize=16)
def noise_columns(n_arm: int, n_app: int) -> Mapping[str, slice]:
    """The columns of each channel in a noise table row (see :meth:`SensorSuite.noise_table`), in draw order."""
    widths = {"encoder_angle": n_arm, "encoder_rate": n_arm, "gyro_angle": 3, "gyro_rate": 3, "ft_torque": n_app}
    out, start = {}, 0
    for name, width in widths.items():
        out[name] = slice(start, start + width)
        start += width
    return MappingProxyType(out)


class ColumnImperfections(NamedTuple):
    """The offset of every column of a read and the quanta of the quantised ones (:func:`noise_columns`).

    Attributes:
        offset: each column's offset [channel units].
        grid: the columns whose quantum is > 0.
        quantum: their quanta [channel units], one per entry of ``grid``.
    """

    offset: np.ndarray
    grid: np.ndarray
    quantum: np.ndarray


class SensorSuite:
    """All the robot's sensors, with one random generator drawn in the documented fixed order."""

    def __init__(self, params: SensorParams, seed: int | None = 0) -> None:
        self.params = params
        self._rng = np.random.default_rng(seed)
        self._channels: tuple[_Channel, ...] = tuple(
            (c.std, c.offset, c.quantum)
            for c in (params.encoder_angle, params.encoder_rate, params.gyro_angle, params.gyro_rate, params.ft_torque)
        )
        self._imperfections: dict[tuple[int, int], ColumnImperfections] = {}

    def noise_table(self, n_reads: int, n_arm: int, n_app: int) -> np.ndarray:
        """The noise of the next ``n_reads`` reads, drawn now: (n_reads, 2 n_arm + 6 + n_app) [channel units].

        Row k holds ``std * N(0, 1)`` for every value of read k, columns as :func:`noise_columns`
        (zero for channels with ``std == 0``). The generator advances exactly as ``n_reads`` calls of
        :meth:`read` would advance it (a read without a row draws one row of this table).
        """
        columns = noise_columns(n_arm, n_app)
        table = np.zeros((n_reads, 2 * n_arm + 6 + n_app))
        noisy = [(cols, ch[0]) for cols, ch in zip(columns.values(), self._channels, strict=True) if ch[0] > 0.0]
        width = sum(cols.stop - cols.start for cols, _ in noisy)
        # one read's draws are consecutive in the stream: a row-major (n_reads, width) block is the same stream
        draws = self._rng.standard_normal((n_reads, width))
        start = 0
        for cols, std in noisy:
            n = cols.stop - cols.start
            table[:, cols] = std * draws[:, start : start + n]
            start += n
        return table

    def read(
        self,
        phi_m: np.ndarray,
        phidot_m: np.ndarray,
        base_attitude: np.ndarray,
        base_rate: np.ndarray,
        tau_ft: np.ndarray,
        noise: np.ndarray | None = None,
    ) -> SensorReadings:
        """Sample every channel from the true values.

        Args:
            noise: one row of :meth:`noise_table` for this read; without it the noise is drawn now
                from the generator, in the module's fixed order.
        """
        n = len(phi_m)
        true = np.concatenate((phi_m, phidot_m, base_attitude, base_rate, tau_ft), dtype=float)
        if noise is None:  # one read's draws, in the module's fixed order, as noise_table makes them
            noise = self.noise_table(1, n, len(tau_ft))[0]
        if len(noise) != len(true):
            raise ParameterError(
                f"the noise row has {len(noise)} values for a read of {len(true)} (noise_table's width)"
            )
        values = imperfect(true, self._column_imperfections(n, len(tau_ft)), noise)
        return SensorReadings(values[:n], values[n : 2 * n], values[2 * n : 2 * n + 3],
                              values[2 * n + 3 : 2 * n + 6], values[2 * n + 6 :])  # fmt: skip

    def _column_imperfections(self, n_arm: int, n_app: int) -> ColumnImperfections:
        """Each column's offset and the quantised columns' quanta in a read of ``n_arm`` arm joints and
        ``n_app`` F/T values (columns as :func:`noise_columns`), made once per shape."""
        if (n_arm, n_app) not in self._imperfections:
            width = 2 * n_arm + 6 + n_app
            offset, quantum = np.zeros(width), np.zeros(width)
            for cols, (_, off, quant) in zip(noise_columns(n_arm, n_app).values(), self._channels, strict=True):
                offset[cols], quantum[cols] = off, quant
            grid = np.flatnonzero(quantum > 0.0)
            self._imperfections[n_arm, n_app] = ColumnImperfections(offset, grid, quantum[grid])
        return self._imperfections[n_arm, n_app]


def imperfect(true: np.ndarray, columns: ColumnImperfections, noise: np.ndarray) -> np.ndarray:
    """The readings of true values: value + offset + noise, then quantum · round(· / quantum) on the
    quantised columns (numpy's rounding, half to even); ``true`` and ``noise`` columnwise (:func:`noise_columns`)."""
    reading = true + columns.offset + noise
    if columns.grid.size:
        reading[columns.grid] = columns.quantum * np.rint(reading[columns.grid] / columns.quantum)
    return reading
