"""The real driver node against the firmware itself behind a pty, not the Python emulator: the host build of
the C++ core, and the real ATmega2560 binary running in simavr."""

from __future__ import annotations

import math
import os
import signal
import sys
import time
from pathlib import Path

import pytest
from harness import wait_until

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from lifecycle_msgs.msg import Transition  # noqa: E402
from lifecycle_msgs.srv import ChangeState  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from wrist_interfaces.msg import TendonCommand  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "ros_ws" / "src" / "wrist_driver" / "test"))
from firmware_host import HostFirmware, SimulatedMega  # noqa: E402
from test_driver_node import (  # noqa: E402
    MICROSTEPS_PER_REV,
    REACHES,
    STEPS_PER_METRE,
    TEST_MAPPING,
    lifecycle_state,
)

from wrist_driver.device_model import FIRMWARE_VERSION  # noqa: E402


@pytest.fixture(params=["host_core", "simulated_mega"])
def firmware(request, tmp_path):
    make = HostFirmware if request.param == "host_core" else SimulatedMega
    device = make(tmp_path / "usb-wrist_firmware-if00")
    yield device
    device.stop()


def change_state(probe, transition_id):
    """A lifecycle transition, asked again if the request or its answer was lost to discovery (see
    test_driver_node.Driver.transition) and the state says it was not done."""
    request = ChangeState.Request()
    request.transition.id = transition_id
    for attempt in range(4):
        try:
            return probe.call(ChangeState, "/wrist_driver/change_state", request, timeout=10.0).success
        except AssertionError:
            if lifecycle_state(probe) == REACHES.get(transition_id):
                return True
            if attempt == 3:
                raise
    raise AssertionError("unreachable")


def driver_status(diagnostics, key):
    for array in reversed(diagnostics.snapshot()):
        for status in array.status:
            if status.name.startswith("wrist_driver"):
                return {kv.key: kv.value for kv in status.values}.get(key)
    return None


def test_driver_moves_the_firmware_steppers_to_the_commanded_steps(launch_node, ros_node, firmware):
    motor_state = ros_node.collect(JointState, "/wrist/motor_state")
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    commands = ros_node.publisher(TendonCommand, "/wrist/tendon_command")
    # One command, then the motors watched until they get there: the command watchdog out of the way.
    driver = launch_node(
        "wrist_driver",
        "driver_node",
        parameters={"port": firmware.port, "command_watchdog": 30.0, **TEST_MAPPING},
    )
    ros_node.wait_for_node("wrist_driver", timeout=20.0, process=driver)
    assert change_state(ros_node, Transition.TRANSITION_CONFIGURE), driver.log()
    assert change_state(ros_node, Transition.TRANSITION_ACTIVATE), driver.log()
    ros_node.wait_for_subscribers(commands, timeout=20.0)

    lengths = {"tendon_1": 0.096, "tendon_2": 0.1, "tendon_4": 0.1031, "tendon_5": 0.0995}
    message = TendonCommand(names=list(lengths), lengths=list(lengths.values()), tensions=[2.0] * 4)
    message.header.stamp = ros_node.node.get_clock().now().to_msg()
    commands.publish(message)

    want_steps = [round((0.1 - length) * STEPS_PER_METRE) for length in lengths.values()]
    want_angles = [steps * 2 * math.pi / MICROSTEPS_PER_REV for steps in want_steps]
    motor_state.wait_for(
        predicate=lambda m: (
            all(abs(a - b) < 1e-9 for a, b in zip(m.position, want_angles, strict=True))
            and not any(m.velocity)
        ),
        timeout=20.0,
    )

    version = wait_until(lambda: driver_status(diagnostics, "firmware_version"), 10.0, "firmware version")
    assert version == ".".join(map(str, FIRMWARE_VERSION))  # config.h's, as the emulator reports it


def test_command_rates_move_the_firmware_steppers_along_until_the_lead_ends(launch_node, ros_node, firmware):
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    motor_state = ros_node.collect(JointState, "/wrist/motor_state")
    commands = ros_node.publisher(TendonCommand, "/wrist/tendon_command")
    # One command, watched: the command watchdog out of the way.
    parameters = {"port": firmware.port, "autostart": True, "command_watchdog": 30.0, **TEST_MAPPING}
    driver = launch_node("wrist_driver", "driver_node", parameters=parameters)
    ros_node.wait_for_node("wrist_driver", timeout=20.0, process=driver)
    wait_until(lambda: driver_status(diagnostics, "motors_enabled") == "true", 20.0, "motors enabled")
    lead_ms = int(driver_status(diagnostics, "motion_lead_ms"))
    ros_node.wait_for_subscribers(commands, timeout=20.0)

    names = ["tendon_1", "tendon_2", "tendon_4", "tendon_5"]
    lengths, rates = [0.098, 0.1, 0.1, 0.1015], [-0.01, 0.004, 0.0, 0.0]  # m, m/s
    message = TendonCommand(names=names, lengths=lengths, tensions=[2.0] * 4, length_rates=rates)
    message.header.stamp = ros_node.node.get_clock().now().to_msg()
    commands.publish(message)

    # Each target moves along its velocity (millisteps/s) for the firmware's lead, then holds there.
    steps = [round((0.1 - length) * STEPS_PER_METRE) for length in lengths]
    velocities = [round(-rate * STEPS_PER_METRE * 1000) for rate in rates]
    held = [s + int(v * lead_ms / 1_000_000) for s, v in zip(steps, velocities, strict=True)]
    assert held != steps
    want_angles = [s * 2 * math.pi / MICROSTEPS_PER_REV for s in held]
    motor_state.wait_for(
        predicate=lambda m: (
            all(abs(a - b) < 1e-9 for a, b in zip(m.position, want_angles, strict=True))
            and not any(m.velocity)
        ),
        timeout=20.0,
    )


def test_firmware_watchdog_trip_is_counted_and_recovered_by_the_driver(launch_node, ros_node, firmware):
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    driver = launch_node("wrist_driver", "driver_node", parameters={"port": firmware.port, "autostart": True})
    ros_node.wait_for_node("wrist_driver", timeout=20.0, process=driver)
    wait_until(lambda: driver_status(diagnostics, "motors_enabled") == "true", 20.0, "motors enabled")
    os.kill(driver.pid, signal.SIGSTOP)
    try:
        # The stimulus is the host's silence itself (the firmware can only be observed through the driver).
        # 1.5 s: well past the 200 ms watchdog even when the simulated Mega (simavr) runs several times
        # slower than real time on a loaded machine (0.5 s missed the trip there).
        time.sleep(1.5)
    finally:
        os.kill(driver.pid, signal.SIGCONT)
    wait_until(lambda: driver_status(diagnostics, "watchdog_trips") == "1", 20.0, "the trip counted")
    wait_until(lambda: driver_status(diagnostics, "motors_enabled") == "true", 20.0, "motors re-enabled")
