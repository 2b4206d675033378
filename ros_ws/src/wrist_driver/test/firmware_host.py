"""Test helper: builds and runs firmware/build-host/wrist_fw_host (the C++ firmware core on the host)."""

from __future__ import annotations

import fcntl
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

FIRMWARE = Path(__file__).resolve().parents[1] / "firmware"
HOST_BINARY = FIRMWARE / "build-host" / "wrist_fw_host"


def build_host_binary() -> Path:
    """`make -C firmware host` (incremental, serialised across pytest workers); skips without g++/make."""
    for tool in ("make", os.environ.get("CXX", "g++")):
        if shutil.which(tool) is None:
            pytest.skip(
                f"{tool} is not installed: cannot build the host firmware core (apt-get install g++ make)"
            )
    lock_path = Path(tempfile.gettempdir()) / "wrist_fw_host.build.lock"
    with open(lock_path, "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        result = subprocess.run(
            ["make", "--no-print-directory", "-C", str(FIRMWARE), "host"],
            capture_output=True,
            text=True,
            timeout=300,
            check=False,
        )
    if result.returncode != 0:
        raise AssertionError(f"make -C {FIRMWARE} host failed:\n{result.stdout}\n{result.stderr}")
    return HOST_BINARY


class HostFirmware:
    """wrist_fw_host --pty running as a child process; ``port`` is the stable symlink to its pty."""

    def __init__(self, link_path: Path) -> None:
        binary = build_host_binary()
        self.port = str(link_path)
        self.process = subprocess.Popen(
            [str(binary), "--pty", "--link", self.port], stdout=subprocess.PIPE, text=True
        )
        first_line = self.process.stdout.readline()
        if not first_line.startswith("PTY "):
            self.stop()
            raise AssertionError(f"wrist_fw_host did not announce its pty (got {first_line!r})")
        self.device_path = first_line.split()[1]

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=5)


def _make(target: str) -> None:
    lock_path = Path(tempfile.gettempdir()) / "wrist_fw_host.build.lock"
    with open(lock_path, "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        result = subprocess.run(
            ["make", "--no-print-directory", "-C", str(FIRMWARE), target],
            capture_output=True,
            text=True,
            timeout=600,
            check=False,
        )
    if result.returncode != 0:
        raise AssertionError(f"make -C {FIRMWARE} {target} failed:\n{result.stdout}\n{result.stderr}")


AVR_ELF = FIRMWARE / "build-mega-atmega2560" / "wrist_fw.elf"
SIM_BINARY = FIRMWARE / "build-sim" / "wrist_fw_sim"


def build_avr_simulation() -> tuple[Path, str]:
    """The built firmware .elf and its step-interrupt address; skips without the AVR toolchain or simavr."""
    if shutil.which("avr-gcc") is None or not Path("/usr/share/arduino/Arduino.mk").exists():
        pytest.skip("the AVR toolchain is not installed (firmware/install-toolchain.sh)")
    if not Path("/usr/include/simavr/sim_avr.h").exists():
        pytest.skip("simavr is not installed (apt-get install libsimavr-dev)")
    _make("hex")
    _make("sim")
    symbols = subprocess.run(["avr-nm", str(AVR_ELF)], capture_output=True, text=True, check=True).stdout
    address = next(line.split()[0] for line in symbols.splitlines() if line.endswith(" __vector_17"))
    return AVR_ELF, address


class AvrRun:
    """What the simulated Mega sent back (time in µs, frame bytes), its step-interrupt statistics and the STEP
    pulses seen on PORTA (counts signed by DIR; the shortest high, low and DIR set-up times in cycles, -1
    when never observed)."""

    def __init__(self, output: str) -> None:
        self.frames: list[tuple[int, bytes]] = []
        for line in output.splitlines():
            fields = line.split()
            if fields[0] == "rx":
                self.frames.append((int(fields[1]), bytes.fromhex(fields[2])))
            elif fields[0] == "isr":
                self.isr_count = int(fields[1])
                self.isr_max_cycles = int(fields[2])
                self.isr_mean_cycles = float(fields[3])
                self.isr_busy = float(fields[4])
            elif fields[0] == "pins":
                self.pulse_counts = [int(field) for field in fields[1:5]]
                self.min_high_cycles = int(fields[5])
                self.min_low_cycles = int(fields[6])
                self.min_dir_setup_cycles = int(fields[7])
            elif fields[0] == "end":
                self.end_ms = int(fields[1])


def run_avr(script: list[tuple[float, bytes]], linger_ms: int, workdir: Path) -> AvrRun:
    """Runs the real firmware in simavr with bytes fed to USART0 at the given times (ms) at 115200 Bd."""
    elf, address = build_avr_simulation()
    script_path = workdir / "avr_script.txt"
    script_path.write_text("".join(f"{at} {data.hex()}\n" for at, data in sorted(script, key=lambda s: s[0])))
    result = subprocess.run(
        [str(SIM_BINARY), str(elf), address, str(script_path), str(linger_ms)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    if result.returncode != 0:
        raise AssertionError(f"wrist_fw_sim failed ({result.returncode}):\n{result.stderr}")
    return AvrRun(result.stdout)


class SimulatedMega:
    """wrist_fw_sim --pty: the real wrist_fw.elf in simavr, paced to the wall clock, behind a pty."""

    def __init__(self, link_path: Path) -> None:
        elf, _ = build_avr_simulation()
        self.port = str(link_path)
        self.process = subprocess.Popen(
            [str(SIM_BINARY), str(elf), "--pty", self.port], stdout=subprocess.PIPE, text=True
        )
        first_line = self.process.stdout.readline()
        if not first_line.startswith("PTY "):
            self.stop()
            raise AssertionError(f"wrist_fw_sim did not announce its pty (got {first_line!r})")

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=5)
