"""What /diagnostics says in each situation (wrist_driver.diagnostics, no ROS)."""

import dataclasses

import pytest

from wrist_driver.connection import ConnectionCounters, ConnectionState, Snapshot
from wrist_driver.diagnostics import CommandCounters, Level, Supervision, driver_report
from wrist_driver.messages import HelloReply, Status, StatusFlag

HELLO = HelloReply(1, (1, 0, 0), 4, 1600, 200, 10000)


def snapshot(state=ConnectionState.CONNECTED, flags=StatusFlag.ENABLED, last_reply=9.99, error=""):
    status = Status(1000, flags, 0, 0, (0, 0, 0, 0), (0, 0, 0, 0))
    return Snapshot(
        state, HELLO, status, 9.99, last_reply, True, {"retries": 2}, 3, ConnectionCounters(), error, ""
    )


def report(snap, configure_error="", supervision=None, state="active"):
    return driver_report(state, snap, CommandCounters(), 10.0, 0.25, configure_error, 0, supervision)


def test_a_healthy_link_is_ok_and_names_the_firmware():
    result = report(snapshot())
    values = dict(result.values)
    assert result.level == Level.OK
    assert (values["firmware_version"], values["retries"], values["crc_errors_host"]) == ("1.0.0", "2", "3")


def test_a_disconnected_device_is_an_error_with_the_reason():
    result = report(snapshot(state=ConnectionState.DISCONNECTED, error="link lost: EIO"))
    assert result.level == Level.ERROR
    assert "link lost: EIO" in result.message


def test_a_tripped_watchdog_with_motors_off_is_a_warning():
    assert report(snapshot(flags=StatusFlag.WATCHDOG_TRIPPED)).level == Level.WARN


def test_an_old_last_reply_is_a_warning():
    assert report(snapshot(last_reply=9.0)).level == Level.WARN


def test_a_failed_configure_is_an_error_naming_why():
    result = report(None, configure_error="cannot open serial port '/dev/x'")
    assert result.level == Level.ERROR
    assert "/dev/x" in result.message


def test_every_refusal_category_is_reported_even_at_zero():
    keys = dict(report(snapshot()).values)
    for category in (
        "inactive",
        "disconnected",
        "positions_unknown",
        "second_source",
        "stale",
        "size",
        "names",
        "not_finite",
        "tension",
        "length",
        "travel",
    ):
        assert keys[f"refused_{category}"] == "0"
    for key in ("commands_rate_limited", "command_watchdog_holds", "command_publishers", "command_source"):
        assert key in keys


def test_unknown_positions_are_an_error_while_active_and_a_warning_while_inactive():
    snap = dataclasses.replace(
        snapshot(), positions_known=False, positions_problem="device rebooted or replaced: re-zero needed"
    )
    active, inactive = report(snap), report(snap, state="inactive")
    assert (active.level, inactive.level) == (Level.ERROR, Level.WARN)
    assert "re-zero needed" in active.message and "motors held disabled" in active.message
    assert dict(active.values)["positions_known"] == "false"


def test_device_values_are_marked_stale_while_disconnected():
    connected, lost = (
        dict(report(snapshot()).values),
        dict(report(snapshot(ConnectionState.DISCONNECTED)).values),
    )
    assert (connected["device_status_stale"], lost["device_status_stale"]) == ("false", "true")
    assert lost["motors_enabled"] == "false"  # the last status said enabled; nothing confirms it now
    assert lost["device_status_age_s"] == "0.0100"


@pytest.mark.parametrize(
    ("supervision", "fragment"),
    [
        (Supervision(holding_for=0.25, holds=1), "no command for 0.250 s (holding)"),
        (
            Supervision(source="/wrist_controller", second_source="/intruder"),
            "second publisher refused: /intruder",
        ),
        (Supervision(clock_stalled_for=3.0), "sim time has not advanced for 3.0 s"),
        (Supervision(publishers=2, source="/wrist_controller"), "2 publishers on /wrist/tendon_command"),
    ],
)
def test_what_the_command_supervision_sees_is_a_warning(supervision, fragment):
    result = report(snapshot(), supervision=supervision)
    assert result.level == Level.WARN
    assert fragment in result.message


def test_a_device_error_outranks_the_supervision():
    result = report(snapshot(state=ConnectionState.DISCONNECTED), supervision=Supervision(holding_for=1.0))
    assert result.level == Level.ERROR and "disconnected" in result.message
    assert dict(result.values)["command_watchdog_holding"] == "true"


def test_a_still_sim_clock_while_inactive_or_briefly_is_no_warning():
    assert report(snapshot(), supervision=Supervision(clock_stalled_for=0.5)).level == Level.OK
    assert (
        report(snapshot(), supervision=Supervision(clock_stalled_for=9.0), state="inactive").level == Level.OK
    )


# -- the dead peers: a stopped /clock, the commanding node gone --------------------------------------------


def test_a_stopped_sim_clock_is_an_error_in_every_state_naming_clock_and_marks_its_values_stale():
    stopped = Supervision(clock_stalled_for=0.6, clock_time=12.5, clock_publishers=0)
    for state in ("active", "inactive", "unconfigured"):
        snap = None if state == "unconfigured" else snapshot()
        result = report(snap, supervision=stopped, state=state)
        assert result.level == Level.ERROR, state
        assert (
            result.message.startswith("no /clock for 0.6 s") and "is the simulator running?" in result.message
        )
        assert "no publisher on /clock" in result.message and "12.500" in result.message
        values = dict(result.values)
        assert (values["node_clock_stale"], values["node_clock_s"], values["clock_publishers"]) == (
            "true",
            "12.5000",
            "0",
        )
    paused = report(snapshot(), supervision=dataclasses.replace(stopped, clock_publishers=1))
    assert "1 publisher on /clock: paused or stuck?" in paused.message


def test_a_sim_clock_still_briefly_or_not_started_is_no_error():
    brief = report(
        snapshot(), supervision=Supervision(clock_stalled_for=0.4, clock_time=12.5, clock_publishers=1)
    )
    assert brief.level == Level.OK and dict(brief.values)["node_clock_stale"] == "false"
    # At 0: no /clock yet, or the simulator holding it there while it starts: the start-up is no ERROR.
    waiting = report(
        snapshot(), supervision=Supervision(clock_stalled_for=3.0, clock_time=0.0, clock_publishers=1)
    )
    assert waiting.level == Level.WARN and "has not started" in waiting.message
    assert dict(waiting.values)["node_clock_stale"] == "true"
    # On system time there is no sim clock to watch.
    system = dict(report(snapshot(), supervision=Supervision()).values)
    assert (system["node_clock_stale"], system["node_clock_s"], system["clock_publishers"]) == (
        "false",
        "",
        "",
    )


def test_a_device_error_outranks_a_stopped_clock():
    stopped = Supervision(clock_stalled_for=5.0, clock_time=1.0, clock_publishers=0)
    result = report(snapshot(state=ConnectionState.DISCONNECTED, error="EIO"), supervision=stopped)
    assert result.level == Level.ERROR and "disconnected" in result.message
    assert dict(result.values)["node_clock_stale"] == "true"


def test_the_commanding_node_gone_is_an_error_naming_it_and_a_quiet_one_only_a_warning():
    quiet = Supervision(
        commander="/wrist_controller (publisher gid 01)", publishers=1, holding_for=0.3, holds=1
    )
    assert report(snapshot(), supervision=quiet).level == Level.WARN
    gone = dataclasses.replace(quiet, publishers=0, commander_gone=True)
    result = report(snapshot(), supervision=gone)
    assert result.level == Level.ERROR
    assert result.message == (
        "the commanding node /wrist_controller (publisher gid 01) is gone (no publisher left on "
        "/wrist/tendon_command); motors holding"
    )
    values = dict(result.values)
    assert values["command_source_gone"] == "true" and values["last_command_source"].startswith(
        "/wrist_controller"
    )
    assert values["motors_enabled"] == "true"  # holding: still enabled, as the device says
    other = report(
        snapshot(),
        supervision=dataclasses.replace(gone, publishers=1, command_topic="/left/wrist/tendon_command"),
    )
    assert "not among the 1 publisher(s) on /left/wrist/tendon_command" in other.message
    # Deactivated, nobody is expected to command: no ERROR.
    idle = dataclasses.replace(gone, holding_for=None)  # the watchdog is disarmed while inactive
    assert report(snapshot(), supervision=idle, state="inactive").level == Level.OK


def test_the_command_topic_named_is_the_resolved_one():
    result = report(
        snapshot(), supervision=Supervision(publishers=2, command_topic="/left/wrist/tendon_command")
    )
    assert "2 publishers on /left/wrist/tendon_command" in result.message
