"""Differential property tests: random streams and request sequences into the Python implementation and the
C++ firmware core (wrist_fw_host --script) must give byte-identical results."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parent / "vectors"))

from firmware_host import build_host_binary
from vector_format import Session, tohex

from wrist_driver.device_model import DeviceConfig, next_boot_id
from wrist_driver.framing import FrameParser, encode_frame
from wrist_driver.messages import (
    MsgType,
    encode_hello,
    encode_limits,
    encode_motion,
    encode_motion_fine,
    encode_set_position,
    encode_targets,
)
from wrist_driver.stepper import MAX_MOTION_TARGET


class ScriptedCore:
    """wrist_fw_host --script as a line-in, line-out process."""

    def __init__(self) -> None:
        self.process = subprocess.Popen(
            [str(build_host_binary()), "--script"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
        )

    def ask(self, line: str) -> str:
        self.process.stdin.write(line + "\n")
        self.process.stdin.flush()
        return self.process.stdout.readline().strip()

    def close(self) -> None:
        self.process.stdin.close()
        self.process.wait(timeout=10)


@pytest.fixture(scope="module")
def core():
    process = ScriptedCore()
    yield process
    process.close()


def python_parse(stream: bytes) -> str:
    parser = FrameParser()
    frames = parser.feed(stream)
    return " ".join(
        [str(parser.stats.rejected)] + [tohex(encode_frame(f.msg_type, f.seq, f.body)) for f in frames]
    )


frame_bytes = st.builds(
    lambda t, s, b: encode_frame(t, s, b), st.integers(0, 255), st.integers(0, 255), st.binary(max_size=56)
)
streams = st.lists(st.one_of(frame_bytes, st.binary(max_size=80), st.just(b"\x00")), max_size=8).map(b"".join)


@given(streams)
@settings(max_examples=300, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_both_parsers_yield_the_same_frames_and_rejections(core, stream):
    assert core.ask(f"parse {tohex(stream)}") == python_parse(stream)


int32 = st.integers(-(2**31), 2**31 - 1)
TOP_FEED = DeviceConfig().max_step_rate * 1000  # millisteps/s (config.h)
small_steps = st.integers(-5000, 5000)
motion_targets = st.one_of(
    small_steps, st.sampled_from([MAX_MOTION_TARGET, -MAX_MOTION_TARGET, MAX_MOTION_TARGET + 1, -(2**31)])
)
# millisteps/s: mostly within the device's max_step_rate, now and then just beyond (NAK BAD_VALUE)
feedforward = st.one_of(
    st.integers(-TOP_FEED, TOP_FEED), st.integers(-3000, 3000), st.sampled_from([TOP_FEED + 1, -TOP_FEED - 1])
)
requests = st.one_of(
    st.builds(lambda v: (MsgType.HELLO, encode_hello(v)), st.sampled_from([3, 3, 3, 2])),
    st.just((MsgType.HEARTBEAT, b"")),
    st.just((MsgType.GET_STATUS, b"")),
    st.builds(lambda e: (MsgType.SET_ENABLE, bytes((e,))), st.sampled_from([0, 1, 1, 1, 2])),
    st.builds(
        lambda speeds, accelerations: (MsgType.SET_LIMITS, encode_limits(speeds, accelerations)),
        st.lists(st.integers(0, 6000), min_size=4, max_size=4),
        st.lists(st.integers(0, 1_100_000), min_size=4, max_size=4),
    ),
    st.builds(
        lambda t: (MsgType.SET_TARGETS, encode_targets(t)), st.lists(small_steps, min_size=4, max_size=4)
    ),
    st.builds(
        lambda t, v: (MsgType.SET_MOTION, encode_motion(t, v)),
        st.lists(motion_targets, min_size=4, max_size=4),
        st.lists(feedforward, min_size=4, max_size=4),
    ),
    st.builds(
        lambda t, v: (MsgType.SET_MOTION_FINE, encode_motion_fine(t, v)),  # any int32 is a fine target
        st.lists(st.integers(-(2**31), 2**31 - 1), min_size=4, max_size=4),
        st.lists(feedforward, min_size=4, max_size=4),
    ),
    st.builds(
        lambda t, v: (MsgType.SET_MOTION, encode_motion(t, v)),  # the right size for another motor count
        st.lists(small_steps, min_size=3, max_size=3),
        st.lists(feedforward, min_size=3, max_size=3),
    ),
    st.builds(
        lambda m, p: (MsgType.SET_POSITION, encode_set_position(m, p)),
        st.integers(0, 31),
        st.lists(int32, min_size=4, max_size=4),
    ),
    st.builds(lambda t, b: (t, b), st.integers(0, 255), st.binary(max_size=20)),
)
steps = st.one_of(
    st.tuples(st.just("send"), requests, st.integers(0, 255), st.booleans()),
    st.tuples(st.just("advance"), st.integers(1, 300)),
    st.tuples(st.just("garbage"), st.binary(min_size=1, max_size=30)),
)


@given(st.lists(steps, min_size=1, max_size=40), st.integers(1, 0xFFFFFFFE))
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_both_devices_answer_any_request_sequence_identically(core, sequence, boot_id):
    python = Session(boot_id)
    assert core.ask(f"reset {boot_id}") == "ok"
    for step in sequence:
        if step[0] == "send":
            (msg_type, body), seq, repeat = step[1], step[2], step[3]
            wire = encode_frame(int(msg_type), seq, body)
            for _ in range(2 if repeat else 1):  # a repeat is a retransmission: same type and seq
                assert core.ask(f"send {tohex(wire)}") == tohex(python.send(wire))
        elif step[0] == "advance":
            assert core.ask(f"advance {step[1]}") == "ok"
            python.advance(step[1])
            assert core.ask("positions") == " ".join(str(p) for p in python.positions())
            assert core.ask("targets") == " ".join(str(t) for t in python.targets())
        else:
            noise = step[1] + b"\x00"
            assert core.ask(f"send {tohex(noise)}") == tohex(python.send(noise))
    assert core.ask(f"send {tohex(encode_frame(MsgType.GET_STATUS, 77))}") == tohex(
        python.send(encode_frame(MsgType.GET_STATUS, 77))
    )


@given(st.one_of(st.integers(0, 0xFFFFFFFF), st.sampled_from([0, 0xFFFFFFFD, 0xFFFFFFFE, 0xFFFFFFFF])))
@settings(max_examples=100, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_both_boot_counters_count_on_alike(core, stored):
    assert core.ask(f"next_boot_id {stored}") == str(next_boot_id(stored))


valid_limits = st.tuples(
    st.lists(st.integers(1, DeviceConfig().max_step_rate), min_size=4, max_size=4),
    st.lists(st.integers(1, 1_000_000), min_size=4, max_size=4),
)
streamed = st.lists(
    st.tuples(
        st.sampled_from([MsgType.SET_MOTION] * 3 + [MsgType.SET_MOTION_FINE] * 3 + [MsgType.SET_TARGETS]),
        st.lists(small_steps, min_size=4, max_size=4),
        st.lists(feedforward, min_size=4, max_size=4),
        st.integers(1, 80),  # ms to the next command: within the lead, and beyond it
    ),
    min_size=1,
    max_size=25,
)


def ramp_commands(velocities, steps, fine=False):
    """A streamed trajectory: each command where the last one's target has got to, give or take a step (or,
    fine, to 1/1000 step: millisteps, give or take a third of a step)."""
    targets, commands = [0, 0, 0, 0], []
    scale = 1000 if fine else 1
    for gap, jitter in steps:
        msg_type = MsgType.SET_MOTION_FINE if fine else MsgType.SET_MOTION
        commands.append((msg_type, list(targets), list(velocities), gap))
        targets = [
            t + int(scale * v * gap / 1_000_000) + jitter * (333 if fine else 1)
            for t, v in zip(targets, velocities, strict=True)
        ]
    return commands


ramps = st.builds(
    ramp_commands,
    st.lists(st.integers(-2_000_000, 2_000_000), min_size=4, max_size=4),
    st.lists(st.tuples(st.integers(5, 15), st.integers(-1, 1)), min_size=5, max_size=40),
    st.booleans(),
)


@given(valid_limits, st.one_of(streamed, ramps))
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_both_devices_follow_any_streamed_motion_identically(core, limits, commands):
    """Moving targets, the lead running out, clipping at max_speed and SET_TARGETS ending a feedforward."""
    python = Session()
    assert core.ask("reset") == "ok"
    setup = [
        encode_frame(MsgType.HELLO, 1, encode_hello()),
        encode_frame(MsgType.SET_LIMITS, 2, encode_limits(*limits)),
        encode_frame(MsgType.SET_ENABLE, 3, bytes((1,))),
    ]
    for wire in setup:
        assert core.ask(f"send {tohex(wire)}") == tohex(python.send(wire))
    for seq, (msg_type, targets, velocities, gap) in enumerate(commands, start=4):
        if msg_type == MsgType.SET_MOTION:
            body = encode_motion(targets, velocities)
        elif msg_type == MsgType.SET_MOTION_FINE:
            body = encode_motion_fine(targets, velocities)  # millisteps
        else:
            body = encode_targets(targets)
        wire = encode_frame(int(msg_type), seq & 0xFF, body)
        assert core.ask(f"send {tohex(wire)}") == tohex(python.send(wire))
        assert core.ask(f"advance {gap}") == "ok"
        python.advance(gap)
        assert core.ask("positions") == " ".join(str(p) for p in python.positions())
        assert core.ask("targets") == " ".join(str(t) for t in python.targets())
    status = encode_frame(MsgType.GET_STATUS, 200)
    assert core.ask(f"send {tohex(status)}") == tohex(python.send(status))
