"""Sensor models sampled at the 500 Hz control instants: arm encoders, base gyroscope, F/T sensor, motion capture;
their parameters and presets are :mod:`spacebot.sim.sensor_params`.

Every channel is the true value plus four imperfections (:class:`~spacebot.sim.sensor_params.ChannelNoise`)::

    reading_k = value_k + offset + b_k + std * N(0, 1)      then, when quantum > 0,
    reading_k = quantum * round(reading_k / quantum)        (numpy rounding: half to even)

where b_k is the offset's drift, a random walk started at zero one period before the first read
(the sensor tared at t = −Δt): b_k = b_{k−1} + drift_per_sqrt_s √Δt N(0, 1), b_{−1} = 0, so
Var b_k = (k + 1) Δt drift_per_sqrt_s².

**Encoder rates.** With ``SensorParams.encoder_rate_window = N ≥ 1`` the rate is not a channel of its
own but the difference of the *quantised angle readings* θ̃ over the last N periods, as a servo
drive's velocity loop measures it (the fixed-window "M-method": counts gained in a fixed time)::

    φ̇_m,k = (θ̃_k − θ̃_{k−N}) / (N Δt)        H(z) = (1 − z^−N) / (N Δt)

the mean of the last N backward differences: a moving average, linear phase, group delay N Δt / 2
(the exact derivative at t_k − N Δt / 2 of a quadratic). A constant rate is read to within
quantum / (N Δt); at rest the reading is exactly zero. Then the ``encoder_rate`` channel's own
imperfections apply to that value (the presets leave them ideal). The first read has no history:
the window is filled with the first angle reading (the arm at rest before t = 0), so the first rate
is zero and read k < N differences over θ̃_0. ``N = 0`` keeps the rate a channel of its own, the true
rate plus its noise (white noise when ``std > 0``). The suite therefore has state (the window and the
walks): :meth:`SensorSuite.reset` clears it.

**Random stream.** A :class:`SensorSuite` owns ``np.random.default_rng(seed)`` (PCG64) for the five
channels below (and a child stream for the motion capture: **Motion capture** below). Each
read draws ``standard_normal(n)`` once per channel whose ``std > 0``, then once per channel whose
``drift_per_sqrt_s > 0``, each time in this fixed channel order (channels with a zero figure draw
nothing):

1. encoder angle (n_arm), 2. encoder rate (n_arm), 3. gyro angle (3), 4. gyro rate (3), 5. F/T (n_app).

A trial draws the whole table up front with :meth:`SensorSuite.noise_table`: one row per read,
columns in the order above (:func:`noise_columns`): the five channels' white noise, each scaled by its
``std``, then the five channels' walk increments, each scaled by ``drift_per_sqrt_s √Δt``; zero for
the channels that draw nothing. The table consumes the generator read by read in that order, so it
holds exactly the draws that successive :meth:`SensorSuite.read` calls would make; both loop engines
(Python and compiled) take their noise from the same table and sum the walks in the same order, and
the same seed gives the same readings in either. No engine reimplements the generator.

**Motion capture.** :class:`MocapParams` (``SensorParams.mocap``) is an external pose measurement of the
base: its position [m] and roll-pitch-yaw [rad] (the root joint's placement in the world), what the
end-point position feedback (``controller.position_gain_per_s``) needs and the gyro cannot give. Frames
are taken at t_j = j T (T = 1 / ``rate_hz``; ``rate_hz = 0``: a frame at every control instant) and
reach the controller ``latency_s`` later; between frames the last one is held. A frame's true pose is
the plant's at the control instant at or before t_j (the loop runs at control instants only), and
before the first frame arrives the controller holds frame 0 (the robot is at rest before t = 0). Each
frame carries ``std * N(0, 1)`` on each of its 6 values, plus the channel's offset and quantum as above
(no walk: a calibrated optical system does not drift over a trial). The frames' noise comes from a
stream of its own, a child of the seed (``SeedSequence(seed).spawn``), drawn up front with
:meth:`SensorSuite.mocap_table`, so adding the channel leaves the stream of the five channels above,
and every trial without position feedback, unchanged.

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
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

from spacebot.errors import ParameterError
from spacebot.sim.sensor_params import (  # the parameters' names are importable from here too
    CHANNELS,
    MAX_MOCAP_RATE_HZ,  # noqa: F401
    MOCAP_CHANNELS,  # noqa: F401
    SENSOR_PRESET_NAMES,  # noqa: F401
    SENSOR_PRESETS,  # noqa: F401
    ChannelNoise,
    MocapParams,  # noqa: F401
    SensorParams,
    noise_free,  # noqa: F401
    preset,  # noqa: F401
)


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


@functools.lru_cache(maxsize=16)
def noise_columns(n_arm: int, n_app: int) -> Mapping[str, slice]:
    """The columns of each channel in a noise table row (see :meth:`SensorSuite.noise_table`), in draw
    order: the white noise of the five channels (keyed by :data:`CHANNELS`), then their walk increments
    (keyed ``"<channel>_drift"``)."""
    widths = dict(zip(CHANNELS, (n_arm, n_arm, 3, 3, n_app), strict=True))
    out, start = {}, 0
    for name in (*CHANNELS, *(f"{c}_drift" for c in CHANNELS)):
        width = widths[name.removesuffix("_drift")]
        out[name] = slice(start, start + width)
        start += width
    return MappingProxyType(out)


def read_width(n_arm: int, n_app: int) -> int:
    """The values of one read: φ_m, φ̇_m (n_arm each), attitude, rate (3 each), τ_ft (n_app)."""
    return 2 * n_arm + 6 + n_app


FRAME_ROUNDING = 1e-9
"""Added before rounding a time in frames or control periods down, so that an instant k Δt that is a frame
instant in exact arithmetic (5 periods of 2 ms at 100 Hz) counts as one despite its float round-off."""


class MocapTable(NamedTuple):
    """The motion-capture frames of a trial, one row per control instant (:meth:`SensorSuite.mocap_table`).

    Attributes:
        source: the control instant whose true base pose the held frame measured, (n_reads,) int, ≤ its row.
        noise: the held frame's noise, position then attitude, (n_reads, 6) [m, rad].
    """

    source: np.ndarray
    noise: np.ndarray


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
    """All the robot's sensors, with one random generator drawn in the documented fixed order.

    The suite has state, cleared by :meth:`reset`: the walks of the offsets and, with
    ``params.encoder_rate_window > 0``, the window of past angle readings the rate is differenced over.

    Args:
        params: the channels' imperfections.
        seed: the generator's seed (None: fresh entropy).
        control_period_s: Δt between reads [s]: the walks' increments scale with √Δt and the
            differenced rate divides by N Δt (the paper's 2 ms by default).
    """

    def __init__(self, params: SensorParams, seed: int | None = 0, control_period_s: float = 0.002) -> None:
        if not (math.isfinite(control_period_s) and control_period_s > 0.0):
            raise ParameterError(f"SensorSuite.control_period_s must be > 0 [s], got {control_period_s}")
        self.params = params
        self.control_period_s = float(control_period_s)
        seeds = np.random.SeedSequence(seed)
        self._rng = np.random.default_rng(seeds)  # the same stream as default_rng(seed)
        self._mocap_rng = np.random.default_rng(seeds.spawn(1)[0])  # the motion capture's own stream
        self._channels: tuple[ChannelNoise, ...] = tuple(getattr(params, c) for c in CHANNELS)
        self._imperfections: dict[tuple[int, int], ColumnImperfections] = {}
        self._shape: tuple[int, int] | None = None
        self._walk = np.zeros(0)
        self._window = np.zeros((0, 0))  # the last N angle readings, oldest at row self._oldest
        self._oldest = 0

    def reset(self) -> None:
        """Forget the state: the walks back to zero, the rate's window empty (the generator is not reset)."""
        self._shape = None

    def noise_table(self, n_reads: int, n_arm: int, n_app: int) -> np.ndarray:
        """The noise of the next ``n_reads`` reads, drawn now: (n_reads, 2 read_width) [channel units].

        Row k holds, columns as :func:`noise_columns`, ``std * N(0, 1)`` for every value of read k,
        then ``drift_per_sqrt_s * √Δt * N(0, 1)``, the walks' increments at read k (zero for the
        channels whose figure is 0). The generator advances exactly as ``n_reads`` calls of
        :meth:`read` would advance it (a read without a row draws one row of this table).
        """
        columns = noise_columns(n_arm, n_app)
        table = np.zeros((n_reads, 2 * read_width(n_arm, n_app)))
        sqrt_dt = math.sqrt(self.control_period_s)
        scales = [ch.std for ch in self._channels] + [ch.drift_per_sqrt_s * sqrt_dt for ch in self._channels]
        drawn = [(cols, scale) for cols, scale in zip(columns.values(), scales, strict=True) if scale > 0.0]
        width = sum(cols.stop - cols.start for cols, _ in drawn)
        # one read's draws are consecutive in the stream: a row-major (n_reads, width) block is the same stream
        draws = self._rng.standard_normal((n_reads, width))
        start = 0
        for cols, scale in drawn:
            n = cols.stop - cols.start
            table[:, cols] = scale * draws[:, start : start + n]
            start += n
        return table

    def mocap_table(self, n_reads: int) -> MocapTable:
        """The motion-capture frame held at each of the next ``n_reads`` control instants, drawn now.

        Frame j is taken at t_j = j T and used from t_j + latency on (module docstring); at read k the
        held frame is j_k = max(0, ⌊(k Δt − latency) / T⌋), and its true pose is the plant's at control
        instant ⌊t_j / Δt⌋. One row of ``std * N(0, 1)`` (position, then attitude) per frame read, from the
        suite's second stream; frames are drawn in order, the whole table at once (at most one row per read,
        whatever the frame rate).
        """
        mocap, dt = self.params.mocap, self.control_period_s
        period = 1.0 / mocap.rate_hz if mocap.rate_hz > 0.0 else dt
        t = np.arange(n_reads) * dt
        frame = np.maximum(np.floor((t - mocap.latency_s) / period + FRAME_ROUNDING), 0.0).astype(np.int64)
        source = np.minimum(np.floor(frame * period / dt + FRAME_ROUNDING).astype(np.int64), np.arange(n_reads))
        used, row = np.unique(frame, return_inverse=True)  # every frame when rate_hz <= 1 / Δt: none is skipped
        scale = np.repeat([mocap.position.std, mocap.attitude.std], 3)
        noise = scale * self._mocap_rng.standard_normal((len(used), 6))
        return MocapTable(source, np.ascontiguousarray(noise[row.reshape(-1)]))

    def mocap_read(
        self, position: np.ndarray, attitude: np.ndarray, noise: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The motion capture's base position [m] and roll-pitch-yaw [rad] of a frame whose true pose is
        (``position``, ``attitude``), ``noise`` its row of :meth:`mocap_table`: value + offset + noise, quantised."""
        mocap = self.params.mocap
        return (imperfect_channel(np.asarray(position, dtype=float), mocap.position, noise[:3]),
                imperfect_channel(np.asarray(attitude, dtype=float), mocap.attitude, noise[3:]))  # fmt: skip

    def read(
        self,
        phi_m: np.ndarray,
        phidot_m: np.ndarray,
        base_attitude: np.ndarray,
        base_rate: np.ndarray,
        tau_ft: np.ndarray,
        noise: np.ndarray | None = None,
    ) -> SensorReadings:
        """Sample every channel from the true values (``phidot_m`` is unused when the rate is differenced).

        Args:
            noise: one row of :meth:`noise_table` for this read; without it the noise is drawn now
                from the generator, in the module's fixed order.
        """
        n, m = len(phi_m), len(tau_ft)
        true = np.concatenate((phi_m, phidot_m, base_attitude, base_rate, tau_ft), dtype=float)
        width = len(true)
        if noise is None:  # one read's draws, in the module's fixed order, as noise_table makes them
            noise = self.noise_table(1, n, m)[0]
        if len(noise) != 2 * width:
            raise ParameterError(
                f"the noise row has {len(noise)} values for a read of {width} (noise_table's width is {2 * width})"
            )
        if self._shape is None:
            self._start(n, m)
        elif self._shape != (n, m):
            raise ParameterError(
                f"a read of {n} arm joints and {m} F/T values after reads of {self._shape[0]} and {self._shape[1]}; "
                "reset() the suite first"
            )
        self._walk = self._walk + noise[width:]  # b_k = b_(k-1) + increment
        disturbance = noise[:width] + self._walk
        columns = self._column_imperfections(n, m)
        values = imperfect(true, columns, disturbance)
        if self.params.encoder_rate_window:
            rate = slice(n, 2 * n)
            differenced = self._differenced_rate(values[:n])
            values[rate] = imperfect_channel(differenced, self.params.encoder_rate, disturbance[rate])
        return SensorReadings(values[:n], values[n : 2 * n], values[2 * n : 2 * n + 3],
                              values[2 * n + 3 : 2 * n + 6], values[2 * n + 6 :])  # fmt: skip

    def encoder_window(self) -> np.ndarray:
        """The encoders' last N angle readings, oldest first (N × n_arm; empty before the first read or without
        a differenced rate): the state the differenced rate carries from one read to the next."""
        return np.roll(self._window, -self._oldest, axis=0) if len(self._window) else self._window.copy()

    def set_encoder_window(self, angles: np.ndarray) -> None:
        """Replace the window of :meth:`encoder_window` (oldest first), after a first read has set the shapes."""
        if self._shape is None or angles.shape != (self.params.encoder_rate_window, self._shape[0]):
            raise ParameterError(f"the encoder window is N × n_arm, read once first; got {np.shape(angles)}")
        self._window, self._oldest = np.array(angles, dtype=float), 0

    def _start(self, n_arm: int, n_app: int) -> None:
        """The state before the first read of ``n_arm`` arm joints and ``n_app`` F/T values."""
        self._shape = (n_arm, n_app)
        self._walk = np.zeros(read_width(n_arm, n_app))
        self._window = np.zeros((0, n_arm))
        self._oldest = 0

    def _differenced_rate(self, angles: np.ndarray) -> np.ndarray:
        """(θ̃_k − θ̃_{k−N}) / (N Δt) of this read's angle readings; the window then holds θ̃_k.
        The first read fills the window with its own readings (the arm at rest before it)."""
        window = self.params.encoder_rate_window
        if len(self._window) == 0:
            self._window = np.tile(angles, (window, 1))
        oldest = self._window[self._oldest].copy()
        self._window[self._oldest] = angles
        self._oldest = (self._oldest + 1) % window
        return (angles - oldest) / (window * self.control_period_s)

    def _column_imperfections(self, n_arm: int, n_app: int) -> ColumnImperfections:
        """Each column's offset and the quantised columns' quanta in a read of ``n_arm`` arm joints and
        ``n_app`` F/T values (columns as :func:`noise_columns`), made once per shape."""
        if (n_arm, n_app) not in self._imperfections:
            width = read_width(n_arm, n_app)
            offset, quantum = np.zeros(width), np.zeros(width)
            for name, ch in zip(CHANNELS, self._channels, strict=True):
                cols = noise_columns(n_arm, n_app)[name]
                offset[cols], quantum[cols] = ch.offset, ch.quantum
            grid = np.flatnonzero(quantum > 0.0)
            self._imperfections[n_arm, n_app] = ColumnImperfections(offset, grid, quantum[grid])
        return self._imperfections[n_arm, n_app]


def imperfect(true: np.ndarray, columns: ColumnImperfections, noise: np.ndarray) -> np.ndarray:
    """The readings of true values: value + offset + noise, then quantum · round(· / quantum) on the
    quantised columns (numpy's rounding, half to even); ``true`` and ``noise`` columnwise (:func:`noise_columns`),
    ``noise`` the white noise plus the offsets' walks."""
    reading = true + columns.offset + noise
    if columns.grid.size:
        reading[columns.grid] = columns.quantum * np.rint(reading[columns.grid] / columns.quantum)
    return reading


def imperfect_channel(true: np.ndarray, channel: ChannelNoise, noise: np.ndarray) -> np.ndarray:
    """:func:`imperfect` for the values of one channel: value + offset + noise, quantised."""
    reading = true + channel.offset + noise
    if channel.quantum > 0.0:
        reading = channel.quantum * np.rint(reading / channel.quantum)
    return reading
