"""Wall-clock pacing: a loop rate limiter, and a pacer that holds simulated time to real time.

:class:`RateLimiter` regulates a loop to a fixed frequency the way loop-rate-limiters does: call
:meth:`RateLimiter.sleep` once per iteration; ``dt`` is the period and ``slack`` how much time was
left before the tick (negative: the loop is late). :class:`RealTimePacer` instead holds a
simulation, which may report its time at any rate (every control step, or once per chunk of
steps), to ``speed`` times wall-clock time. Both take the clock and the sleep function as
arguments so that tests can drive them with a fake clock.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable

from spacebot.errors import ParameterError

Clock = Callable[[], float]
Sleep = Callable[[float], None]


class RateLimiter:
    """Regulate a loop to ``frequency_hz`` (loop-rate-limiters' ``RateLimiter``).

    ``sleep()`` blocks until the next tick, then schedules the one after it; a loop that runs
    late is not made to catch up (the next tick is one period after the late one), so it never
    bursts. With ``warn=True`` a tick missed by more than one period gives a ``RuntimeWarning``.

    Attributes:
        dt: the period 1 / frequency_hz [s].
        slack: time that was left before the last tick when ``sleep`` was called [s]
            (negative when the loop was late).
        next_tick: clock time of the next tick [s].
    """

    def __init__(
        self,
        frequency_hz: float,
        *,
        name: str = "rate limiter",
        warn: bool = False,
        clock: Clock = time.perf_counter,
        sleep: Sleep = time.sleep,
    ) -> None:
        if not (frequency_hz > 0 and math.isfinite(frequency_hz)):
            raise ParameterError(f"{name}: frequency must be a positive number of Hz, got {frequency_hz}")
        self.name = name
        self.warn = warn
        self._clock, self._sleep = clock, sleep
        self._period = 1.0 / frequency_hz
        self.next_tick = clock() + self._period
        self.slack = 0.0

    @property
    def dt(self) -> float:
        """The period [s]."""
        return self._period

    @property
    def frequency_hz(self) -> float:
        return 1.0 / self._period

    def remaining(self) -> float:
        """Time until the next tick [s] (negative if it is past)."""
        return self.next_tick - self._clock()

    def sleep(self, block: bool = True) -> None:
        """Wait for the next tick (``block=False``: only reschedule), then schedule the one after."""
        now = self._clock()
        self.slack = self.next_tick - now
        if block and self.slack > 0.0:
            self._sleep(self.slack)
            now = self._clock()
        if self.warn and self.slack < -self._period:
            warnings.warn(f"{self.name} is late by {-1e3 * self.slack:.1f} ms", RuntimeWarning, stacklevel=2)
        self.next_tick = max(self.next_tick, now) + self._period


class RealTimePacer:
    """Hold a simulation to ``speed`` × wall-clock time.

    The first :meth:`wait` fixes the origin (the simulated time it is given, at the wall time of
    the call); every later ``wait(t)`` sleeps until ``origin_wall + (t - origin_t) / speed``.
    ``speed = 0`` (or infinity) never waits: as fast as possible. A simulation slower than
    ``speed`` is never slowed further and is not made to catch up in bursts either: the pacer
    shifts its origin so that it resumes pacing from where the simulation is.

    Calls less than ``tolerance_s`` ahead of their due time return at once, so a caller that
    reports every 2 ms step sleeps only about once per ``tolerance_s``.

    Attributes:
        speed: simulated seconds per wall-clock second (0: unpaced).
        slack: how far ahead of wall-clock time the last ``wait`` was, before sleeping [s]
            (negative: the simulation is behind).
    """

    def __init__(
        self,
        speed: float = 1.0,
        *,
        tolerance_s: float = 0.01,
        clock: Clock = time.perf_counter,
        sleep: Sleep = time.sleep,
    ) -> None:
        if not speed >= 0.0:
            raise ParameterError(f"speed must be >= 0 (0: as fast as possible), got {speed}")
        if not tolerance_s >= 0.0:
            raise ParameterError(f"tolerance_s must be >= 0, got {tolerance_s}")
        self.speed = float(speed)
        self.tolerance_s = tolerance_s
        self._clock, self._sleep = clock, sleep
        self._origin: tuple[float, float] | None = None  # (simulated time, wall time)
        self.slack = 0.0

    @property
    def paced(self) -> bool:
        """False when running as fast as possible."""
        return 0.0 < self.speed < math.inf

    def reset(self) -> None:
        """Forget the origin: the next ``wait`` starts pacing afresh."""
        self._origin = None

    def due(self, t: float) -> float:
        """Wall-clock time at which simulated time ``t`` is due (``-inf`` when unpaced)."""
        if not self.paced:
            return -math.inf
        if self._origin is None:
            self._origin = (t, self._clock())
        t0, wall0 = self._origin
        return wall0 + (t - t0) / self.speed

    def sim_time(self, wall: float) -> float | None:
        """The simulated time due at clock time ``wall`` (None before the first ``wait``, or unpaced)."""
        if not self.paced or self._origin is None:
            return None
        t0, wall0 = self._origin
        return t0 + (wall - wall0) * self.speed

    def wait(self, t: float) -> None:
        """Block until simulated time ``t`` is due."""
        if not self.paced:
            return
        now = self._clock()
        self.slack = self.due(t) - now
        if self.slack > self.tolerance_s:
            self._sleep(self.slack)
        elif self.slack < -max(self.tolerance_s, 0.1):
            # The simulation fell behind (slow step, a pause in the debugger): resume from here.
            self._origin = (t, now)
