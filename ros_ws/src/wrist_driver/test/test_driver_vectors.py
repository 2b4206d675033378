"""Shared test vectors hold the Python protocol (driver, emulator) and the C++ firmware core to each other."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
import serial

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parent / "vectors"))

from firmware_host import HostFirmware, build_host_binary
from vector_format import VECTORS, run_file

from wrist_driver.device_model import DeviceConfig
from wrist_driver.link import DeviceLink


def test_python_protocol_reproduces_every_shared_vector():
    checked, failures = run_file(VECTORS)
    assert checked > 200
    assert failures == []


def test_firmware_core_reproduces_every_shared_vector():
    binary = build_host_binary()
    result = subprocess.run(
        [str(binary), "--selftest", str(VECTORS)], capture_output=True, text=True, timeout=60, check=False
    )
    assert result.returncode == 0, result.stderr
    assert ", 0 failed" in result.stdout


def test_firmware_selftest_fails_on_a_wrong_vector(tmp_path):
    binary = build_host_binary()
    wrong = tmp_path / "wrong.txt"
    wrong.write_text("crc 313233343536373839 29b2\n")
    result = subprocess.run(
        [str(binary), "--selftest", str(wrong)], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 1
    assert "crc16 gives 29b1" in result.stderr


@pytest.fixture
def host_firmware(tmp_path):
    firmware = HostFirmware(tmp_path / "usb-wrist_fw_host-if00")
    yield firmware
    firmware.stop()


def test_host_firmware_moves_its_steppers_to_python_link_targets(host_firmware):
    link = DeviceLink(serial.Serial(host_firmware.port, 115200, timeout=0.005), reply_timeout=0.1)
    try:
        hello = link.hello()
        config = DeviceConfig()  # the emulator's constants, config.h's
        assert (hello.motor_count, hello.microsteps_per_rev, hello.watchdog_ms) == (
            config.motor_count,
            config.microsteps_per_rev,
            config.watchdog_ms,
        )
        link.set_limits([4000] * 4, [40000] * 4)
        link.set_enable(True)
        link.set_targets([300, -200, 100, 0])
        deadline = time.monotonic() + 5.0
        status = link.status()
        while status.positions != (300, -200, 100, 0) or status.velocities != (0, 0, 0, 0):
            assert time.monotonic() < deadline, f"steppers did not settle: {status}"
            time.sleep(0.01)
            status = link.status()
        assert status.enabled
    finally:
        link.close()


def test_host_firmware_watchdog_disables_the_motors_after_silence(host_firmware):
    link = DeviceLink(serial.Serial(host_firmware.port, 115200, timeout=0.005), reply_timeout=0.1)
    try:
        hello = link.hello()
        link.set_enable(True)
        # The stimulus is the host's silence itself: no request may be sent while it lasts.
        time.sleep(1.5 * hello.watchdog_ms / 1000)
        status = link.status()
        assert (status.enabled, status.watchdog_tripped, status.watchdog_trips) == (False, True, 1)
    finally:
        link.close()
