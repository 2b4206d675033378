"""Issue 13, finding 5 (truthful diagnostics): the driver's /diagnostics never go silent and never claim more
than they know.

Before, motors_enabled=true was reported while the device was disconnected, and diagnostics on sim time went
silent when /clock stopped. Now /diagnostics run on the steady clock, say ERROR with the motors off while the
link is down, mark the device's values stale (with their age), and say so when sim time stands still.
"""

from __future__ import annotations

import pytest
from harness import wait_until

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402
from test_driver_node import Driver  # noqa: E402
from test_driver_watchdog import SimClock  # noqa: E402

from wrist_driver.emulator import DeviceEmulator  # noqa: E402

NODE = "wrist_driver"


@pytest.fixture
def emulator():
    with DeviceEmulator(seed=9) as device:
        yield device


def values(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def driver_statuses(driver):
    return [s for array in driver.diagnostics.snapshot() for s in array.status if s.name.startswith(NODE)]


def test_while_disconnected_the_driver_says_error_motors_off_and_its_device_values_stale(
    launch_node, ros_node, emulator
):
    driver = Driver(launch_node, ros_node, emulator.port, diagnostics_period=0.05)
    driver.activate()
    wait_until(lambda: driver.value("motors_enabled") == "true", 10.0, "the motors enabled")
    assert driver.value("device_status_stale") == "false"
    emulator.unplug()
    lost = driver.wait_for_level(DiagnosticStatus.ERROR)
    assert "disconnected" in lost.message
    first = values(lost)
    assert first["motors_enabled"] == "false"  # the last status said enabled: nothing confirms it now
    assert first["device_status_stale"] == "true"
    # the stale values' age grows with every report (it is the age of the last status the device sent)
    later = wait_until(
        lambda: (
            (s := driver.status()) is not None
            and float(values(s)["device_status_age_s"]) > float(first["device_status_age_s"])
            and s
        ),
        10.0,
        "a later report with an older status",
    )
    assert later.level == DiagnosticStatus.ERROR and values(later)["motors_enabled"] == "false"
    emulator.replug(reset=False)
    driver.wait_for_level(DiagnosticStatus.OK)
    wait_until(lambda: driver.value("motors_enabled") == "true", 10.0, "the motors enabled again")
    assert driver.value("device_status_stale") == "false"


def test_diagnostics_keep_their_period_after_the_sim_clock_stops_and_say_it_stands(
    launch_node, ros_node, emulator
):
    driver = Driver(launch_node, ros_node, emulator.port, use_sim_time=True, diagnostics_period=0.1)
    clock = SimClock(ros_node)
    ros_node.wait_for_subscribers(clock.publisher, timeout=20.0)
    driver.activate()

    def sim_time_runs():  # /clock advancing, as the simulated rig's does
        clock.advance(0.01)
        return (
            driver.value("node_clock_stalled_s") not in (None, "")
            and float(driver.value("node_clock_stalled_s")) < 0.5
        )

    wait_until(sim_time_runs, 20.0, "the driver seeing sim time move", interval=0.01)
    stopped_at = len(driver_statuses(driver))
    # /clock stops (the sim died): twenty more reports, every one on the steady clock's period
    reports = wait_until(
        lambda: (s := driver_statuses(driver)[stopped_at:]) and len(s) >= 20 and s,
        20.0,
        "20 reports after /clock stopped",
    )
    stalled = [float(values(s)["node_clock_stalled_s"]) for s in reports]
    assert stalled == sorted(stalled) and stalled[-1] > stalled[0]
    assert reports[-1].level == DiagnosticStatus.WARN
    assert "sim time has not advanced" in reports[-1].message
    assert values(reports[-1])["motors_enabled"] == "true"  # the device itself still answers
