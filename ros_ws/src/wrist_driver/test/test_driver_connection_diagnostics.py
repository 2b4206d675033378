"""What /diagnostics and the logs say about a lost connection and a retried configure (no ROS)."""

from wrist_driver.connection import ConnectionCounters, ConnectionState, Snapshot
from wrist_driver.diagnostics import CommandCounters, Level, RetryLog, driver_report
from wrist_driver.messages import HelloReply, Status, StatusFlag

HELLO = HelloReply(1, (1, 0, 0), 4, 1600, 200, 10000)


def snapshot(state):
    # The last status read before the link went: the motors were on then.
    status = Status(1000, StatusFlag.ENABLED, 0, 0, (0, 0, 0, 0), (0, 0, 0, 0))
    return Snapshot(state, HELLO, status, 9.99, 9.99, True, {}, 0, ConnectionCounters(), "link lost: EIO", "")


def values(snap, **kwargs):
    return dict(driver_report("active", snap, CommandCounters(), 10.0, 0.25, **kwargs).values)


def test_motors_are_not_reported_enabled_while_disconnected():
    assert values(snapshot(ConnectionState.CONNECTED))["motors_enabled"] == "true"
    assert values(snapshot(ConnectionState.DISCONNECTED))["motors_enabled"] == "false"
    assert values(snapshot(ConnectionState.CLOSED))["motors_enabled"] == "false"


def test_failed_configure_attempts_are_counted():
    report = driver_report(
        "unconfigured", None, CommandCounters(), 10.0, 0.25, "cannot open serial port '/dev/x'", 7
    )
    assert report.level == Level.ERROR
    assert dict(report.values)["configure_failures"] == "7"
    assert values(snapshot(ConnectionState.CONNECTED))["configure_failures"] == "0"


def test_a_retried_failure_is_logged_once_then_at_most_once_per_interval():
    log = RetryLog(interval=10.0)
    lines = [log.failed("no such port", t * 0.5) for t in range(45)]  # 22 s of retries every 0.5 s
    logged = [(i * 0.5, line) for i, line in enumerate(lines) if line is not None]
    assert [t for t, _ in logged] == [0.0, 10.0, 20.0]
    assert logged[0][1] == "no such port"
    assert logged[1][1] == "no such port (20 attempts failed in the last 10 s)"
    assert log.failures == 45


def test_success_reports_the_failures_and_starts_afresh():
    log = RetryLog(interval=10.0)
    log.failed("a", 0.0)
    log.failed("a", 1.0)
    assert log.succeeded() == 2
    assert log.failed("b", 2.0) == "b"  # a new run of failures is logged at once
