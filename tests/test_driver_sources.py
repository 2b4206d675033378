"""Issue 13, finding 2 (one commanding source): a second publisher's commands are refused, counted and named.

Before, a second publisher on /wrist/tendon_command moved the wrist to 6.9 deg against a 0 deg reference and
nothing reported it. Here a "controller" streams a command every 10 ms while an "intruder" node publishes
other targets on the same topic: the intruder's never reach the device, each is counted
(refused_second_source), an ERROR names the intruder's node, /diagnostics counts two publishers and warns;
once the controller has been silent for the command watchdog's timeout, the source is free again.
"""

from __future__ import annotations

import threading

import pytest
from harness import wait_until

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402
from test_driver_node import TENDONS, Driver, expected_steps  # noqa: E402

from wrist_driver.emulator import DeviceEmulator  # noqa: E402
from wrist_interfaces.msg import TendonCommand  # noqa: E402

CONTROLLER_LENGTH, INTRUDER_LENGTH = 0.099, 0.095  # m: where each would put the motors


@pytest.fixture
def emulator():
    with DeviceEmulator(seed=5) as device:
        yield device


def command(probe, length) -> TendonCommand:
    message = TendonCommand(names=list(TENDONS), lengths=[length] * 5, tensions=[2.0] * 5)
    message.header.stamp = probe.node.get_clock().now().to_msg()
    return message


class Streamer:
    """A publisher sending the same command every 10 ms (fresh stamps) on a thread of its own."""

    def __init__(self, probe, publisher, length):
        self._stop = threading.Event()
        self.sent = 0

        def run():
            while not self._stop.wait(0.01):
                publisher.publish(command(probe, length))
                self.sent += 1

        self._thread = threading.Thread(target=run, daemon=True)
        self._thread.start()

    def stop(self):
        self._stop.set()
        self._thread.join(timeout=5.0)


def test_a_second_publisher_is_refused_counted_and_named_and_takes_over_only_once_the_first_is_silent(
    launch_node, ros_node, emulator
):
    driver = Driver(launch_node, ros_node, emulator.port, command_watchdog=0.1)  # the YAML's
    intruder_node = rclpy.create_node("intruder", context=ros_node.context)
    try:
        intruder = intruder_node.create_publisher(TendonCommand, "/wrist/tendon_command", 10)
        driver.activate()
        wait_until(lambda: intruder.get_subscription_count() >= 1, 20.0, "the intruder matched to the driver")
        controller = Streamer(ros_node, driver.commands, CONTROLLER_LENGTH)
        try:
            want = expected_steps([CONTROLLER_LENGTH])[0]
            wait_until(lambda: emulator.targets[0] == want, 10.0, "the controller's target at the device")
            wait_until(lambda: driver.value("command_publishers") == "2", 10.0, "two publishers counted")
            received = emulator.targets_received
            for n in range(1, 6):  # one at a time: a burst would overrun the subscription's depth of 10
                intruder.publish(command(ros_node, INTRUDER_LENGTH))
                wait_until(
                    lambda n=n: int(driver.value("refused_second_source") or 0) == n,
                    10.0,
                    f"{n} intruder commands refused",
                )
            status = driver.wait_for_level(DiagnosticStatus.WARN)
            assert "second publisher refused" in status.message and "/intruder" in status.message
            assert emulator.targets_received > received  # the controller's kept coming meanwhile
            assert emulator.targets[0] == want  # and only the controller's
            assert "/test_probe" in driver.value("command_source")
            errors = [line for line in driver.process.log().splitlines() if "[ERROR]" in line]
            assert any("/intruder" in line and "/test_probe" in line for line in errors), "\n".join(errors)
            assert len(errors) < 5  # throttled
        finally:
            controller.stop()
        # The controller falls silent: the watchdog holds, the source is released, the intruder may command.
        wait_until(lambda: driver.value("command_watchdog_holds") == "1", 10.0, "the hold after the silence")
        wait_until(lambda: driver.value("command_source") == "", 10.0, "the source released")
        target = expected_steps([INTRUDER_LENGTH])[0]
        takeover = Streamer(ros_node, intruder, INTRUDER_LENGTH)
        try:
            wait_until(
                lambda: (
                    emulator.targets[0] == target and "/intruder" in (driver.value("command_source") or "")
                ),
                10.0,
                "the second publisher commanding once the first was silent",
            )
        finally:
            takeover.stop()
        assert driver.value("command_sources_seen") == "2"
    finally:
        intruder_node.destroy_node()


# -- in process: how the driver tells publishers apart (wrist_driver.publisher_gid) ---------------------


def spin_until(executor, predicate, what, timeout=10.0):
    wait_until(lambda: executor.spin_once(timeout_sec=0.01) or predicate(), timeout, what)


def test_each_message_comes_with_its_publisher_s_gid_and_a_layout_mismatch_falls_back(ros_domain):
    from wrist_driver import publisher_gid
    from wrist_driver.publisher_gid import PublisherAwareExecutor, gid_text, mark, taker

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain)
    node = rclpy.create_node("gid_listener", context=context)
    other = rclpy.create_node("gid_other", context=context)
    executor = PublisherAwareExecutor(context=context)
    executor.add_node(node)
    saved = publisher_gid._TAKER
    try:
        infos = []
        subscription = node.create_subscription(
            TendonCommand, "/gid_test", lambda message, info: infos.append(info), 10
        )
        mark(subscription)
        first = node.create_publisher(TendonCommand, "/gid_test", 10)
        second = other.create_publisher(TendonCommand, "/gid_test", 10)
        wait_until(lambda: subscription.get_publisher_count() == 2, 10.0, "both publishers matched")
        first.publish(TendonCommand())
        spin_until(executor, lambda: len(infos) == 1, "the first message")
        second.publish(TendonCommand())
        spin_until(executor, lambda: len(infos) == 2, "the second message")
        gids = {gid_text(e.endpoint_gid): e.node_name for e in node.get_publishers_info_by_topic("/gid_test")}
        assert [gids[gid_text(info["publisher_gid"])] for info in infos] == ["gid_listener", "gid_other"]
        assert taker().available
        # An rmw whose message info does not have the layout read: found out at the next take, for good.
        taker()._identifier = "rmw_of_another_layout"
        first.publish(TendonCommand())
        spin_until(executor, lambda: len(infos) == 3, "a message after the mismatch")
        assert "publisher_gid" not in infos[2] and not taker().available
        assert "does not have the layout of rmw 7" in taker().problem
        first.publish(TendonCommand())
        spin_until(executor, lambda: len(infos) == 4, "a message through rclpy's own take")
        assert "publisher_gid" not in infos[3]
    finally:
        publisher_gid._TAKER = saved
        executor.shutdown()
        other.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def test_without_gids_only_a_sole_publisher_commands(ros_domain, tmp_path):
    from rclpy.parameter import Parameter

    from wrist_driver.driver_node import DriverNode

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain)
    node = DriverNode(context=context, parameter_overrides=[Parameter("port", value=str(tmp_path / "tty"))])
    helper = rclpy.create_node("second_commander", context=context)
    try:
        node.create_publisher(TendonCommand, "/wrist/tendon_command", 10)
        assert node._source_of({}) == "the only publisher"
        helper.create_publisher(TendonCommand, "/wrist/tendon_command", 10)
        wait_until(lambda: node.command_subscription.get_publisher_count() == 2, 10.0, "two publishers")
        assert node._source_of({}) is None  # which of the two sent it is unknown: none commands
        assert (
            node._source_of({"publisher_gid": bytes(range(16))})
            == "00.01.02.03.04.05.06.07.08.09.0a.0b.0c.0d.0e.0f"
        )
    finally:
        helper.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
