"""Issue 13, findings 2 and 5 (the command watchdog): when commands stop, the driver holds and says so.

Before, a dead controller was invisible in the driver's diagnostics and its last command stood. Now no
accepted command for command_watchdog (0.1 s, the YAML's) while active makes the driver hold the motors where
they are, count it and report WARN "no command for X s (holding)" until commands resume. It runs on the
node's clock, the one the commands are stamped on: under sim time a /clock that stands still (the simulated
rig paused) trips nothing, and the watchdog trips once sim time has run on without commands. The still
clock itself is an ERROR on /diagnostics (issue 13: a dead /clock shows within 1 s; a paused one looks the
same to the driver), gone once sim time runs again.
"""

from __future__ import annotations

import pytest
from harness import wait_until

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from test_driver_node import TENDONS, Driver, expected_steps  # noqa: E402

from wrist_driver.emulator import DeviceEmulator  # noqa: E402
from wrist_interfaces.msg import TendonCommand  # noqa: E402


@pytest.fixture
def emulator():
    with DeviceEmulator(seed=8) as device:
        yield device


def test_no_command_for_the_timeout_holds_the_motors_where_they_are_and_warns(
    launch_node, ros_node, emulator
):
    # At 0.5 rad/s the 1.67 rad move to the far target takes 3.3 s: it is under way when commands stop.
    driver = Driver(
        launch_node, ros_node, emulator.port, command_watchdog=0.1, max_speed=0.5, diagnostics_period=0.05
    )
    driver.activate()
    far = expected_steps([0.09])[0]
    moving = emulator.targets_received
    driver.send([0.09] * 5)
    wait_until(lambda: emulator.moving and emulator.targets[0] == far, 10.0, "the motors on their way")
    assert emulator.targets_received == moving + 1
    # ... and then nothing more: the controller died.
    status = wait_until(
        lambda: (s := driver.status()) is not None and "(holding)" in s.message and s,
        10.0,
        "the hold reported",
    )
    assert status.level == DiagnosticStatus.WARN and status.message.startswith("no command for ")
    assert (
        driver.value("command_watchdog_holds") == "1" and driver.value("command_watchdog_holding") == "true"
    )
    wait_until(lambda: not emulator.moving, 10.0, "the motors at rest")
    held = emulator.positions[0]
    assert 0 < held < far / 2, f"held at {held} steps, the command's target was {far}"
    assert emulator.targets[0] == held  # the hold's target: where they were, not the last command's
    assert emulator.enabled  # held, not dropped
    assert "holding the motors where they are" in driver.process.log()
    # Commands resume: the hold ends, the report with it.
    driver.send([0.0995] * 5)
    wait_until(lambda: driver.value("command_watchdog_holding") == "false", 10.0, "the hold ended")
    assert "commands resumed after" in driver.process.log()


class SimClock:
    """/clock published by the test: sim time that moves only when told to."""

    def __init__(self, probe, start_ns: int = 1_000_000_000_000):
        self.probe = probe
        self.now_ns = start_ns
        self.publisher = probe.publisher(Clock, "/clock")

    def publish(self):
        message = Clock()
        message.clock.sec, message.clock.nanosec = divmod(self.now_ns, 1_000_000_000)
        self.publisher.publish(message)

    def advance(self, seconds: float):
        self.now_ns += round(seconds * 1e9)
        self.publish()

    def command(self, length: float) -> TendonCommand:
        message = TendonCommand(names=list(TENDONS), lengths=[length] * 5, tensions=[2.0] * 5)
        message.header.stamp.sec, message.header.stamp.nanosec = divmod(self.now_ns, 1_000_000_000)
        return message


def test_a_paused_sim_clock_trips_nothing_and_sim_time_without_commands_does(launch_node, ros_node, emulator):
    driver = Driver(
        launch_node, ros_node, emulator.port, use_sim_time=True, command_watchdog=0.1, diagnostics_period=0.05
    )
    clock = SimClock(ros_node)
    ros_node.wait_for_subscribers(clock.publisher, timeout=20.0)
    driver.activate()

    def on_our_clock():  # /clock is best effort: say it until the driver's stamps show it heard
        clock.publish()
        array = driver.diagnostics.snapshot()[-1:] or [None]
        return (
            array[0] is not None
            and array[0].header.stamp.sec * 1_000_000_000 + array[0].header.stamp.nanosec == clock.now_ns
        )

    wait_until(on_our_clock, 20.0, "the driver on the test's sim time", interval=0.05)
    # The loop in lockstep: /clock 10 ms on, a command stamped then, the next step once it reached the device.
    for _ in range(30):
        received = emulator.targets_received
        clock.advance(0.01)

        def arrived(received=received):
            if emulator.targets_received > received:
                return True
            clock.publish()  # (again, should the last one have been lost)
            driver.commands.publish(clock.command(0.0995))
            return False

        wait_until(arrived, 10.0, "the command at the device", interval=0.02)
    # The sim pauses: neither /clock nor commands, for over half a second of wall time as the driver measures it.
    received = emulator.targets_received
    status = wait_until(
        lambda: (s := driver.status()) is not None and s.message.startswith("no /clock for ") and s,
        20.0,
        "the still sim clock reported",
    )
    assert status.level == DiagnosticStatus.ERROR and "is the simulator running?" in status.message
    assert "1 publisher on /clock" in status.message  # the test's publisher is there, only silent
    assert float(driver.value("node_clock_stalled_s")) > 0.5  # an ERROR from 0.5 s on (4 decimals)
    assert driver.value("node_clock_stale") == "true"
    assert driver.value("command_watchdog_holds") == "0"  # a paused sim is not a dead controller
    assert emulator.targets_received == received  # no hold was sent

    # Sim time runs on without commands: the watchdog trips once it passes the timeout.
    def advanced_until_held():
        if driver.value("command_watchdog_holds") == "1":
            return True
        clock.advance(0.02)
        return False

    wait_until(advanced_until_held, 20.0, "a hold while sim time runs on without commands", interval=0.05)
    wait_until(lambda: emulator.targets_received == received + 1, 10.0, "the hold's SET_MOTION at the device")
    silence = float(driver.process.log().split("no command for ")[1].split(" s")[0])
    assert silence >= 0.1  # of sim time (printed to the ms), though seconds of wall time had passed before

    # Sim time running (on) ends the ERROR: what is left is the hold's WARN.
    def running_and_no_error():
        clock.advance(0.02)
        return (s := driver.status()) is not None and s.level != DiagnosticStatus.ERROR and s

    status = wait_until(running_and_no_error, 10.0, "the ERROR gone with sim time running", interval=0.05)
    assert status.level == DiagnosticStatus.WARN and "(holding)" in status.message
    assert {kv.key: kv.value for kv in status.values}["node_clock_stale"] == "false"
