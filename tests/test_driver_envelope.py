"""Issue 13, finding 2 (the envelope): no command beyond what the wrist and its motors allow reaches the device.

Before, the driver checked the spool travel only: 100 N tensions were accepted, and all four tendons reeled in
70 mm (inside the travel) stalled every motor at 43.75 N with /diagnostics OK. The driver here has the
simulated rig's transmission (8 mm spools: max tension 0.35 N m / 8 mm = 43.75 N, travel +-75 mm), and every
target the emulated device receives is recorded (on_frames, after each batch of frames it handled).
"""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest
from harness import wait_until

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402
from test_driver_node import MICROSTEPS_PER_REV, TENDONS, Driver  # noqa: E402

from wrist_driver.emulator import DeviceEmulator  # noqa: E402
from wrist_interfaces.msg import TendonCommand  # noqa: E402

ZERO = 0.0954049729  # m: the sim graph's zero lengths (the model's equilibrium under the 2 N pretension)
COMPLIANCE = 0.000333333333  # m/N
SIM_MAPPING = {
    "spool_radius": 0.008,
    "zero_lengths": [ZERO] * 4,
    "zero_tension": 2.0,
    "tendon_compliance": COMPLIANCE,
    "max_speed": 6.0,
}
STEPS_PER_RADIAN = MICROSTEPS_PER_REV / (2 * math.pi)


class RecordingEmulator(DeviceEmulator):
    """The emulator, with every target set it held after a batch of frames (what reached the device)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.seen: list[list[int]] = []
        self._seen_lock = threading.Lock()
        self.on_frames = self._record

    def _record(self):
        with self._seen_lock:
            self.seen.append(self.targets.tolist())

    def seen_targets(self) -> np.ndarray:
        with self._seen_lock:
            return np.array(self.seen or [[0, 0, 0, 0]])


@pytest.fixture
def emulator():
    with RecordingEmulator(seed=21) as device:
        yield device


@pytest.fixture
def driver(launch_node, ros_node, emulator):
    # One-off commands, watched: the command watchdog (test_driver_watchdog.py) out of the way, and the
    # staleness limit too: the rate-limit test stamps its commands 20 and 10 ms in the past, and on a loaded
    # machine the driver took over the default 0.5 s to take the second (refused as stale: CI, 053fded).
    return Driver(
        launch_node, ros_node, emulator.port, command_watchdog=30.0, command_timeout=10.0, **SIM_MAPPING
    )


def send_at(driver, lengths, tensions, stamp_ns):
    message = TendonCommand(
        names=list(TENDONS), lengths=[float(x) for x in lengths], tensions=[float(x) for x in tensions]
    )
    message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    driver.commands.publish(message)


def spool_steps(length, tension=2.0):
    return round(((ZERO - length) + COMPLIANCE * (tension - 2.0)) / 0.008 * STEPS_PER_RADIAN)


@pytest.mark.parametrize(
    ("lengths", "tensions", "counter", "fragment"),
    [
        ([ZERO] * 5, [100.0] * 5, "refused_tension", "max_tension 43.75 N"),
        ([ZERO] * 5, [2.0, 43.8, 2.0, 2.0, 2.0], "refused_tension", "tendon_2 43.8 N"),
        # all four reeled in 70 mm: inside the +-75 mm travel, beyond what the axis can be compressed
        ([ZERO - 0.07] * 5, [2.0] * 5, "refused_length", "mean tendon length"),
        ([ZERO, ZERO, ZERO, ZERO, ZERO + 0.065], [2.0] * 5, "refused_length", "tendon_5 length"),
    ],
    ids=["100-N", "just-above-43.75-N", "all-four-70-mm-in", "one-65-mm-out"],
)
def test_a_command_beyond_the_envelope_is_refused_counted_and_never_reaches_the_device(
    driver, emulator, lengths, tensions, counter, fragment
):
    driver.activate()
    driver.send(lengths, tensions)
    wait_until(lambda: driver.value(counter) == "1", 10.0, f"{counter} == 1 on /diagnostics")
    assert fragment in driver.value("last_refusal"), driver.value("last_refusal")
    assert driver.value("commands_accepted") == "0"
    assert emulator.targets_received == 0 and not emulator.seen_targets().any()
    assert "43.75 N" in driver.value("command_envelope")
    # and a command inside it still goes through
    inside = [ZERO - 0.03, ZERO + 0.03, ZERO, ZERO - 0.03, ZERO + 0.03]
    driver.send(inside, [20.0] * 5)
    want = [spool_steps(inside[i], 20.0) for i in (0, 1, 3, 4)]
    wait_until(lambda: emulator.targets.tolist() == want, 10.0, f"the device's targets {want}")
    assert driver.status().level == DiagnosticStatus.OK


def test_a_jump_between_two_commands_is_limited_to_what_the_rate_allows_and_counted(driver, emulator):
    driver.activate()
    now = driver.probe.node.get_clock().now().nanoseconds
    send_at(driver, [ZERO] * 5, [2.0] * 5, now - 20_000_000)
    wait_until(lambda: driver.value("commands_accepted") == "1", 10.0, "the first command accepted")
    # 10 ms later by the stamps, 20 mm reeled in on tendon_1: 2.5 rad in 10 ms, 250 rad/s
    send_at(driver, [ZERO - 0.02, ZERO, ZERO, ZERO, ZERO], [2.0] * 5, now - 10_000_000)
    wait_until(lambda: driver.value("commands_rate_limited") == "1", 10.0, "the jump counted as rate-limited")
    allowed = 3.0 * 6.0 * 0.01  # rad: command_speed_factor (the YAML's 3) x max_speed x 10 ms
    want = [round(allowed * STEPS_PER_RADIAN), 0, 0, 0]
    wait_until(lambda: emulator.targets.tolist() == want, 10.0, f"the limited target {want}")
    assert float(driver.value("fastest_command_rad_s")) == pytest.approx(0.02 / 0.008 / 0.01, rel=1e-3)
    assert emulator.seen_targets()[:, 0].max() == want[0]  # the far target never reached the device
    assert "command_speed_factor" in driver.process.log()
