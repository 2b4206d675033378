"""The driver's /wrist/motor_state on sim time (status_clock node): at every /clock step, one motor state
stamped with that step's time that holds the device's state at that time.

The test plays the simulated rig's lockstep: it steps an emulated device (autostep off, its clock the test's
sim time), publishes /clock t_k, holds the device at t_k until the driver's motor state stamped t_k came, and
only then steps on. Before, the driver polled STATUS on the wall clock and republished the newest reply on a
node-clock timer: which step's state a motor state carried, and whether a step had one, depended on the load.
"""

from __future__ import annotations

import math

import pytest
from harness import wait_until

rclpy = pytest.importorskip("rclpy")
from rosgraph_msgs.msg import Clock  # noqa: E402
from test_driver_node import MICROSTEPS_PER_REV, TENDONS, Driver, expected_steps  # noqa: E402

from wrist_driver.emulator import DeviceEmulator  # noqa: E402
from wrist_interfaces.msg import TendonCommand  # noqa: E402

STEP_NS = 10_000_000  # the sim graph's clock_period and the driver's status_period there: 10 ms
STEPS_PER_RADIAN = MICROSTEPS_PER_REV / (2 * math.pi)


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _time(nanoseconds: int, message):
    message.sec, message.nanosec = divmod(nanoseconds, 1_000_000_000)
    return message


@pytest.mark.timeout(300)
def test_on_sim_time_one_motor_state_per_clock_step_stamped_then_holds_the_device_state_then(
    launch_node, ros_node
):
    sim_time = [0.0]
    with DeviceEmulator(autostep=False, clock=lambda: sim_time[0], seed=9) as emulator:
        driver = Driver(
            launch_node, ros_node, emulator.port, use_sim_time=True, status_clock="node", status_period=0.01
        )
        clock = ros_node.publisher(Clock, "/clock")
        ros_node.wait_for_subscribers(clock, timeout=20.0)
        driver.activate()
        wait_until(lambda: emulator.enabled, 10.0, "the motors enabled")
        expected: dict[int, tuple[list[int], list[int]]] = {}
        target = expected_steps([0.095])[0]  # motor_1 reels 5 mm in: some 0.15 s of motion
        for k in range(1, 41):
            t_ns = k * STEP_NS
            sim_time[0] = t_ns * 1e-9
            emulator.step(0.01)
            # The device holds still at t_k (as the rig holds it) until the driver's motor state came.
            expected[t_ns] = (emulator.positions.tolist(), emulator.velocities.tolist())
            if k == 3:  # the command of this step: it changes no state the step's poll reports
                received = emulator.targets_received
                command = TendonCommand(names=list(TENDONS), lengths=[0.095] + [0.1] * 4, tensions=[2.0] * 5)
                _time(t_ns, command.header.stamp)

                def reached(command=command, received=received, t_ns=t_ns):
                    clock.publish(Clock(clock=_time(t_ns, Clock().clock)))
                    driver.commands.publish(command)
                    return emulator.targets_received > received

                wait_until(reached, 10.0, "the command at the device", interval=0.05)

            def arrived(t_ns=t_ns):
                clock.publish(Clock(clock=_time(t_ns, Clock().clock)))  # again, should it have been lost
                return any(_ns(m.header.stamp) == t_ns for m in driver.motor_state.snapshot())

            wait_until(arrived, 10.0, f"the motor state stamped {t_ns * 1e-9:.2f} s", interval=0.02)
        states = driver.motor_state.snapshot()
    stamps = [_ns(m.header.stamp) for m in states]
    assert stamps == sorted(expected), "one motor state per /clock step, stamped with it, none between"
    for message in states:
        positions, velocities = expected[_ns(message.header.stamp)]
        assert [round(p * STEPS_PER_RADIAN) for p in message.position] == positions
        assert [round(v * STEPS_PER_RADIAN) for v in message.velocity] == velocities
    assert expected[stamps[0]][0][0] == 0 and expected[stamps[-1]][0][0] == target  # it moved all the way
    assert sum(1 for _, velocities in expected.values() if velocities[0]) > 5  # seen while moving
    assert driver.value("status_clock") == "node" and driver.value("status_period_s") == "0.01"
