"""Issue 13 (dead peers) and issue 12 (namespaces): the driver tells a dead commander from a quiet one, and
moves whole under ``--ros-args -r __ns:=/left``.

Before, a controller that died left the driver at the watchdog's WARN, the same as a controller that only
paused; now once the node that commanded has left the graph the driver says ERROR naming it, until another
commands. Before, the driver's names were absolute: a namespace moved none of them.
"""

from __future__ import annotations

import pytest
from harness import wait_until

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402
from test_driver_node import Driver, expected_steps  # noqa: E402
from test_driver_sources import Streamer, command  # noqa: E402

from wrist_driver.emulator import DeviceEmulator  # noqa: E402
from wrist_interfaces.msg import TendonCommand  # noqa: E402

FIRST_LENGTH, SECOND_LENGTH = 0.099, 0.0985  # m: where each commander puts the motors


@pytest.fixture
def emulator():
    with DeviceEmulator(seed=11) as device:
        yield device


def test_a_commanding_node_that_died_is_an_error_naming_it_and_a_new_commander_clears_it(
    launch_node, ros_node, emulator
):
    driver = Driver(launch_node, ros_node, emulator.port, command_watchdog=0.1)  # the YAML's
    driver.activate()
    ros_node.node.destroy_publisher(driver.commands)  # the controller below is the only commander
    controller_node = rclpy.create_node("controller", context=ros_node.context)
    try:
        controller = controller_node.create_publisher(TendonCommand, "/wrist/tendon_command", 10)
        wait_until(lambda: driver.value("command_publishers") == "1", 20.0, "the controller matched")
        # Never commanded: nobody to miss, whatever the wait.
        status = driver.wait_for_level(DiagnosticStatus.OK)
        assert driver.value("command_source_gone") == "false" and driver.value("last_command_source") == ""
        stream = Streamer(ros_node, controller, FIRST_LENGTH)
        try:
            want = expected_steps([FIRST_LENGTH])[0]
            wait_until(lambda: emulator.targets[0] == want, 10.0, "the controller's target at the device")
        finally:
            stream.stop()
        # Quiet but there: the watchdog's WARN, no ERROR.
        status = wait_until(
            lambda: (s := driver.status()) is not None and "(holding)" in s.message and s, 10.0, "the hold"
        )
        assert status.level == DiagnosticStatus.WARN and driver.value("command_source_gone") == "false"
        assert "/controller" in driver.value("last_command_source")
    finally:
        controller_node.destroy_node()  # the controller dies
    status = driver.wait_for_level(DiagnosticStatus.ERROR, timeout=10.0)
    assert status.message.startswith("the commanding node /controller (publisher gid ")
    assert "is gone (no publisher left on /wrist/tendon_command); motors holding" in status.message
    values = {kv.key: kv.value for kv in status.values}
    assert values["command_source_gone"] == "true" and values["command_publishers"] == "0"
    assert values["motors_enabled"] == "true" and emulator.enabled  # held where they were, still enabled
    wait_until(
        lambda: "/diagnostics ERROR: the commanding node /controller" in driver.process.log(),
        10.0,
        "it logged",
    )
    # A new commander takes over: back to OK while it commands.
    successor = ros_node.publisher(TendonCommand, "/wrist/tendon_command")
    ros_node.wait_for_subscribers(successor, timeout=20.0)
    stream = Streamer(ros_node, successor, SECOND_LENGTH)
    try:
        want = expected_steps([SECOND_LENGTH])[0]
        wait_until(lambda: emulator.targets[0] == want, 10.0, "the new commander's target at the device")
        status = driver.wait_for_level(DiagnosticStatus.OK, timeout=10.0)
        assert "/test_probe" in {kv.key: kv.value for kv in status.values}["last_command_source"]
        assert driver.value("command_source_gone") == "false"
    finally:
        stream.stop()
    wait_until(lambda: "commanded again, by /test_probe" in driver.process.log(), 10.0, "the end logged")


def test_under_a_namespace_the_driver_takes_commands_there_publishes_there_and_tells_sources_apart(
    launch_node, ros_node, emulator
):
    driver = Driver(launch_node, ros_node, emulator.port, namespace="/left", command_watchdog=0.1)
    elsewhere = ros_node.publisher(TendonCommand, "/wrist/tendon_command")  # the root namespace's: not ours
    intruder_node = rclpy.create_node("intruder", context=ros_node.context)
    try:
        intruder = intruder_node.create_publisher(TendonCommand, "/left/wrist/tendon_command", 10)
        driver.activate()
        log = driver.process.log()
        assert "commands on /left/wrist/tendon_command" in log and "/left/wrist/motor_state" in log
        assert "diagnostics on /left/diagnostics" in log and "zero at /left/wrist_driver/zero" in log
        wait_until(lambda: intruder.get_subscription_count() >= 1, 20.0, "the intruder matched to the driver")
        assert elsewhere.get_subscription_count() == 0
        controller = Streamer(ros_node, driver.commands, FIRST_LENGTH)
        try:
            want = expected_steps([FIRST_LENGTH])[0]
            wait_until(lambda: emulator.targets[0] == want, 10.0, "/left/wrist/tendon_command at the device")
            driver.motor_state.wait_for(timeout=10.0)  # on /left/wrist/motor_state
            wait_until(lambda: driver.value("command_publishers") == "2", 10.0, "two publishers counted")
            elsewhere.publish(command(ros_node, SECOND_LENGTH))  # nobody listens there
            # The single-source check, with the publishers' nodes looked up under the namespace.
            intruder.publish(command(ros_node, SECOND_LENGTH))
            wait_until(lambda: driver.value("refused_second_source") == "1", 10.0, "the intruder refused")
            assert emulator.targets[0] == want
            assert "/test_probe" in driver.value("command_source")
            errors = [line for line in driver.process.log().splitlines() if "[ERROR]" in line]
            assert any(
                "/left/wrist/tendon_command from /intruder (publisher gid" in line and "/test_probe" in line
                for line in errors
            ), "\n".join(errors)
        finally:
            controller.stop()
        assert driver.value("refused_second_source") == "1"
        assert emulator.targets[0] == want  # the root namespace's command went nowhere
    finally:
        intruder_node.destroy_node()
