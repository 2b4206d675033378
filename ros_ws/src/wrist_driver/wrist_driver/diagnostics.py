"""What the driver reports on /diagnostics, computed without ROS from the connection snapshot and counters.

Levels, the first that applies:

- ERROR: configure failed; the device is disconnected; active with the device's step positions unknown (a
  reboot: the motors are held off until re-zeroed). Then the dead peers, in any lifecycle state: on sim
  time that had started (read more than 0), the node clock has stood still for CLOCK_STOP_ERROR s of
  steady time ("no /clock for X s: is the simulator running?"; a paused simulator looks the same, and the
  count of /clock publishers tells the two apart); while active, the node that commanded has left the
  graph ("the commanding node ... is gone ...; motors holding").
- WARN: unconfigured; inactive with the positions unknown; the firmware's watchdog tripped and the motors
  are off; the last reply is older than ack_age_warn; the command watchdog holds the motors ("no command
  for X s (holding)": a commander that went quiet, still in the graph); another publisher's commands were
  refused within the last SECOND_SOURCE_WINDOW s; active on sim time that has not started for
  CLOCK_STALL_WARN s of wall time (no /clock yet, or the simulator holds it at 0 while it starts: nothing
  times out meanwhile); more than one publisher on the command topic.
- OK otherwise (a driver that never had a commander has none to miss).

Every counter is reported, so nothing refused, limited or failed goes unseen, and values that can go stale
say so: ``motors_enabled`` is the last confirmed state of a connected device (false while disconnected:
the firmware watchdog switches the motors off once the host goes quiet), ``device_status_stale`` is true
while the device values shown (its counters, positions) are from before the link was lost, and the ages of
the last status and of the last command are given on the wall clock (and the command's also on the node's);
``node_clock_stale`` is true while the node clock has stood still for CLOCK_STOP_ERROR s, so what is on it
(``last_command_age_s``, ``node_clock_s``, the header stamp) is from when it stopped.

:class:`RetryLog` decides which failures of a retried action (autostart's configure) are worth a log line.
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass, field

from wrist_driver.commands import REFUSAL_CATEGORIES
from wrist_driver.connection import ConnectionState, Snapshot

SECOND_SOURCE_WINDOW = 2.0  # s (wall) a refused second publisher keeps /diagnostics at WARN
CLOCK_STALL_WARN = 1.0  # s (wall) of a sim clock not yet started, while active, before /diagnostics says so
# s (steady) of a sim clock standing still, once started, before it is an ERROR: with the driver's 20 Hz
# watch of the clock and a report as soon as it is, a stopped /clock shows within 1 s (issue 13).
CLOCK_STOP_ERROR = 0.5


class Level(enum.IntEnum):
    OK = 0
    WARN = 1
    ERROR = 2


@dataclass
class CommandCounters:
    received: int = 0
    accepted: int = 0
    feedforward_limited: int = 0  # accepted, with a velocity above max_speed limited to it
    rate_limited: int = 0  # accepted, with a target further than max_speed x the stamp interval limited
    fastest: float = 0.0  # rad/s: the fastest spool speed a command implied against the one before
    refused: dict[str, int] = field(default_factory=lambda: dict.fromkeys(REFUSAL_CATEGORIES, 0))
    last_refusal: str = ""

    @property
    def refused_total(self) -> int:
        return sum(self.refused.values())


@dataclass(frozen=True)
class Supervision:
    """Who commands and whether commands come, for /diagnostics. Times in s."""

    envelope: str = ""  # the command envelope in force
    source: str = ""  # the commanding publisher ('' none)
    publishers: int = 0  # matched on the command topic
    sources_seen: int = 0  # distinct publishers whose commands arrived
    identity: str = ""  # how publishers are told apart, or why they cannot be
    second_source: str = ""  # another publisher refused within SECOND_SOURCE_WINDOW ('' none)
    watchdog_timeout: float = 0.0
    holding_for: float | None = None  # without an accepted command, while the watchdog holds
    holds: int = 0
    last_command_age: float | None = None  # on the node clock (sim time under the simulated rig)
    last_command_wall_age: float | None = None  # on the steady clock
    clock_stalled_for: float | None = None  # wall time the node's sim clock stood still (None: not sim)
    clock_time: float | None = None  # the node's sim clock (None: not sim); 0 until sim time starts
    clock_publishers: int | None = None  # publishers on /clock (None: not sim)
    command_topic: str = "/wrist/tendon_command"  # resolved (namespace, remapping)
    commander: str = ""  # the publisher whose commands were last accepted while active ('' none yet)
    commander_gone: bool = False  # ... and it has left the graph


@dataclass(frozen=True)
class Report:
    level: Level
    message: str
    values: list[tuple[str, str]]


def _age(value: float | None) -> str:
    return "" if value is None else f"{value:.4f}"


def clock_stopped(stalled: float | None, started: bool) -> bool:
    """Sim time, once started, has stood still for CLOCK_STOP_ERROR s (steady): /clock stopped."""
    return started and stalled is not None and stalled > CLOCK_STOP_ERROR


def driver_report(
    lifecycle_state: str,
    snapshot: Snapshot | None,
    commands: CommandCounters,
    now: float,
    ack_age_warn: float,
    configure_error: str = "",
    configure_failures: int = 0,
    supervision: Supervision | None = None,
    configuration: Sequence[tuple[str, str]] = (),
) -> Report:
    """Level, one-line message and key/values for the driver's DiagnosticStatus; ``now`` on the link clock.
    ``configuration``: key/values appended as they are (where the mapping comes from, its overrides)."""
    supervision = supervision or Supervision()
    values: list[tuple[str, str]] = [("lifecycle_state", lifecycle_state)]
    level, message = Level.OK, f"{lifecycle_state}, connected"
    if snapshot is None:
        level, message = (
            (Level.ERROR, f"configure failed: {configure_error}")
            if configure_error
            else (Level.WARN, f"{lifecycle_state}: serial port closed")
        )
    else:
        ack_age = None if snapshot.last_reply_time is None else now - snapshot.last_reply_time
        status_age = None if snapshot.status_time is None else now - snapshot.status_time
        status = snapshot.status
        connected = snapshot.state == ConnectionState.CONNECTED
        if snapshot.state == ConnectionState.DISCONNECTED:
            level, message = Level.ERROR, f"device disconnected, reconnecting: {snapshot.last_error}"
        elif not snapshot.positions_known:
            level = Level.ERROR if lifecycle_state == "active" else Level.WARN
            message = f"{snapshot.positions_problem}; motors held disabled"
        elif status is not None and status.watchdog_tripped and not status.enabled:
            level, message = Level.WARN, "firmware watchdog tripped: motors disabled"
        elif ack_age is not None and ack_age > ack_age_warn:
            level, message = Level.WARN, f"last reply {ack_age:.3f} s ago"
        hello = snapshot.hello
        values += [
            ("connection", snapshot.state.value),
            ("firmware_version", hello.firmware_version_text if hello else ""),
            ("protocol_version", str(hello.protocol_version) if hello else ""),
            ("microsteps_per_rev", str(hello.microsteps_per_rev) if hello else ""),
            ("motion_lead_ms", str(hello.motion_lead_ms) if hello else ""),
            ("boot_id", "" if snapshot.boot_id is None else f"{snapshot.boot_id:#010x}"),
            ("positions_known", str(snapshot.positions_known).lower()),
            ("motors_enabled", str(bool(connected and status and status.enabled)).lower()),
            ("last_ack_age_s", _age(ack_age)),
            ("device_status_age_s", _age(status_age)),
            ("device_status_stale", str(not connected or status is None).lower()),
            ("device_positions", "" if status is None else " ".join(str(p) for p in status.positions)),
            ("crc_errors_host", str(snapshot.host_crc_errors)),
            ("crc_errors_device", str(status.crc_errors) if status else ""),
            ("retries", str(snapshot.link_stats.get("retries", 0))),
            ("timeouts", str(snapshot.link_stats.get("timeouts", 0))),
            ("naks", str(snapshot.link_stats.get("naks", 0))),
            ("stale_replies", str(snapshot.link_stats.get("stale_replies", 0))),
            ("watchdog_trips", str(snapshot.counters.watchdog_trips)),
            ("device_watchdog_trips", str(status.watchdog_trips) if status else ""),
            ("connects", str(snapshot.counters.connects)),
            ("disconnects", str(snapshot.counters.disconnects)),
            ("device_resets", str(snapshot.counters.device_resets)),
            ("same_boot_reconnects", str(snapshot.counters.same_boot_reconnects)),
            ("targets_sent", str(snapshot.counters.targets_sent)),
            ("targets_superseded", str(snapshot.counters.targets_superseded)),
            ("targets_failed", str(snapshot.counters.targets_failed)),
            ("status_polls_requested", str(snapshot.counters.status_polls_requested)),
            ("status_polls_answered", str(snapshot.counters.status_polls_answered)),
            ("status_polls_superseded", str(snapshot.counters.status_polls_superseded)),
            ("status_polls_dropped", str(snapshot.counters.status_polls_dropped)),
            ("last_link_error", snapshot.last_error),
            ("last_target_failure", snapshot.last_failure),
        ]
        values += [
            (f"targets_failed_{key}", str(count))
            for key, count in sorted(snapshot.counters.failures_by_reason.items())
        ]
    if level < Level.ERROR:
        fault = _peer_fault(lifecycle_state, supervision)
        if fault:
            level, message = Level.ERROR, fault
    if level == Level.OK:
        level, message = _supervision_level(lifecycle_state, supervision, message)
    values += [
        ("configure_failures", str(configure_failures)),
        ("commands_received", str(commands.received)),
        ("commands_accepted", str(commands.accepted)),
        ("commands_feedforward_limited", str(commands.feedforward_limited)),
        ("commands_rate_limited", str(commands.rate_limited)),
        ("fastest_command_rad_s", f"{commands.fastest:.3f}"),
        ("commands_refused", str(commands.refused_total)),
    ]
    values += [(f"refused_{category}", str(count)) for category, count in commands.refused.items()]
    values += [
        ("last_refusal", commands.last_refusal),
        ("command_envelope", supervision.envelope),
        ("command_source", supervision.source),
        ("command_publishers", str(supervision.publishers)),
        ("command_sources_seen", str(supervision.sources_seen)),
        ("command_source_identity", supervision.identity),
        ("command_watchdog_s", f"{supervision.watchdog_timeout:g}"),
        ("command_watchdog_holding", str(supervision.holding_for is not None).lower()),
        ("command_watchdog_holds", str(supervision.holds)),
        ("last_command_age_s", _age(supervision.last_command_age)),
        ("last_command_wall_age_s", _age(supervision.last_command_wall_age)),
        ("node_clock_stalled_s", _age(supervision.clock_stalled_for)),
        ("node_clock_stale", str(_clock_stale(supervision)).lower()),
        ("node_clock_s", "" if supervision.clock_time is None else f"{supervision.clock_time:.4f}"),
        (
            "clock_publishers",
            "" if supervision.clock_publishers is None else str(supervision.clock_publishers),
        ),
        ("last_command_source", supervision.commander),
        ("command_source_gone", str(supervision.commander_gone).lower()),
    ]
    values += list(configuration)
    return Report(level, message, values)


def _clock_stale(supervision: Supervision) -> bool:
    stalled = supervision.clock_stalled_for
    return stalled is not None and stalled > CLOCK_STOP_ERROR


def _peer_fault(lifecycle_state: str, supervision: Supervision) -> str:
    """Why a peer the driver depends on is dead ('' none): the simulator's /clock, the commanding node."""
    stalled, started = supervision.clock_stalled_for, bool(supervision.clock_time)
    if clock_stopped(stalled, started):
        publishers = supervision.clock_publishers
        if publishers == 0:
            who = "no publisher on /clock"
        elif publishers is None:
            who = "publishers on /clock unknown"
        else:
            who = f"{publishers} publisher{'s' if publishers != 1 else ''} on /clock: paused or stuck?"
        return (
            f"no /clock for {stalled:.1f} s (sim time stands at {supervision.clock_time:.3f} s; {who}): "
            "is the simulator running?"
        )
    if lifecycle_state == "active" and supervision.commander_gone:
        topic = supervision.command_topic
        where = (
            f"no publisher left on {topic}"
            if supervision.publishers == 0
            else f"not among the {supervision.publishers} publisher(s) on {topic}"
        )
        held = "holding" if supervision.holding_for is not None else "at its last command's targets"
        return f"the commanding node {supervision.commander or 'unknown'} is gone ({where}); motors {held}"
    return ""


def _supervision_level(lifecycle_state: str, supervision: Supervision, ok_message: str) -> tuple[Level, str]:
    """WARN for what the command supervision sees (the device itself being fine), else OK."""
    if supervision.holding_for is not None:
        return Level.WARN, f"no command for {supervision.holding_for:.3f} s (holding)"
    if supervision.second_source:
        return Level.WARN, (
            f"commands from a second publisher refused: {supervision.second_source} (only "
            f"{supervision.source or 'the first'} commands)"
        )
    stalled = supervision.clock_stalled_for
    if lifecycle_state == "active" and stalled is not None and stalled > CLOCK_STALL_WARN:
        return Level.WARN, (
            f"sim time has not advanced for {stalled:.1f} s (it has not started: no /clock yet, or the "
            "simulator holds it at 0 while it starts): the command watchdog waits for it"
        )
    if supervision.publishers > 1:
        return Level.WARN, (
            f"{supervision.publishers} publishers on {supervision.command_topic}; only "
            f"{supervision.source or 'the first to command'} commands"
        )
    return Level.OK, ok_message


class RetryLog:
    """Which failures of a retried action to log: the first at once, then at most one per ``interval`` s.

    ``failed(reason, now)`` returns the line to log (the reason, with the attempts failed since the previous
    line) or None to stay quiet; ``succeeded()`` returns how many attempts failed before and starts afresh.
    """

    def __init__(self, interval: float = 10.0) -> None:
        self.interval = interval
        self.failures = 0
        self._unreported = 0
        self._last_line: float | None = None

    def failed(self, reason: str, now: float) -> str | None:
        self.failures += 1
        if self._last_line is not None and now - self._last_line < self.interval:
            self._unreported += 1
            return None
        line = reason
        if self._unreported:
            line += f" ({self._unreported + 1} attempts failed in the last {now - self._last_line:.0f} s)"
        self._last_line, self._unreported = now, 0
        return line

    def succeeded(self) -> int:
        failures = self.failures
        self.failures, self._unreported, self._last_line = 0, 0, None
        return failures
