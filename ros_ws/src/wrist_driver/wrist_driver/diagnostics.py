"""What the driver reports on /diagnostics, computed without ROS from the connection snapshot and counters.

Levels: ERROR while the device is disconnected or configure failed, or while active with the device's step
positions unknown (a reboot: the motors are held off until re-zeroed); WARN while unconfigured, while
inactive with the positions unknown, when the firmware's watchdog has tripped and the motors are off, or
when the last reply is older than ack_age_warn; OK otherwise. Every counter is reported, so nothing refused
or failed goes unseen. ``motors_enabled`` is the last confirmed state of a connected device: false while
disconnected (the firmware watchdog switches the motors off once the host goes quiet), whatever the last
status said.

:class:`RetryLog` decides which failures of a retried action (autostart's configure) are worth a log line.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from wrist_driver.commands import REFUSAL_CATEGORIES
from wrist_driver.connection import ConnectionState, Snapshot


class Level(enum.IntEnum):
    OK = 0
    WARN = 1
    ERROR = 2


@dataclass
class CommandCounters:
    received: int = 0
    accepted: int = 0
    feedforward_limited: int = 0  # accepted, with a velocity above max_speed limited to it
    refused: dict[str, int] = field(default_factory=lambda: dict.fromkeys(REFUSAL_CATEGORIES, 0))
    last_refusal: str = ""

    @property
    def refused_total(self) -> int:
        return sum(self.refused.values())


@dataclass(frozen=True)
class Report:
    level: Level
    message: str
    values: list[tuple[str, str]]


def driver_report(
    lifecycle_state: str,
    snapshot: Snapshot | None,
    commands: CommandCounters,
    now: float,
    ack_age_warn: float,
    configure_error: str = "",
    configure_failures: int = 0,
) -> Report:
    """Level, one-line message and key/values for the driver's DiagnosticStatus; ``now`` on the link clock."""
    values: list[tuple[str, str]] = [("lifecycle_state", lifecycle_state)]
    if snapshot is None:
        level, message = (
            (Level.ERROR, f"configure failed: {configure_error}")
            if configure_error
            else (
                Level.WARN,
                f"{lifecycle_state}: serial port closed",
            )
        )
    else:
        ack_age = None if snapshot.last_reply_time is None else now - snapshot.last_reply_time
        status = snapshot.status
        if snapshot.state == ConnectionState.DISCONNECTED:
            level, message = Level.ERROR, f"device disconnected, reconnecting: {snapshot.last_error}"
        elif not snapshot.positions_known:
            level = Level.ERROR if lifecycle_state == "active" else Level.WARN
            message = f"{snapshot.positions_problem}; motors held disabled"
        elif status is not None and status.watchdog_tripped and not status.enabled:
            level, message = Level.WARN, "firmware watchdog tripped: motors disabled"
        elif ack_age is not None and ack_age > ack_age_warn:
            level, message = Level.WARN, f"last reply {ack_age:.3f} s ago"
        else:
            level, message = Level.OK, f"{lifecycle_state}, connected"
        hello = snapshot.hello
        connected = snapshot.state == ConnectionState.CONNECTED
        values += [
            ("connection", snapshot.state.value),
            ("firmware_version", hello.firmware_version_text if hello else ""),
            ("protocol_version", str(hello.protocol_version) if hello else ""),
            ("microsteps_per_rev", str(hello.microsteps_per_rev) if hello else ""),
            ("motion_lead_ms", str(hello.motion_lead_ms) if hello else ""),
            ("boot_id", "" if snapshot.boot_id is None else f"{snapshot.boot_id:#010x}"),
            ("positions_known", str(snapshot.positions_known).lower()),
            ("motors_enabled", str(bool(connected and status and status.enabled)).lower()),
            ("last_ack_age_s", "" if ack_age is None else f"{ack_age:.4f}"),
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
            ("last_link_error", snapshot.last_error),
            ("last_target_failure", snapshot.last_failure),
        ]
        values += [
            (f"targets_failed_{key}", str(count))
            for key, count in sorted(snapshot.counters.failures_by_reason.items())
        ]
    values += [
        ("configure_failures", str(configure_failures)),
        ("commands_received", str(commands.received)),
        ("commands_accepted", str(commands.accepted)),
        ("commands_feedforward_limited", str(commands.feedforward_limited)),
        ("commands_refused", str(commands.refused_total)),
    ]
    values += [(f"refused_{category}", str(count)) for category, count in commands.refused.items()]
    values.append(("last_refusal", commands.last_refusal))
    return Report(level, message, values)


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
