"""The real ATmega2560 build of the firmware (wrist_fw.elf) run in simavr, spoken to over its USART0."""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parent / "vectors"))

from firmware_host import AvrRun, run_avr
from vector_format import VECTORS, unhex

from wrist_driver.device_model import FIRST_BOOT_ID, DeviceConfig
from wrist_driver.framing import FrameParser, encode_frame
from wrist_driver.messages import (
    HelloReply,
    MsgType,
    Status,
    encode_enable,
    encode_hello,
    encode_limits,
    encode_motion,
    encode_targets,
)

CYCLES_PER_US = 16  # the Mega's 16 MHz
TICK_CYCLES = 16_000_000 // 10_000  # cycles between two step interrupts
FULL_SPEED = DeviceConfig().max_step_rate  # steps/s: one step per tick
# The DM542's step input (its datasheet), in cycles: STEP high and low >= 2.5 us, DIR set >= 5 us before the
# STEP rising edge.
MIN_STEP_HIGH_CYCLES = MIN_STEP_LOW_CYCLES = int(2.5 * CYCLES_PER_US)
MIN_DIR_SETUP_CYCLES = 5 * CYCLES_PER_US


def session_exchanges(name: str) -> list[tuple[bytes, bytes]]:
    exchanges, inside = [], False
    for raw in VECTORS.read_text().splitlines():
        tokens = raw.split("#", 1)[0].split()
        if tokens[:2] == ["session", name]:
            inside = True
        elif inside and tokens[:1] == ["end"]:
            return exchanges
        elif inside and tokens[:1] == ["send"]:
            exchanges.append((unhex(tokens[1]), unhex(tokens[2])))
    raise AssertionError(f"no session {name} in {VECTORS}")


def statuses(run) -> list[Status]:
    parser = FrameParser()
    frames = [frame for _, data in run.frames for frame in parser.feed(data)]
    return [Status.decode(f.body) for f in frames if f.msg_type == MsgType.STATUS]


def test_avr_build_answers_the_shared_handshake_vectors_byte_for_byte(tmp_path):
    # Each vector session starts from a freshly booted device: one simulated run per session.
    for name in ("handshake", "before_handshake", "motion_refusals"):
        exchanges = session_exchanges(name)
        run = run_avr([(10.0 + 10.0 * i, sent) for i, (sent, _) in enumerate(exchanges)], 20, tmp_path)
        assert b"".join(data for _, data in run.frames) == b"".join(reply for _, reply in exchanges)


def test_avr_build_reports_its_constants_in_the_handshake(tmp_path):
    run = run_avr([(10.0, encode_frame(MsgType.HELLO, 1, encode_hello()))], 20, tmp_path)
    frame = FrameParser().feed(run.frames[0][1])[0]
    hello = HelloReply.decode(frame.body)
    # config.h's constants are DeviceConfig's defaults (the emulator's): the two must not drift apart
    config = DeviceConfig()
    assert (hello.motor_count, hello.microsteps_per_rev, hello.watchdog_ms, hello.max_step_rate) == (
        config.motor_count,
        config.microsteps_per_rev,
        config.watchdog_ms,
        config.max_step_rate,
    )
    assert hello.firmware_version == config.firmware_version
    # simavr starts with an erased EEPROM: the boot counter's first boot, as on a freshly flashed board
    assert hello.boot_id == FIRST_BOOT_ID


def full_speed_script(targets: list[int], acceleration: int = 200_000) -> list[tuple[float, bytes]]:
    script = [
        (10.0, encode_frame(MsgType.HELLO, 1, encode_hello())),
        (20.0, encode_frame(MsgType.SET_LIMITS, 2, encode_limits([FULL_SPEED] * 4, [acceleration] * 4))),
        (30.0, encode_frame(MsgType.SET_ENABLE, 3, encode_enable(True))),
        (40.0, encode_frame(MsgType.SET_TARGETS, 4, encode_targets(targets))),
    ]
    script += [(80.0 + 40.0 * i, encode_frame(MsgType.GET_STATUS, 5 + i)) for i in range(30)]
    return script


def test_avr_build_moves_four_motors_to_their_targets(tmp_path):
    targets = [3000, -3000, 2000, -1000]
    last = statuses(run_avr(full_speed_script(targets), 20, tmp_path))[-1]
    assert list(last.positions) == targets
    assert last.velocities == (0, 0, 0, 0)
    assert last.enabled


def test_avr_build_moves_its_motors_along_a_streamed_motion_and_holds_after_the_lead(tmp_path):
    velocities = [2_000_000, -1_500_000, 700_000, -300_000]  # millisteps/s: whole steps per 10 ms
    script = [
        (10.0, encode_frame(MsgType.HELLO, 1, encode_hello())),
        (20.0, encode_frame(MsgType.SET_LIMITS, 2, encode_limits([FULL_SPEED] * 4, [200_000] * 4))),
        (30.0, encode_frame(MsgType.SET_ENABLE, 3, encode_enable(True))),
    ]
    commands = 30
    for k in range(commands):  # every 10 ms, each where the previous one's target has got to
        targets = [v * 10 * k // 1_000_000 for v in velocities]
        script.append(
            (40.0 + 10.0 * k, encode_frame(MsgType.SET_MOTION, 4 + k, encode_motion(targets, velocities)))
        )
        if k % 4 == 3:
            script.append((45.0 + 10.0 * k, encode_frame(MsgType.GET_STATUS, 100 + k)))
    end = 40.0 + 10.0 * commands
    script += [(end + 100.0 * i, encode_frame(MsgType.HEARTBEAT, 200 + i)) for i in range(4)]
    script.append((end + 400.0, encode_frame(MsgType.GET_STATUS, 250)))
    run = run_avr(script, 20, tmp_path)
    hello = HelloReply.decode(FrameParser().feed(run.frames[0][1])[0].body)
    reports = statuses(run)
    running = reports[2:-1]  # the first ones are still speeding up
    assert running and all(status.velocities == tuple(v // 1000 for v in velocities) for status in running), [
        status.velocities for status in running
    ]
    last = [v * 10 * (commands - 1) // 1_000_000 for v in velocities]
    held = [t + v * hello.motion_lead_ms // 1_000_000 for t, v in zip(last, velocities, strict=True)]
    assert list(reports[-1].positions) == held
    assert reports[-1].velocities == (0, 0, 0, 0)
    assert reports[-1].enabled


def test_avr_build_watchdog_disables_the_motors_after_silence(tmp_path):
    script = [
        (10.0, encode_frame(MsgType.HELLO, 1, encode_hello())),
        (20.0, encode_frame(MsgType.SET_ENABLE, 2, encode_enable(True))),
        (400.0, encode_frame(MsgType.GET_STATUS, 3)),
    ]
    status = statuses(run_avr(script, 20, tmp_path))[-1]
    assert (status.enabled, status.watchdog_tripped, status.watchdog_trips) == (False, True, 1)


def test_step_interrupt_finishes_within_one_tick_with_all_motors_at_full_speed(tmp_path):
    run = run_avr(full_speed_script([3000, -3000, 3000, -3000]), 20, tmp_path)
    assert run.isr_count > 0
    assert run.isr_max_cycles < TICK_CYCLES


STATUS_PERIOD_MS = 20.0
REVERSAL_MS = 240.0  # while all four motors cruise towards their first targets


@pytest.fixture(scope="module")
def reversing_run(tmp_path_factory) -> AvrRun:
    """Four motors at full speed with the largest acceleration, in both directions, each reversed midway."""
    script = full_speed_script([4000, -4000, 3000, -3000], acceleration=1_000_000)[:-30]
    script.append(
        (REVERSAL_MS, encode_frame(MsgType.SET_TARGETS, 5, encode_targets([-2000, 2000, -1000, 1000])))
    )
    script += [(50.0 + STATUS_PERIOD_MS * i, encode_frame(MsgType.GET_STATUS, 10 + i)) for i in range(50)]
    return run_avr(script, 20, tmp_path_factory.mktemp("reversing"))


def test_avr_build_steps_at_full_speed_and_its_step_pulses_are_the_positions_it_reports(reversing_run):
    reports = statuses(reversing_run)
    assert list(reports[-1].positions) == [-2000, 2000, -1000, 1000]
    assert reports[-1].velocities == (0, 0, 0, 0)
    # every STEP rising edge on PORTA, signed by its DIR pin, is one step of the reported position
    assert reversing_run.pulse_counts == list(reports[-1].positions)
    # cruising before and after the reversal: 10 steps per ms (one per tick) on every motor
    cruising = [
        (earlier, later)
        for earlier, later in itertools.pairwise(reports)
        if earlier.velocities == later.velocities and all(abs(v) == FULL_SPEED for v in later.velocities)
    ]
    assert {tuple(v > 0 for v in later.velocities) for _, later in cruising} == {
        (True, False, True, False),
        (False, True, False, True),
    }
    per_period = FULL_SPEED * STATUS_PERIOD_MS / 1000
    for earlier, later in cruising:
        for p0, p1, v in zip(earlier.positions, later.positions, later.velocities, strict=True):
            assert abs((p1 - p0) - per_period * (1 if v > 0 else -1)) <= 1, (earlier, later)


def test_avr_build_step_pulses_meet_the_dm542_timings_at_full_speed(reversing_run):
    run = reversing_run
    timings = (run.min_high_cycles, run.min_low_cycles, run.min_dir_setup_cycles)
    assert run.min_high_cycles >= MIN_STEP_HIGH_CYCLES, timings
    assert run.min_low_cycles >= MIN_STEP_LOW_CYCLES, timings
    assert run.min_dir_setup_cycles >= MIN_DIR_SETUP_CYCLES, timings


def test_step_interrupt_finishes_within_one_tick_while_reversing_at_full_speed(reversing_run):
    assert reversing_run.isr_count > 0
    assert reversing_run.isr_max_cycles < TICK_CYCLES
