"""The desired end-point motion, eq. (22)-(24): a quintic (minimum-jerk) rest-to-rest profile.

:class:`Profile` is what the loop's set-up and the log read of a profile; the quintic is one, the input-shaped
quintic of :mod:`spacebot.sim.shaping` another.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Protocol

import numpy as np

from spacebot.config_fields import Validated, num
from spacebot.errors import ParameterError


class Profile(Protocol):
    """A rest-to-rest end-point motion along a fixed direction u: what the set-up and the log read.

    ``duration_s`` is the end of the motion (zero speed from then on), ``distance_m`` the distance reached there.
    """

    @property
    def distance_m(self) -> float: ...

    @property
    def duration_s(self) -> float: ...

    @property
    def direction(self) -> tuple[float, float, float]: ...

    def distance(self, t: np.ndarray | float) -> np.ndarray: ...

    def speed(self, t: np.ndarray | float) -> np.ndarray: ...

    def acceleration(self, t: np.ndarray | float) -> np.ndarray: ...

    def position(self, t: np.ndarray | float, start: np.ndarray) -> np.ndarray: ...

    def velocity(self, t: np.ndarray | float) -> np.ndarray: ...


@dataclass(frozen=True)
class QuinticProfile:
    """ẋ_e^d(t) = (3 a t² + 4 b t³ + 5 c t⁴) u for 0 ≤ t < t_f, zero after (eq. 22-24).

    Attributes:
        distance_m: x_f, the distance travelled in t_f [m].
        duration_s: t_f [s].
        direction: unit vector u of the motion in world coordinates (the paper: +x).
    """

    distance_m: float = 0.2
    duration_s: float = 3.0
    direction: tuple[float, float, float] = (1.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if self.duration_s <= 0:
            raise ParameterError(f"trajectory.duration_s must be > 0, got {self.duration_s}")
        if not np.isclose(np.linalg.norm(self.direction), 1.0):
            raise ParameterError(f"trajectory.direction must be a unit vector, got {self.direction}")

    @property
    def coefficients(self) -> tuple[float, float, float]:
        """(a, b, c) of eq. (24)."""
        xf, tf = self.distance_m, self.duration_s
        return 10 * xf / tf**3, -15 * xf / tf**4, 6 * xf / tf**5

    def _clip(self, t: np.ndarray | float) -> np.ndarray:
        return np.clip(np.asarray(t, dtype=float), 0.0, self.duration_s)

    def distance(self, t: np.ndarray | float) -> np.ndarray:
        """Distance travelled by time t: a t³ + b t⁴ + c t⁵ (x_f from t_f on)."""
        a, b, c = self.coefficients
        s = self._clip(t)
        return a * s**3 + b * s**4 + c * s**5

    def speed(self, t: np.ndarray | float) -> np.ndarray:
        """Eq. (23) on [0, t_f), zero elsewhere (eq. 22)."""
        a, b, c = self.coefficients
        t = np.asarray(t, dtype=float)
        s = self._clip(t)
        inside = (t >= 0.0) & (t < self.duration_s)
        return np.where(inside, 3 * a * s**2 + 4 * b * s**3 + 5 * c * s**4, 0.0)

    def acceleration(self, t: np.ndarray | float) -> np.ndarray:
        """The derivative of eq. (23), 6 a t + 12 b t² + 20 c t³ [m/s²], on [0, t_f), zero elsewhere."""
        a, b, c = self.coefficients
        t = np.asarray(t, dtype=float)
        s = self._clip(t)
        inside = (t >= 0.0) & (t < self.duration_s)
        return np.where(inside, 6 * a * s + 12 * b * s**2 + 20 * c * s**3, 0.0)

    def position(self, t: np.ndarray | float, start: np.ndarray) -> np.ndarray:
        """Desired end-point position(s), start + distance(t) u: shape (3,) or (N, 3)."""
        return np.asarray(start) + np.multiply.outer(self.distance(t), np.asarray(self.direction))

    def velocity(self, t: np.ndarray | float) -> np.ndarray:
        """Desired end-point velocity (eq. 22): shape (3,) or (N, 3)."""
        return np.multiply.outer(self.speed(t), np.asarray(self.direction))


@dataclass(frozen=True)
class TrajectoryConfig(Validated):
    """The desired end-point motion of eq. (22)-(24)."""

    SECTION: ClassVar[str] = "trajectory"

    distance_m: float = num(0.2, -1.0, 1.0, doc="x_f [m]")
    duration_s: float = num(3.0, 0.0, lo_open=True, doc="t_f [s]")
    direction: tuple[float, float, float] = (1.0, 0.0, 0.0)
    """The unit vector u of the motion in world coordinates (the paper: +x): 3 finite numbers, not all
    zero, scaled to unit length when the config is built (a vector within 1e-12 of unit length is kept)."""

    def _check(self) -> None:
        u = self.direction
        scale = max(abs(c) for c in u)
        if scale == 0.0:
            raise ParameterError(f"trajectory.direction = {list(u)!r} is the zero vector; give the direction of motion")
        norm = math.hypot(*u)
        if abs(norm - 1.0) > 1e-12:
            w = [c / scale for c in u]  # scaled first: no overflow or underflow in the norm
            n = math.hypot(*w)
            object.__setattr__(self, "direction", tuple(c / n for c in w))
