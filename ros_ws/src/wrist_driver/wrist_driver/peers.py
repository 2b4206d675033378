"""Whether the driver's peers are still there, judged on the steady clock. ROS-free.

- :class:`ClockWatch`: the node's clock under ``use_sim_time`` is whatever ``/clock`` last said; sampled at
  a steady cadence, it tells how long (steady seconds) that value has stood still. A simulator that died, or
  paused, stops it; the node clock cannot tell, since its own time stops with it.
- :class:`CommanderWatch`: the publisher whose commands were last accepted (the controller). It is gone
  once no publisher is matched to the command topic any more, or once its gid is no longer among the
  topic's publishers in the graph (another publisher may remain). That is a dead peer, an ERROR; a
  commander that merely went quiet is the command watchdog's WARN. A driver that never had a commander
  has nobody to miss.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

COMMANDER_GRACE = 0.1  # s (steady) after an accepted command before its gid must be in the graph


class ClockWatch:
    """How long the node's clock has stood still, in steady seconds; ``observe`` it at a steady cadence."""

    def __init__(self) -> None:
        self.clock_ns: int | None = None  # the node clock's last value seen (None: not watched)
        self._since: float | None = None  # steady time that value was first seen

    def observe(self, clock_ns: int, steady: float) -> None:
        if clock_ns != self.clock_ns:
            self.clock_ns, self._since = clock_ns, steady

    def reset(self) -> None:
        """Not on sim time (any more): nothing to watch."""
        self.clock_ns = self._since = None

    def stalled_for(self, steady: float) -> float | None:
        """Steady s since the clock last changed (None: not watched). Resolution: the observing cadence."""
        return None if self._since is None else max(0.0, steady - self._since)

    @property
    def started(self) -> bool:
        """Sim time has started: the clock reads more than 0 (before the first /clock, or while the
        simulator holds it at 0 to start up, it reads 0)."""
        return bool(self.clock_ns)


class CommanderWatch:
    """The last publisher whose commands were accepted, and whether it has left the graph."""

    def __init__(self, grace: float = COMMANDER_GRACE) -> None:
        self.grace = grace
        self.source: str | None = None  # as the driver tells sources apart (a gid's text)
        self.identified = False  # ``source`` is a gid the graph lists (not just "the only publisher")
        self._last: float | None = None  # steady time of its last accepted command

    def commanded(self, source: str, identified: bool, steady: float) -> None:
        """A command from ``source`` was accepted at steady time ``steady``."""
        self.source, self.identified, self._last = source, identified, steady

    def forget(self) -> None:
        """Deactivated (or activated anew): no commander to miss."""
        self.source, self.identified, self._last = None, False, None

    def gone(self, matched: int, gids: Callable[[], Iterable[str]], steady: float) -> bool:
        """True if the commander is no longer there: ``matched`` publishers are matched to the command topic
        and ``gids()`` lists the gids (text) of the topic's publishers in the graph (asked only if needed)."""
        if self.source is None:
            return False
        if matched == 0:
            return True
        # The graph may list a publisher a moment after its first message arrived; no longer than this.
        if not self.identified or steady - self._last < self.grace:
            return False
        return self.source not in set(gids())
