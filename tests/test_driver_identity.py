"""Issue 13, finding 6: the driver trusts only the boot of the device it knows, and zeroing turns no shaft.

Before: a second device on the driver's port was adopted, the old step counts restored onto it and its
motors enabled; after a reboot of the emulated board the saved counts were written back (the fresh wrist
sprang to 17.8°); and /wrist_driver/zero while inactive moved the simulated wrist from 20° to 0°. Now the
device's boot id (HELLO_REPLY, protocol 3) decides: the same boot carries on, another boot (a reboot, another
board) gets no old counts and no enable until re-zeroed, and the emulator's zeroing changes only counters.
"""

from __future__ import annotations

import pytest
from harness import wait_until

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402
from lifecycle_msgs.msg import Transition  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402
from test_driver_node import NODE, Driver, expected_steps  # noqa: E402

from wrist_driver.emulator import DeviceEmulator  # noqa: E402


@pytest.fixture
def emulator():
    with DeviceEmulator(seed=13) as device:
        yield device


@pytest.fixture
def driver(launch_node, ros_node, emulator):
    return Driver(launch_node, ros_node, emulator.port)


def move_and_settle(driver, emulator, length):
    driver.activate()
    driver.send([length] * 5)
    want = expected_steps([length])[0]
    wait_until(lambda: emulator.positions[0] == want and not emulator.moving, 10.0, f"the motors at {want}")
    # and the driver's own view of it (its last status)
    wait_until(lambda: driver.value("positions_known") == "true", 10.0, "the device's counts trusted")
    return want


def zero(driver):
    return driver.probe.call(Trigger, f"/{NODE}/zero", Trigger.Request(), timeout=20.0)


def test_a_reboot_mid_run_gets_no_old_counts_and_no_enable_until_zeroed(driver, emulator):
    want = move_and_settle(driver, emulator, 0.098)
    shafts = emulator.shaft_steps.tolist()
    boot = emulator.boot_id
    emulator.reset()  # the firmware reboots: counters at 0, the shafts where they were
    error = wait_until(
        lambda: (
            (s := driver.status()) is not None
            and s.level == DiagnosticStatus.ERROR
            and "re-zero" in s.message
            and s
        ),
        20.0,
        "an ERROR on /diagnostics asking for a re-zero",
    )
    assert "rebooted or replaced" in error.message and f"{boot:#010x}" in error.message
    assert driver.value("boot_id") == f"{emulator.boot_id:#010x}"
    assert driver.value("device_resets") == "1"
    assert emulator.positions.tolist() == [0, 0, 0, 0], "old step counts written onto the new boot"
    assert not emulator.enabled
    received = emulator.targets_received
    driver.send([0.099] * 5)  # a command meanwhile is refused, counted, and never reaches the device
    wait_until(lambda: driver.value("refused_positions_unknown") == "1", 10.0, "the refusal counted")
    assert emulator.targets_received == received and not emulator.enabled
    assert emulator.shaft_steps.tolist() == shafts
    # The operator re-zeroes (here: declares the pose the zero); the motors come back on, nothing moved.
    response = zero(driver)
    assert response.success, response.message
    wait_until(lambda: emulator.enabled, 10.0, "the motors enabled after the zeroing")
    assert emulator.shaft_steps.tolist() == shafts and emulator.positions.tolist() == [0, 0, 0, 0]
    driver.wait_for_level(DiagnosticStatus.OK)
    assert want != 0


def test_another_device_on_the_same_port_is_refused_the_old_counts(driver, emulator):
    move_and_settle(driver, emulator, 0.097)
    emulator.unplug()
    driver.wait_for_level(DiagnosticStatus.ERROR)
    with DeviceEmulator(emulator.port, seed=31) as other:  # another board appears on the same path
        error = wait_until(
            lambda: (s := driver.status()) is not None and "replaced" in s.message and s,
            20.0,
            "/diagnostics naming the device replaced",
        )
        assert error.level == DiagnosticStatus.ERROR
        assert driver.value("boot_id") == f"{other.boot_id:#010x}" != f"{emulator.boot_id:#010x}"
        assert other.handshaken and not other.enabled
        assert other.positions.tolist() == [0, 0, 0, 0] and other.targets_received == 0
        assert "re-zero" in driver.process.log()


def test_the_same_boot_after_a_lost_link_carries_on_with_its_counts(driver, emulator):
    want = move_and_settle(driver, emulator, 0.0985)
    emulator.unplug()
    driver.wait_for_level(DiagnosticStatus.ERROR)
    emulator.replug(reset=False)  # the USB link came back; the firmware kept running
    driver.wait_for_level(DiagnosticStatus.OK)
    wait_until(lambda: emulator.enabled, 10.0, "the motors enabled again")
    assert driver.value("same_boot_reconnects") == "1" and driver.value("device_resets") == "0"
    assert emulator.positions[0] == want


def test_zeroing_while_inactive_turns_no_shaft(driver, emulator):
    move_and_settle(driver, emulator, 0.0975)
    shafts = emulator.shaft_steps.tolist()
    assert any(shafts)
    assert driver.transition(Transition.TRANSITION_DEACTIVATE)
    response = zero(driver)
    assert response.success, response.message
    assert emulator.positions.tolist() == [0, 0, 0, 0]  # the counters are the zero now
    assert emulator.shaft_steps.tolist() == shafts  # the wrist did not move
