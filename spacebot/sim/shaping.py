"""Input shaping of the end-point profile (``controller.kind = "shaped"``): ZV and ZVD shapers.

The shaped law is eq. (25), the appendage-locked rigid law, tracking the quintic of eq. (22)-(24) convolved
with a train of impulses that cancels the appendage's mode (Singer & Seering, "Preshaping command inputs to
reduce system vibration", 1990). With the mode's natural frequency f, damping ratio ζ, damped period
T_d = 1 / (f √(1 − ζ²)) and K = exp(−ζπ / √(1 − ζ²)):

- ZV: impulses 1, K over (1 + K), at 0 and T_d / 2: the residual vibration at (f, ζ) is zero;
- ZVD: 1, 2K, K² over (1 + K)², at 0, T_d / 2 and T_d: the residual and its derivative in f are zero, so
  it is robust to an error in f.

The shaped move ends at t_f + :attr:`Shaper.duration_s`: T_d / 2 later than the quintic for ZV, T_d for ZVD.
The metrics' windows still start at the trial's t_f (``trajectory.duration_s``), so "after t_f" includes
the shaper's tail of the move.

The shaper is tuned on the controller's model (the believed robot, with ``model_error``) at its initial
configuration (eq. 20-21: φ_f = 0): f of :func:`spacebot.dynamics.mode_frequency_hz` and ζ of
:func:`mode_damping_ratio`. On the paper's robot that is f = 0.775 Hz, ζ = 0.0056: ZV ends the move
0.645 s after t_f, ZVD 1.291 s after it (:meth:`Shaper.describe`, :func:`shaper_for`).

Why ZVD is the default (``controller.shaper``). The frequency the shaper is tuned on is close to the plant's
here: the beam plant's first mode is 0.7752 Hz against the one-joint model's 0.7748, and along the rigid law's
move the model's mode moves from 0.775 to 0.767 Hz (1.1 %); at such errors either shaper leaves under 2 % of
a linear mode's vibration. What limits shaping on the paper's 20 cm move is that the appendage is not driven
linearly by the end-point acceleration: eq. (25) maps it through J_g⁺(φ_m) and the coupling Ĥ_fm(φ_m), which
change as the arm moves, plus the velocity terms ĉ_f. On a 2 cm move (nearly linear; the idealised trial) both shapers leave
under 1 % of the rigid law's vibration; on the 20 cm move of the default experiment ZVD leaves 0.44 of the
rigid law's residual_tip_rms_m, ZV 0.69, against 0.57 and 0.55 for an unshaped quintic stretched to the same
end (t_f = 3.65 s, 4.29 s): ZV is no better than moving slower, ZVD is, and it is robust to a frequency error
should the model be worse (at ±20 % ZVD leaves 0.1 of the vibration, ZV 0.3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from spacebot.dynamics import coupled_dynamics, mode_frequency_hz
from spacebot.errors import ParameterError
from spacebot.model.robot import SpaceRobot
from spacebot.sim.config import ShaperKind, TrialConfig
from spacebot.sim.robots import trial_robots
from spacebot.sim.trajectory import QuinticProfile

AMPLITUDE_SUM_TOLERANCE = 1e-12
"""How far from 1 a shaper's amplitudes may sum (the shaped move then reaches x_f)."""


def _check_mode(frequency_hz: float, damping_ratio: float) -> None:
    if not (math.isfinite(frequency_hz) and frequency_hz > 0.0):
        raise ParameterError(f"the shaper's frequency must be a finite number > 0 [Hz], got {frequency_hz!r}")
    if not (math.isfinite(damping_ratio) and 0.0 <= damping_ratio < 1.0):
        raise ParameterError(
            f"the shaper's damping ratio must be in [0, 1) (an underdamped mode), got {damping_ratio!r}"
        )


def _k_and_period(frequency_hz: float, damping_ratio: float) -> tuple[float, float]:
    """K = exp(−ζπ / √(1 − ζ²)) and the damped period T_d = 1 / (f √(1 − ζ²)) [s]."""
    _check_mode(frequency_hz, damping_ratio)
    root = math.sqrt(1.0 - damping_ratio**2)
    return math.exp(-damping_ratio * math.pi / root), 1.0 / (frequency_hz * root)


@dataclass(frozen=True)
class Shaper:
    """A train of impulses A_i δ(t − t_i), A_i > 0, Σ A_i = 1, designed for one mode.

    Attributes:
        times_s: t_i, from 0, increasing [s].
        amplitudes: A_i.
        kind: "zv" or "zvd".
        frequency_hz, damping_ratio: the mode (f, ζ) it was designed for.
    """

    times_s: tuple[float, ...]
    amplitudes: tuple[float, ...]
    kind: ShaperKind
    frequency_hz: float
    damping_ratio: float

    def __post_init__(self) -> None:
        t, a = np.asarray(self.times_s, dtype=float), np.asarray(self.amplitudes, dtype=float)
        if t.ndim != 1 or t.shape != a.shape or not len(t):
            raise ParameterError(
                f"a shaper needs as many times as amplitudes, got {self.times_s} and {self.amplitudes}"
            )
        if not (np.all(np.isfinite(t)) and t[0] == 0.0 and np.all(np.diff(t) > 0.0)):
            raise ParameterError(f"a shaper's impulse times must start at 0 and increase, got {self.times_s}")
        if not (np.all(np.isfinite(a)) and np.all(a > 0.0) and abs(a.sum() - 1.0) <= AMPLITUDE_SUM_TOLERANCE):
            raise ParameterError(f"a shaper's amplitudes must be > 0 and sum to 1, got {self.amplitudes}")

    @property
    def duration_s(self) -> float:
        """The last impulse's time: how much later than the unshaped one the shaped move ends [s]."""
        return self.times_s[-1]

    def residual(self, frequency_hz: float, damping_ratio: float) -> float:
        """V(ω, ζ) of Singer & Seering: the residual vibration of a mode (f, ζ) after the last impulse, as a
        fraction of that of a single unit impulse (their percentage vibration / 100); 0 at the design point.

        V = exp(−ζω t_N) √(C² + S²), C = Σ A_i exp(ζω t_i) cos(ω_d t_i), S = Σ A_i exp(ζω t_i) sin(ω_d t_i),
        ω = 2πf, ω_d = ω √(1 − ζ²).
        """
        _check_mode(frequency_hz, damping_ratio)
        t, a = np.asarray(self.times_s), np.asarray(self.amplitudes)
        omega = 2.0 * math.pi * frequency_hz
        omega_d = omega * math.sqrt(1.0 - damping_ratio**2)
        weight = a * np.exp(damping_ratio * omega * (t - t[-1]))  # exp(−ζω t_N) folded in: no overflow
        return float(math.hypot(weight @ np.cos(omega_d * t), weight @ np.sin(omega_d * t)))

    def describe(self, move_end_s: float | None = None) -> str:
        """One line: the kind, the design mode, the impulses and (given the quintic's t_f) where the shaped move ends."""
        impulses = ", ".join(f"{a:.4f} at {t:.4f} s" for t, a in zip(self.times_s, self.amplitudes, strict=True))
        text = (
            f"{self.kind.upper()} shaper for f = {self.frequency_hz:.4f} Hz, zeta = {self.damping_ratio:.4f}: "
            f"{impulses}; the move ends {self.duration_s:.4f} s after t_f"
        )
        if move_end_s is not None:
            text += f" (t_f + {self.duration_s:.4f} = {move_end_s + self.duration_s:.4f} s)"
        return text


def zv(frequency_hz: float, damping_ratio: float) -> Shaper:
    """The zero-vibration shaper: 1 / (1 + K), K / (1 + K) at 0, T_d / 2."""
    K, T_d = _k_and_period(frequency_hz, damping_ratio)
    return Shaper((0.0, T_d / 2), (1 / (1 + K), K / (1 + K)), "zv", frequency_hz, damping_ratio)


def zvd(frequency_hz: float, damping_ratio: float) -> Shaper:
    """The zero-vibration-and-derivative shaper: 1, 2K, K² over (1 + K)² at 0, T_d / 2, T_d."""
    K, T_d = _k_and_period(frequency_hz, damping_ratio)
    norm = (1 + K) ** 2
    return Shaper((0.0, T_d / 2, T_d), (1 / norm, 2 * K / norm, K**2 / norm), "zvd", frequency_hz, damping_ratio)


SHAPERS = {"zv": zv, "zvd": zvd}
"""The constructors by ``controller.shaper``."""


def design(kind: ShaperKind, frequency_hz: float, damping_ratio: float) -> Shaper:
    """The shaper of ``kind`` for the mode (f, ζ)."""
    return SHAPERS[kind](frequency_hz, damping_ratio)


def mode_damping_ratio(robot: SpaceRobot, q: np.ndarray) -> float:
    """Damping ratio of the lowest appendage mode with the arm held and the base free (the mode of
    :func:`spacebot.dynamics.mode_frequency_hz`).

    One joint: ζ = D_f / (2 √(K_f Ĥ_f)) (eq. 15 with the damping of eq. 5); a chain: the modal ratio
    vᵀ D v / (2 ω vᵀ Ĥ_f v) of the lowest undamped mode v of Ĥ_f φ̈_f + K φ_f = 0 (K, D the robot's matrices).
    """
    if not robot.n_app:
        raise ParameterError(f"{robot} has no appendage joint: no mode to shape")
    H_f = coupled_dynamics(robot, q, np.zeros(robot.model.nv)).H_hat_f
    lam, modes = scipy.linalg.eigh(robot.stiffness_matrix, H_f)
    v = modes[:, 0]
    omega = math.sqrt(lam[0])
    return float(v @ robot.damping_matrix @ v / (2.0 * omega * (v @ H_f @ v)))


def tuned_shaper(kind: ShaperKind, believed: SpaceRobot) -> Shaper:
    """The shaper of ``kind`` for the controller's model ``believed`` at its initial configuration (φ_f = 0)."""
    q = believed.initial_configuration()
    return design(kind, mode_frequency_hz(believed, q), mode_damping_ratio(believed, q))


def shaper_for(config: TrialConfig, robot: SpaceRobot | None = None) -> Shaper | None:
    """The shaper a trial of ``config`` uses (``controller.kind = "shaped"``), else None: tuned on the model the
    controller believes (:attr:`spacebot.sim.robots.TrialRobots.believed`); ``robot`` is the config's robot
    already loaded."""
    if config.controller.kind != "shaped":
        return None
    return tuned_shaper(config.controller.shaper, trial_robots(config, robot).believed)


@dataclass(frozen=True)
class ShapedProfile:
    """The quintic of eq. (22)-(24) convolved with a shaper: Σ A_i p(t − t_i), exact (no numerical convolution).

    The interface of :class:`~spacebot.sim.trajectory.QuinticProfile`; ``duration_s`` is the end of the shaped
    move, t_f + the shaper's duration, where the distance reaches x_f (Σ A_i = 1).

    Attributes:
        base: the unshaped quintic (its ``duration_s`` is the trial's t_f).
        shaper: the impulses.
    """

    base: QuinticProfile
    shaper: Shaper

    @property
    def distance_m(self) -> float:
        """x_f [m]."""
        return self.base.distance_m

    @property
    def duration_s(self) -> float:
        """The end of the shaped move, t_f + the shaper's duration [s]."""
        return self.base.duration_s + self.shaper.duration_s

    @property
    def direction(self) -> tuple[float, float, float]:
        """The unit vector u of the motion."""
        return self.base.direction

    def _sum(self, f: str, t: np.ndarray | float) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        parts = (
            a * getattr(self.base, f)(t - ti) for ti, a in zip(self.shaper.times_s, self.shaper.amplitudes, strict=True)
        )
        return np.asarray(sum(parts, np.zeros_like(t)))

    def distance(self, t: np.ndarray | float) -> np.ndarray:
        """Σ A_i d(t − t_i): 0 before 0, x_f from :attr:`duration_s` on [m]."""
        return self._sum("distance", t)

    def speed(self, t: np.ndarray | float) -> np.ndarray:
        """Σ A_i ṡ(t − t_i), each quintic's eq. (23) on its own [t_i, t_i + t_f) [m/s]."""
        return self._sum("speed", t)

    def acceleration(self, t: np.ndarray | float) -> np.ndarray:
        """Σ A_i s̈(t − t_i) [m/s²]."""
        return self._sum("acceleration", t)

    def position(self, t: np.ndarray | float, start: np.ndarray) -> np.ndarray:
        """Desired end-point position(s), start + distance(t) u: shape (3,) or (N, 3)."""
        return np.asarray(start) + np.multiply.outer(self.distance(t), np.asarray(self.direction))

    def velocity(self, t: np.ndarray | float) -> np.ndarray:
        """Desired end-point velocity: shape (3,) or (N, 3)."""
        return np.multiply.outer(self.speed(t), np.asarray(self.direction))
