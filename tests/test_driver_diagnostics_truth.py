"""Issue 13, finding 5 (truthful diagnostics): the driver's /diagnostics never go silent and never claim more
than they know.

Before, motors_enabled=true was reported while the device was disconnected, and diagnostics on sim time went
silent when /clock stopped. Now /diagnostics run on the steady clock, say ERROR with the motors off while the
link is down, mark the device's values stale (with their age), and say ERROR within a second when sim time
that ran stops (with the node clock's values marked stale).
"""

from __future__ import annotations

import threading
import time

import pytest
from harness import wait_until

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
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


def test_a_stopped_sim_clock_is_an_error_within_a_second_and_the_reports_go_on_at_their_period(
    launch_node, ros_node, emulator
):
    """Issue 13: "ERROR on /diagnostics within 1 s of /clock stopping". Measured on the test's steady clock,
    from the last /clock the test published to the arrival of the first ERROR: below 1 s plus one
    diagnostics period (the test's own latency is in it, and reports come at most once a period)."""
    period = 0.1
    driver = Driver(launch_node, ros_node, emulator.port, use_sim_time=True, diagnostics_period=period)
    arrivals = []  # (steady time of arrival, the driver's status)
    lock = threading.Lock()

    def arrived(array):
        now = time.monotonic()
        with lock:
            arrivals.extend((now, s) for s in array.status if s.name.startswith(NODE))

    ros_node.node.create_subscription(DiagnosticArray, "/diagnostics", arrived, 10)
    clock = SimClock(ros_node)
    ros_node.wait_for_subscribers(clock.publisher, timeout=20.0)
    driver.activate()
    last_clock = [0.0]

    def sim_time_runs():  # /clock advancing, as the simulated rig's does, and the driver content with it
        clock.advance(0.01)
        last_clock[0] = time.monotonic()
        status = driver.status()
        return (
            status is not None
            and status.level == DiagnosticStatus.OK
            and values(status)["node_clock_stalled_s"] not in ("", None)
            and float(values(status)["node_clock_stalled_s"]) < 0.2
        )

    wait_until(sim_time_runs, 20.0, "the driver seeing sim time move", interval=0.01)
    stopped = last_clock[0]

    # /clock stops (the sim died): an ERROR naming it, then reports on and on at the steady clock's period.
    def after_the_stop():
        with lock:
            return [(t, s) for t, s in arrivals if t > stopped]

    reports = wait_until(
        lambda: (r := after_the_stop()) and len(r) >= 20 and r, 20.0, "20 reports after /clock"
    )
    first_error = next(
        ((t, s) for t, s in reports if s.level == DiagnosticStatus.ERROR), (None, reports[-1][1])
    )
    assert first_error[0] is not None, (
        f"no ERROR after /clock stopped; the last report: {first_error[1].message}"
    )
    latency = first_error[0] - stopped
    assert latency < 1.0 + period, f"the first ERROR came {latency:.3f} s after the last /clock"
    status = first_error[1]
    assert status.message.startswith("no /clock for ") and "is the simulator running?" in status.message
    assert values(status)["node_clock_stale"] == "true"  # what is on the node clock stands with it
    later = [s for t, s in reports if t > first_error[0]]
    assert later and all(s.level == DiagnosticStatus.ERROR for s in later)  # until sim time runs again
    stalled = [float(values(s)["node_clock_stalled_s"]) for s in later]
    assert stalled == sorted(stalled) and stalled[-1] > stalled[0]
    assert values(later[-1])["motors_enabled"] == "true"  # the device itself still answers
    wait_until(lambda: "/diagnostics ERROR: no /clock for" in driver.process.log(), 10.0, "the stop logged")
