"""The sensors' parameters: each channel's imperfections (:class:`ChannelNoise`), the motion capture's
(:class:`MocapParams`), every channel of the robot (:class:`SensorParams`) and the named sets (:data:`SENSOR_PRESETS`).

:mod:`spacebot.sim.sensors` reads them: the reading equation, the differenced encoder rate, the draw order of the
random stream and the motion capture's frames are documented there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Literal

from spacebot.config_fields import Validated, num
from spacebot.errors import ParameterError


@dataclass(frozen=True)
class ChannelNoise:
    """The imperfections of one sensor channel, all in the channel's own units (rad, rad/s, N m).

    Attributes:
        std: standard deviation of the additive white Gaussian noise, >= 0.
        offset: bias added to every reading (its value at the tare).
        quantum: quantisation step (resolution) of the reading, >= 0; 0 means no quantisation.
        drift_per_sqrt_s: the offset's random walk, the standard deviation it gains per √s
            [channel units/√s], >= 0; 0 holds the offset constant.
    """

    std: float = 0.0
    offset: float = 0.0
    quantum: float = 0.0
    drift_per_sqrt_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("std", "offset", "quantum", "drift_per_sqrt_s"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ParameterError(f"ChannelNoise.{name} must be finite, got {value}")
        if self.std < 0.0:
            raise ParameterError(f"ChannelNoise.std must be >= 0, got {self.std}")
        if self.quantum < 0.0:
            raise ParameterError(f"ChannelNoise.quantum must be >= 0 (0 = no quantisation), got {self.quantum}")
        if self.drift_per_sqrt_s < 0.0:
            raise ParameterError(
                f"ChannelNoise.drift_per_sqrt_s must be >= 0 (0 = a constant offset), got {self.drift_per_sqrt_s}"
            )

    @property
    def is_ideal(self) -> bool:
        """True when the channel returns its input unchanged."""
        return self.std == 0.0 and self.offset == 0.0 and self.quantum == 0.0 and self.drift_per_sqrt_s == 0.0


CHANNELS: tuple[str, ...] = ("encoder_angle", "encoder_rate", "gyro_angle", "gyro_rate", "ft_torque")
"""The channels of a read, in the draw order of :mod:`spacebot.sim.sensors`."""


MOCAP_CHANNELS: tuple[str, ...] = ("position", "attitude")
"""The two channels of a motion-capture frame (3 values each), in column order."""


MAX_MOCAP_RATE_HZ = 1e5
"""The highest motion-capture frame rate [Hz]: the rate of the fastest control loop (``control_period_s`` >= 10 µs)."""


@dataclass(frozen=True)
class MocapParams:
    """A motion-capture system's measurement of the base's pose (:mod:`spacebot.sim.sensors`); the default is exact.

    Attributes:
        position: the base position, world axes [m].
        attitude: the base roll, pitch, yaw [rad].
        rate_hz: frames per second, at most :data:`MAX_MOCAP_RATE_HZ`; 0 takes a frame at every control instant.
        latency_s: from a frame's instant to its use by the controller [s], >= 0.
    """

    position: ChannelNoise = ChannelNoise()
    attitude: ChannelNoise = ChannelNoise()
    rate_hz: float = 0.0
    latency_s: float = 0.0

    def __post_init__(self) -> None:
        for name in MOCAP_CHANNELS:
            value = getattr(self, name)
            if not isinstance(value, ChannelNoise):
                raise ParameterError(f"MocapParams.{name} must be a ChannelNoise, got {type(value).__name__}")
            if value.drift_per_sqrt_s != 0.0:
                raise ParameterError(
                    f"MocapParams.{name}.drift_per_sqrt_s must be 0 (the motion capture does not drift)"
                )
        for name in ("rate_hz", "latency_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(f"MocapParams.{name} must be finite and >= 0, got {value}")
        if self.rate_hz > MAX_MOCAP_RATE_HZ:
            raise ParameterError(
                f"MocapParams.rate_hz = {self.rate_hz:g} Hz is above {MAX_MOCAP_RATE_HZ:g} Hz, the fastest control "
                "loop's rate (no frame between two control instants is ever used); 0 takes a frame at every instant"
            )

    @property
    def is_ideal(self) -> bool:
        """True when every frame is the current true pose."""
        return self.position.is_ideal and self.attitude.is_ideal and self.rate_hz == 0.0 and self.latency_s == 0.0


@dataclass(frozen=True)
class SensorParams:
    """The imperfections of every channel; the default is ideal (noise-free) sensors.

    Attributes:
        encoder_angle: arm joint angles φ_m [rad].
        encoder_rate: arm joint rates φ̇_m [rad/s]; with ``encoder_rate_window > 0`` its
            imperfections apply to the differenced rate.
        gyro_angle: base attitude, roll-pitch-yaw [rad].
        gyro_rate: base angular velocity [rad/s].
        ft_torque: F/T sensor torque about each virtual joint axis, τ_ft [N m].
        encoder_rate_window: N, the periods over which the rate is differenced from the encoder
            angle readings, (θ̃_k − θ̃_{k−N}) / (N Δt), group delay N Δt / 2 (:mod:`spacebot.sim.sensors`);
            0 reads the true rate through ``encoder_rate`` alone (the white-noise channel).
        mocap: the motion capture of the base's pose (read only with end-point position feedback).
    """

    encoder_angle: ChannelNoise = ChannelNoise()
    encoder_rate: ChannelNoise = ChannelNoise()
    gyro_angle: ChannelNoise = ChannelNoise()
    gyro_rate: ChannelNoise = ChannelNoise()
    ft_torque: ChannelNoise = ChannelNoise()
    encoder_rate_window: int = 0
    mocap: MocapParams = MocapParams()

    def __post_init__(self) -> None:
        if not isinstance(self.mocap, MocapParams):
            raise ParameterError(f"SensorParams.mocap must be a MocapParams, got {type(self.mocap).__name__}")
        for name in CHANNELS:
            value = getattr(self, name)
            if not isinstance(value, ChannelNoise):
                raise ParameterError(f"SensorParams.{name} must be a ChannelNoise, got {type(value).__name__}")
        window = self.encoder_rate_window
        if isinstance(window, bool) or not isinstance(window, int) or window < 0:
            raise ParameterError(
                f"SensorParams.encoder_rate_window must be an integer >= 0 (periods; 0 = the rate channel "
                f"alone), got {window!r}"
            )

    @property
    def is_ideal(self) -> bool:
        """True when every reading is its true value (the differenced rate is not)."""
        ideal_channels = all(getattr(self, c).is_ideal for c in CHANNELS)
        return self.encoder_rate_window == 0 and ideal_channels and self.mocap.is_ideal


_LAB_ENCODER_COUNTS_PER_JOINT_TURN = 500 * 4 * 100
"""A 500-line motor-side encoder in x4 quadrature (2000 counts per motor turn) behind a 100:1 gear."""

_SERVICER_ENCODER_COUNTS_PER_JOINT_TURN = 2**20
"""A 20-bit absolute encoder on the joint's output side."""

SENSOR_PRESETS: dict[str, SensorParams] = {
    "ideal": SensorParams(),
    "lab": SensorParams(
        encoder_angle=ChannelNoise(quantum=2.0 * math.pi / _LAB_ENCODER_COUNTS_PER_JOINT_TURN),
        encoder_rate_window=4,
        gyro_angle=ChannelNoise(std=1e-5, drift_per_sqrt_s=3.5e-6),
        gyro_rate=ChannelNoise(std=1e-4),
        ft_torque=ChannelNoise(std=1.5e-3, offset=0.01, quantum=1.0 / 8000.0, drift_per_sqrt_s=1.5e-4),
        mocap=MocapParams(
            position=ChannelNoise(std=1e-4),
            attitude=ChannelNoise(std=math.radians(0.05)),
            rate_hz=100.0,
            latency_s=0.004,
        ),
    ),
    "servicer": SensorParams(
        encoder_angle=ChannelNoise(quantum=2.0 * math.pi / _SERVICER_ENCODER_COUNTS_PER_JOINT_TURN),
        encoder_rate_window=4,
        gyro_angle=ChannelNoise(std=2e-5),
        gyro_rate=ChannelNoise(std=5e-6),
        ft_torque=ChannelNoise(std=2e-5, offset=2e-4, quantum=1e-6, drift_per_sqrt_s=2e-6),
        mocap=MocapParams(
            position=ChannelNoise(std=5e-3), attitude=ChannelNoise(std=2e-5), rate_hz=10.0, latency_s=0.1
        ),
    ),
}
"""Named sensor sets.

``"ideal"``: every channel returns the true value.

``"lab"``: datasheet-like values for the small air-bed robot of the paper (assumed: the paper names
no parts). Δt = 2 ms.

- encoders: each joint a small DC motor with a 100:1 gearhead and a 500-line incremental encoder on
  the motor shaft (the usual motor-gearhead-encoder stack of a small geared arm), read in x4
  quadrature: 2000 counts per motor turn, 2000 · 100 = 200 000 per joint turn, quantum
  2π / 200 000 = 3.14e-5 rad at the joint (the gear's backlash is not modelled). No angle noise.
- encoder rate: differenced from the counts by the drive over N = 4 periods, the counts gained in
  a fixed window (8 ms, group delay 4 ms, 1.2° of phase at the 0.8 Hz mode): within
  q / (N Δt) = 3.9e-3 rad/s of a constant rate, ≈ q / (√6 N Δt) = 1.6e-3 rad/s RMS while moving
  (two readings' uniform errors, q / √12 each), exactly zero at rest; and its error does not
  accumulate: the readings summed over a motion give the angle travelled (late by the window) to a
  quantum. (A white 0.01 rad/s rate noise, the older model, random-walks the redundant joints
  through eq. 17's φ̇_m.) The delay is what costs: eq. (17)'s literal φ̇_m + Δt φ̈_m, built on a
  rate late by a fraction of a period, loses that fraction of each step's suppression (README).
- gyro: a fibre-optic gyro, angle random walk 0.012 °/√h = 0.012 · (π/180) / 60 = 3.5e-6 rad/√s:
  the attitude it integrates walks by that (1.1e-5 rad after a 10 s trial), over an output
  resolution of 1e-5 rad (2 arcsec) taken as white noise; the rate output over a 250 Hz band
  carries 3.5e-6 · √250 = 5.5e-5 rad/s, rounded up to a std of 1e-4 rad/s.
- F/T: an ATI Mini40-class sensor (calibrated range ±1 N m in torque): resolution 1/8000 N m (the
  quantum); noise std 1.5e-3 N m at 500 Hz unfiltered, 12 resolution steps (the paper: small
  deflections "can not be measured precisely owing to electrical noise"); offset 0.01 N m, 1 % of the
  range (the paper: the F/T sensor "often has offset error"); the zero's thermal drift as a random
  walk of 1.5e-4 N m/√s: 4.7e-4 N m (4 steps) over a 10 s trial, 3.7e-3 N m (0.4 % of the range)
  after 10 minutes without a re-tare, the order of a strain-gauge sensor's warm-up drift. With
  K_f = 0.556 N m/rad that is 2.7e-3 rad of φ_f noise and an 0.018 rad offset, against deflections
  up to ~0.1 rad of the 0.8 Hz mode: visible, not swamping. Differentiated raw at 500 Hz it would be
  √2 · 2.7e-3 / 2 ms ≈ 1.9 rad/s of φ̇_f noise, hence the low-pass in :mod:`spacebot.estimator`.
- motion capture: a lab optical system (a ring of infrared cameras over the air-bed, a rigid body of
  markers on the base): 0.1 mm position noise std and 0.05° (8.7e-4 rad) attitude noise std per
  frame, the order such systems quote for a calibrated volume of a few metres; 100 Hz frames (they run
  at 100-240 Hz), held over the 5 control periods between them; 4 ms latency from the frame to the
  controller (exposure, the cameras' processing and the network: 3-5 ms quoted).

``"servicer"``: plausible flight-grade values for the orbital servicers of :mod:`spacebot.model.orbit`
(assumed), the servicers' default. The ``lab`` F/T sensor does not suit them: the panels' residual vibration
that (ii) leaves loads their roots with moments of ~1e-3 N m, as small as that sensor's noise.

- encoders: 20-bit absolute encoders on the joints' output side (space arms use them: no
  homing after a power cycle), quantum 2π/2²⁰ = 6.0e-6 rad; the rate differenced over N = 4
  periods like ``lab``'s (8 ms, delay 4 ms, far below the panels' periods of seconds): within
  q / (N Δt) = 7.5e-4 rad/s of a constant rate, ≈ q / (√6 N Δt) = 3.1e-4 rad/s RMS while moving,
  zero at rest. (Over the arm's accelerations the delay costs more than the quantum: a 16 ms
  window reads φ̇_m 1.2e-3 rad/s RMS off in the default trial, this one 6e-4.)
- gyro: a navigation-grade gyro (angle random walk ~1e-3 deg/√h, 2.9e-7 rad/√s, over a 250 Hz
  band ≈ 4.6e-6 rad/s, rounded up to a rate std of 5e-6 rad/s); attitude from the star tracker
  blended with it, std 2e-5 rad (4 arcsec), which bounds the gyro's walk (no drift).
- panel-root moment: strain-gauge bridges on each panel's yoke read by a 24-bit ADC at 500 Hz,
  range ±1 N m: noise std 2e-5 N m (2e-5 of the range), quantum 1e-6 N m, offset 2e-4 N m at the
  tare, and the bridge's thermal zero drift as a walk of 2e-6 N m/√s (6e-6 N m over a 10 s trial,
  1.3e-4 N m over a 75-minute orbit). With the panel model's K_f = 268 N m/rad that is 7.5e-8 rad of
  noise against deflections up to 1.5e-3 rad (0.4 N m at the root) in the servicers' default move.
- base pose (the ``mocap`` channel): no motion capture in orbit; the relative navigation to the client
  (a lidar or camera pose estimate) gives the position, 5 mm std at 10 Hz with 0.1 s latency; the star
  tracker's attitude, 2e-5 rad std as the gyro's attitude channel.
"""

SENSOR_PRESET_NAMES: tuple[str, ...] = tuple(SENSOR_PRESETS)
"""The names of :data:`SENSOR_PRESETS`, for the config's and the CLI's choices."""


def noise_free(params: SensorParams) -> SensorParams:
    """``params`` with every channel exact (no noise, offset, quantum or drift) and an exact motion capture at
    every instant, keeping what shapes the signals' dynamics: the encoders' differencing window."""
    return SensorParams(encoder_rate_window=params.encoder_rate_window)


def preset(name: str) -> SensorParams:
    """The sensor set called ``name`` in :data:`SENSOR_PRESETS`."""
    try:
        return SENSOR_PRESETS[name]
    except KeyError:
        raise ParameterError(
            f"unknown sensor preset {name!r}; choose one of {', '.join(sorted(SENSOR_PRESETS))}"
        ) from None


SensorPreset = Literal["ideal", "lab", "servicer"]
"""The names of :data:`spacebot.sim.sensors.SENSOR_PRESETS` (a test holds the two equal)."""
SEED_MAX = 2**63 - 1
"""The largest sensor seed: a 64-bit signed integer, what TOML and the sweep store hold."""


@dataclass(frozen=True)
class SensorConfig(Validated):
    """Which sensor preset (see :mod:`spacebot.sim.sensors`) and the seed of its noise."""

    SECTION: ClassVar[str] = "sensors"

    preset: SensorPreset = "ideal"
    seed: int = num(0, 0, SEED_MAX, doc="seed of the sensor noise generator (a 64-bit signed integer ≥ 0)")
