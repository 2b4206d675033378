"""Who may command the motors, how fast a command may move them, what happens when commands stop. ROS-free.

Every time here is in seconds on one clock: the node's, which is the clock the commands are stamped on (sim
time under the simulated rig, whose lockstep can hold it still: then nothing here times out, as nothing in
the loop moves either).

- :class:`RateLimiter`: between two consecutive commands each spool may move at most ``max_speed`` times
  the interval of their stamps (what the motor can follow); a command further away is limited to that
  distance, toward where it asked, and the caller counts it. The first command of a stream (after
  activation, a hold, a re-zero or a reconnect) is not limited: the firmware's own speed and acceleration
  limits ramp the motors to it. Time going back (a restarted sim) allows no motion until it runs forward.
- :class:`SourceArbiter`: one commanding publisher at a time. The first whose command arrives while none
  is active becomes the source; commands of any other are refused until the source has been silent for
  ``release_after`` (the command watchdog's timeout), or the caller releases it.
- :class:`CommandWatchdog`: armed by an accepted command; once none was accepted for ``timeout`` it trips
  once (the caller holds the motors where they are and counts it) and reports the silence until the next
  accepted command clears it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class RateLimit:
    """The outcome for one command: its spool angles (rad) after the limit, the motors limited (indices)
    and the fastest spool speed it implied (rad/s; 0 for the first command of a stream, inf for a jump at
    no time)."""

    angles: np.ndarray
    limited: tuple[int, ...]
    speed: float


class RateLimiter:
    """See the module docstring; ``max_speed`` in rad/s (the motors' shaft speed limit)."""

    def __init__(self, max_speed: float) -> None:
        if not max_speed > 0:
            raise ValueError(f"max_speed must be > 0 rad/s, got {max_speed}")
        self.max_speed = max_speed
        self._angles: np.ndarray | None = None
        self._stamp = 0.0

    def reset(self) -> None:
        """The next command starts a new stream (not limited)."""
        self._angles = None

    def limit(self, angles: np.ndarray, stamp: float) -> RateLimit:
        """Limit ``angles`` (rad, per motor) stamped ``stamp`` (s) against the previous command."""
        angles = np.asarray(angles, dtype=np.float64)
        if self._angles is None:
            self._angles, self._stamp = angles.copy(), stamp
            return RateLimit(angles, (), 0.0)
        interval = max(0.0, stamp - self._stamp)
        step = angles - self._angles
        largest = float(np.max(np.abs(step))) if step.size else 0.0
        speed = largest / interval if interval > 0 else (math.inf if largest > 0 else 0.0)
        reach = self.max_speed * interval
        # A relative tolerance for the float arithmetic of a command that is exactly at the limit.
        over = np.abs(step) > reach * (1.0 + 1e-9) + 1e-12
        limited = np.where(over, self._angles + np.sign(step) * reach, angles)
        self._angles, self._stamp = limited, stamp
        return RateLimit(limited, tuple(int(i) for i in np.flatnonzero(over)), speed)


class SourceArbiter:
    """See the module docstring. Sources are opaque strings (a publisher's gid); times in s."""

    def __init__(self, release_after: float) -> None:
        self.release_after = release_after
        self.active: str | None = None
        self.seen: set[str] = set()
        self._last: float | None = None

    def admit(self, source: str, now: float) -> bool:
        """True if ``source`` may command now (it is, or becomes, the active source)."""
        self.seen.add(source)
        if self.active is not None and source != self.active and not self._expired(now):
            return False
        self.active, self._last = source, now
        return True

    def release(self) -> None:
        self.active, self._last = None, None

    def _expired(self, now: float) -> bool:
        # Silent for release_after; a clock that went back (a restarted sim) says nothing about the
        # silence: released too.
        return self._last is None or not 0.0 <= now - self._last <= self.release_after


@dataclass
class CommandWatchdog:
    """See the module docstring; ``timeout`` in s."""

    timeout: float
    holds: int = 0
    holding: bool = False
    _last: float | None = field(default=None, repr=False)

    def fed(self, now: float) -> float | None:
        """An accepted command at ``now``: arms the watchdog; returns the silence (s) if it ends a hold."""
        ended = self.silence(now) if self.holding else None
        self._last, self.holding = now, False
        return ended

    def check(self, now: float) -> bool:
        """True once per silence, when no command was accepted for longer than ``timeout``."""
        if self._last is None or self.holding:
            return False
        if now < self._last:  # the clock went back (a restarted sim): measure the silence from here
            self._last = now
            return False
        if now - self._last > self.timeout:
            self.holding = True
            self.holds += 1
            return True
        return False

    def silence(self, now: float) -> float | None:
        """s since the last accepted command (None before the first)."""
        return None if self._last is None else max(0.0, now - self._last)

    def disarm(self) -> None:
        """Deactivated: no commands expected, nothing to hold."""
        self._last, self.holding = None, False
