"""Writes protocol_vectors.txt from the Python implementation plus fixed anchors (run after a protocol change).

    PYTHONPATH=ros_ws/src/wrist_driver python ros_ws/src/wrist_driver/test/vectors/generate_vectors.py

The anchors (CRC check value, COBS examples from Cheshire & Baker) do not depend on this code; the sessions
pin the firmware's behaviour, which firmware/src/ must then reproduce byte for byte.
"""

from __future__ import annotations

import random
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from vector_format import VECTORS, Session, tohex

from wrist_driver.device_model import DeviceConfig
from wrist_driver.framing import FrameParser, cobs_encode, crc16, encode_frame
from wrist_driver.messages import (
    MsgType,
    encode_enable,
    encode_hello,
    encode_limits,
    encode_motion,
    encode_motion_fine,
    encode_set_position,
    encode_targets,
)
from wrist_driver.stepper import MAX_MOTION_TARGET, MOTION_LEAD_MS

TOP_FEED = DeviceConfig().max_step_rate * 1000
"""The fastest velocity a SET_MOTION or SET_MOTION_FINE may carry (millisteps/s)."""

COBS_ANCHORS = [
    (b"", "01"),
    (b"\x00", "0101"),
    (b"\x00\x00", "010101"),
    (b"\x11\x22\x00\x33", "03112202" + "33"),
    (b"\x11\x22\x33\x44", "0511223344"),
    (b"\x11\x00\x00\x00", "0211010101"),
]


def wire(msg_type: int, seq: int, body: bytes = b"") -> bytes:
    return encode_frame(int(msg_type), seq, body)


class Writer:
    def __init__(self) -> None:
        self.lines: list[str] = []
        self.session: Session | None = None

    def comment(self, text: str) -> None:
        self.lines.append(f"# {text}")

    def start(self, name: str, boot_id: int | None = None) -> None:
        self.session = Session() if boot_id is None else Session(boot_id)
        self.lines.append(f"session {name}" + ("" if boot_id is None else f" {boot_id}"))

    def send(self, data: bytes) -> None:
        self.lines.append(f"  send {tohex(data)} {tohex(self.session.send(data))}")

    def advance(self, milliseconds: int) -> None:
        self.session.advance(milliseconds)
        self.lines.append(f"  advance {milliseconds}")

    def positions(self) -> None:
        self.lines.append("  positions " + " ".join(str(p) for p in self.session.positions()))

    def targets(self) -> None:
        self.lines.append("  targets " + " ".join(str(t) for t in self.session.targets()))

    def end(self) -> None:
        self.lines.append("end")
        self.session = None


def write_fine_motion_sessions(out: Writer, hello: bytes) -> None:
    """SET_MOTION_FINE: targets to 1/1000 step (floor division into steps and phase, negative ones too), a
    fixed target at the nearest step, the int32 extremes, and the refusals."""
    out.start("fine_motion")
    out.send(hello)
    out.send(
        wire(MsgType.SET_LIMITS, 2, encode_limits([2000, 2000, 5000, 1000], [20000, 20000, 200000, 8000]))
    )
    out.send(wire(MsgType.SET_ENABLE, 3, encode_enable(True)))
    # a ramp streamed every 10 ms from a fractional start, each target where the trajectory is (millisteps)
    velocities = [300_000, -123_456, 4_999_999, 1_234]  # millisteps/s
    starts = [250, -1_750, 999, -1]  # millisteps
    seq = 4
    for k in range(12):
        targets = [start + v * 10 * k // 1000 for start, v in zip(starts, velocities, strict=True)]
        out.send(wire(MsgType.SET_MOTION_FINE, seq, encode_motion_fine(targets, velocities)))
        seq += 1
        out.advance(3)
        out.targets()
        out.advance(7)
        out.positions()
    # fixed targets at the nearest step, halves up, negative ones too
    for targets in ([1_500, -1_500, -1_501, 499], [2**31 - 1, -(2**31), 0, -500]):
        out.send(wire(MsgType.SET_MOTION_FINE, seq, encode_motion_fine(targets, [0, 0, 0, 0])))
        seq += 1
        out.targets()
    # moving targets at the int32 extremes, then back
    extremes = encode_motion_fine([2**31 - 1, -(2**31), -999, 1], [TOP_FEED, -TOP_FEED, -1, 1])
    out.send(wire(MsgType.SET_MOTION_FINE, seq, extremes))
    out.advance(2)
    out.targets()
    out.send(wire(MsgType.SET_MOTION_FINE, seq + 1, encode_motion_fine([0, 0, 0, 0], [0, 0, 0, 0])))
    out.advance(200)
    out.positions()
    out.send(wire(MsgType.GET_STATUS, seq + 2))
    out.end()

    out.start("fine_motion_refusals")
    out.send(hello)
    out.send(wire(MsgType.SET_MOTION_FINE, 2, encode_motion_fine([1, 2, 3, 4], [0, 0, 0, 0])))  # disabled
    out.send(wire(MsgType.SET_ENABLE, 3, encode_enable(True)))
    out.send(wire(MsgType.SET_MOTION_FINE, 4, encode_targets([1, 2, 3, 4])))  # 16 bytes, not 32
    top = TOP_FEED
    out.send(wire(MsgType.SET_MOTION_FINE, 5, encode_motion_fine([0, 0, 0, 0], [0, top + 1, 0, 0])))
    out.send(wire(MsgType.SET_MOTION_FINE, 6, encode_motion_fine([7_000, 0, 0, 0], [0, 0, -top - 1, 0])))
    out.targets()  # refused whole: nothing applied
    out.send(wire(MsgType.SET_MOTION_FINE, 7, encode_motion_fine([7_000, 0, 0, 0], [top, 0, 0, 0])))
    out.send(wire(MsgType.SET_MOTION_FINE, 7, encode_motion_fine([0, 0, 0, 0], [0, 0, 0, 0])))  # a retry
    out.advance(5)
    out.targets()
    out.end()

    out.start("random_fine_motion_traffic")
    fuzz = random.Random(13)
    out.send(hello)
    out.send(
        wire(MsgType.SET_LIMITS, 2, encode_limits([3000, 5000, 500, 4000], [30000, 90000, 4000, 200000]))
    )
    out.send(wire(MsgType.SET_ENABLE, 3, encode_enable(True)))
    seq = 4
    for _ in range(160):
        choice = fuzz.random()
        if choice < 0.45:
            targets = [fuzz.randrange(-3_000_000, 3_000_000) for _ in range(4)]
            velocities = [fuzz.choice([0, fuzz.randrange(-TOP_FEED, TOP_FEED + 1)]) for _ in range(4)]
            out.send(wire(MsgType.SET_MOTION_FINE, seq, encode_motion_fine(targets, velocities)))
        elif choice < 0.55:
            targets = [fuzz.randrange(-3000, 3000) for _ in range(4)]
            velocities = [fuzz.randrange(-TOP_FEED, TOP_FEED + 1) for _ in range(4)]
            out.send(wire(MsgType.SET_MOTION, seq, encode_motion(targets, velocities)))
        elif choice < 0.6:
            out.send(wire(MsgType.GET_STATUS, seq))
        else:
            out.advance(fuzz.randrange(1, 30))
            out.positions()
        seq = (seq + 1) & 0xFF
    out.send(wire(MsgType.GET_STATUS, seq))
    out.end()


def write_motion_sessions(out: Writer, hello: bytes) -> None:
    """SET_MOTION: moving targets, the lead bound, signs, clipping, and what ends a feedforward."""
    lead = MOTION_LEAD_MS
    out.start("motion_feedforward")
    out.send(hello)
    # motor 4's speed limit (1000 steps/s) is below its feedforward (2000 steps/s): clipped
    out.send(
        wire(MsgType.SET_LIMITS, 2, encode_limits([2000, 2000, 5000, 1000], [20000, 20000, 200000, 8000]))
    )
    out.send(wire(MsgType.SET_ENABLE, 3, encode_enable(True)))
    # a ramp streamed every 10 ms, each command where the previous one's target has got to
    velocities = [300_000, -123_456, 4_999_999, 2_000_000]  # millisteps/s
    seq = 4
    for k in range(12):
        targets = [v * 10 * k // 1_000_000 for v in velocities]
        out.send(wire(MsgType.SET_MOTION, seq, encode_motion(targets, velocities)))
        seq += 1
        out.advance(3)
        out.targets()
        out.advance(7)
        out.positions()
        if k % 4 == 3:
            out.send(wire(MsgType.GET_STATUS, seq))
            seq += 1
    # the host goes silent: the targets advance for the rest of the lead, then hold
    out.advance(lead - 11)
    out.targets()
    out.advance(1)
    out.targets()
    out.advance(1)
    out.targets()
    out.send(wire(MsgType.HEARTBEAT, seq))
    out.advance(150)
    out.send(wire(MsgType.HEARTBEAT, seq + 1))
    out.advance(150)
    out.positions()
    out.send(wire(MsgType.GET_STATUS, seq + 2))
    out.end()

    out.start("motion_ends")
    out.send(hello)
    out.send(wire(MsgType.SET_LIMITS, 2, encode_limits([3000] * 4, [30000] * 4)))
    out.send(wire(MsgType.SET_ENABLE, 3, encode_enable(True)))
    # a feedforward at the motor's own position: not at rest, so SET_POSITION is BUSY at once
    out.send(wire(MsgType.SET_MOTION, 4, encode_motion([0, 0, 0, 0], [1_000_000, -1_000_000, 0, 250_000])))
    out.send(wire(MsgType.SET_POSITION, 5, encode_set_position(0b1000, [0, 0, 0, 7])))
    out.send(wire(MsgType.SET_POSITION, 6, encode_set_position(0b0100, [0, 0, 9, 0])))  # v = 0: at rest
    out.advance(20)
    out.targets()
    # a retransmission is answered from the cache and does not restart the lead
    out.send(wire(MsgType.SET_MOTION, 7, encode_motion([20, -20, 9, 5], [1_000_000, -1_000_000, 0, 250_000])))
    out.advance(30)
    out.send(wire(MsgType.SET_MOTION, 7, encode_motion([20, -20, 9, 5], [1_000_000, -1_000_000, 0, 250_000])))
    out.advance(19)
    out.targets()
    out.advance(1)
    out.targets()
    out.advance(10)
    out.targets()
    # SET_TARGETS ends a feedforward: its target holds
    out.send(wire(MsgType.SET_MOTION, 8, encode_motion([60, -60, 9, 20], [2_000_000, -700_000, 1, -250_000])))
    out.advance(15)
    out.send(wire(MsgType.SET_TARGETS, 9, encode_targets([90, -70, 9, 16])))
    out.advance(25)
    out.targets()
    out.advance(150)
    out.send(wire(MsgType.HEARTBEAT, 30))  # within the watchdog
    out.advance(150)
    out.positions()
    # a velocity of 0 is SET_TARGETS
    out.send(wire(MsgType.SET_MOTION, 10, encode_motion([-40, 40, 9, 16], [0, 0, 0, 0])))
    out.advance(190)
    out.positions()
    out.targets()
    # SET_ENABLE 1 holds every motor where it is, feedforward gone; SET_ENABLE 0 stops at once
    out.send(wire(MsgType.SET_MOTION, 11, encode_motion([-40, 40, 9, 16], [3_000_000, -3_000_000, 0, 5])))
    out.advance(12)
    out.send(wire(MsgType.SET_ENABLE, 12, encode_enable(True)))
    out.targets()
    out.advance(100)
    out.positions()
    out.targets()
    out.send(wire(MsgType.SET_MOTION, 13, encode_motion([100, 100, 100, 100], [500_000] * 4)))
    out.advance(9)
    out.send(wire(MsgType.SET_ENABLE, 14, encode_enable(False)))
    out.advance(40)
    out.positions()
    out.targets()
    out.send(wire(MsgType.SET_MOTION, 15, encode_motion([0, 0, 0, 0], [1, 1, 1, 1])))  # disabled
    out.send(wire(MsgType.SET_ENABLE, 16, encode_enable(True)))
    out.send(wire(MsgType.SET_POSITION, 17, encode_set_position(0b1111, [0, 0, 0, 0])))
    out.send(wire(MsgType.GET_STATUS, 18))
    out.end()

    # No time-dependent replies: the AVR build in simavr answers this session byte for byte too.
    out.start("motion_refusals")
    out.send(hello)
    out.send(wire(MsgType.SET_MOTION, 2, encode_motion([1, 2, 3, 4], [0, 0, 0, 0])))  # before SET_ENABLE
    out.send(wire(MsgType.SET_ENABLE, 3, encode_enable(True)))
    out.send(wire(MsgType.SET_MOTION, 4, encode_targets([1, 2, 3, 4])))  # 16 bytes, not 32
    out.send(wire(MsgType.SET_MOTION, 5, encode_motion([1, 2, 3], [0, 0, 0])))
    top = TOP_FEED
    out.send(wire(MsgType.SET_MOTION, 6, encode_motion([0, 0, 0, 0], [0, top + 1, 0, 0])))
    out.send(wire(MsgType.SET_MOTION, 7, encode_motion([0, 0, 0, 0], [0, 0, -top - 1, 0])))
    out.send(wire(MsgType.SET_MOTION, 8, encode_motion([0, 0, 0, -(2**31)], [0, 0, 0, 0])))
    out.send(wire(MsgType.SET_MOTION, 9, encode_motion([MAX_MOTION_TARGET + 1, 0, 0, 0], [0, 0, 0, 0])))
    extremes = encode_motion([MAX_MOTION_TARGET, -MAX_MOTION_TARGET, 0, 0], [top, -top, 0, 0])
    out.send(wire(MsgType.SET_MOTION, 10, extremes))
    out.send(wire(MsgType.SET_MOTION, 10, encode_motion([0, 0, 0, 0], [0, 0, 0, 0])))  # a retry: not executed
    out.send(wire(MsgType.SET_POSITION, 11, encode_set_position(0b0001, [0, 0, 0, 0])))
    out.send(wire(MsgType.SET_MOTION, 12, encode_motion([0, 0, 0, 0], [0, 0, 0, 0])))
    out.send(wire(MsgType.SET_ENABLE, 13, encode_enable(False)))
    out.send(wire(MsgType.SET_MOTION, 14, encode_motion([0, 0, 0, 0], [0, 0, 0, 0])))
    out.end()


def main() -> None:
    out = Writer()
    out.comment("Shared protocol test vectors: wrist_driver (Python) and firmware/src (C++) must both pass.")
    out.comment("Format: test/vectors/vector_format.py. Regenerate with test/vectors/generate_vectors.py.")
    out.lines.append("crc 313233343536373839 29b1")
    out.lines.append("crc - ffff")
    rng = random.Random(2024)
    for length in (1, 2, 7, 31, 58):
        data = bytes(rng.randrange(256) for _ in range(length))
        out.lines.append(f"crc {tohex(data)} {crc16(data):04x}")
    for raw, encoded in COBS_ANCHORS:
        assert cobs_encode(raw).hex() == encoded, raw
        out.lines.append(f"cobs {tohex(raw)} {encoded}")
    for length in (1, 60, 253, 254, 255, 300):
        data = bytes(rng.choice([0, 0, 1, 2, 255, rng.randrange(256)]) for _ in range(length))
        out.lines.append(f"cobs {tohex(data)} {tohex(cobs_encode(data))}")
    for msg_type, seq, body in [
        (MsgType.HELLO, 1, encode_hello()),
        (MsgType.HEARTBEAT, 0, b""),
        (MsgType.SET_TARGETS, 255, encode_targets([0, -1, 2**31 - 1, -(2**31)])),
        (MsgType.SET_MOTION, 17, encode_motion([1, -1, 2**30, -(2**30)], [5_000_000, -5_000_000, 0, 123])),
        (MsgType.ACK, 7, b""),
        (MsgType.STATUS, 9, bytes(range(41))),
    ]:
        out.lines.append(
            f"frame {int(msg_type):02x} {seq:02x} {tohex(body)} {tohex(wire(msg_type, seq, body))}"
        )
    streams = [
        wire(MsgType.HEARTBEAT, 3) + b"\x13\x37\x00" + wire(MsgType.GET_STATUS, 4),
        b"\x00\x00" + wire(MsgType.ACK, 5) + b"\x00",
        b"\x05\x01\x02\x00" + wire(MsgType.NAK, 6, b"\x03"),
        b"\x01" * 70 + b"\x00" + wire(MsgType.HEARTBEAT, 8),
        bytes(rng.randrange(1, 256) for _ in range(40)) + b"\x00" + wire(MsgType.SET_ENABLE, 9, b"\x01"),
    ]
    corrupted = bytearray(wire(MsgType.SET_TARGETS, 10, encode_targets([1, 2, 3, 4])))
    corrupted[5] ^= 0x40
    streams.append(bytes(corrupted) + wire(MsgType.HEARTBEAT, 11))
    for stream in streams:
        parser = FrameParser()
        frames = parser.feed(stream)
        wires = " ".join(tohex(wire(f.msg_type, f.seq, f.body)) for f in frames)
        out.lines.append(f"parse {tohex(stream)} {parser.stats.rejected} {wires}".rstrip())

    hello = wire(MsgType.HELLO, 1, encode_hello())

    out.start("handshake")
    out.send(wire(MsgType.HELLO, 1, encode_hello(2)))  # the previous protocol version (no boot id)
    out.send(wire(MsgType.HELLO, 5, encode_hello(1)))  # the first one (no SET_MOTION)
    out.send(wire(MsgType.HELLO, 4, encode_hello(4)))  # a later one
    out.send(wire(MsgType.HELLO, 2, b""))  # no version byte
    out.send(wire(MsgType.HELLO, 3, encode_hello()))  # boot id 1: the first boot of a board
    out.end()

    # The boot id is little-endian like every field; each HELLO of one boot reports the same id.
    out.start("boot_id", 0x89ABCDEF)
    out.send(wire(MsgType.HELLO, 1, encode_hello()))
    out.send(wire(MsgType.SET_ENABLE, 2, encode_enable(True)))
    out.send(wire(MsgType.HELLO, 3, encode_hello()))
    out.end()

    out.start("before_handshake")
    out.send(wire(MsgType.SET_ENABLE, 1, encode_enable(True)))
    out.send(wire(MsgType.GET_STATUS, 2))
    out.send(wire(0x30, 3))
    out.send(wire(MsgType.ACK, 4))
    out.end()

    out.start("motion")
    out.send(hello)
    out.send(wire(MsgType.SET_LIMITS, 2, encode_limits([2000, 500, 5000, 1], [20000, 3000, 1000000, 1])))
    out.send(wire(MsgType.SET_ENABLE, 3, encode_enable(True)))
    out.send(wire(MsgType.SET_TARGETS, 4, encode_targets([500, -300, 4000, 7])))
    for _ in range(6):
        out.advance(37)
        out.positions()
        out.send(wire(MsgType.GET_STATUS, 5 + _))
    out.advance(1500)
    out.positions()
    out.send(wire(MsgType.SET_TARGETS, 20, encode_targets([-20, 0, 0, 7])))
    out.advance(150)
    out.positions()
    out.send(wire(MsgType.GET_STATUS, 21))
    out.end()

    out.start("retry_is_answered_from_cache")
    out.send(hello)
    out.send(wire(MsgType.SET_ENABLE, 2, encode_enable(True)))
    out.send(wire(MsgType.SET_POSITION, 3, encode_set_position(0b0101, [100, 0, -50, 0])))
    out.send(wire(MsgType.SET_TARGETS, 4, encode_targets([110, 0, -50, 0])))
    out.advance(100)
    out.send(wire(MsgType.SET_TARGETS, 4, encode_targets([110, 0, -50, 0])))  # retransmission
    out.send(wire(MsgType.SET_POSITION, 5, encode_set_position(0b0001, [0, 0, 0, 0])))
    out.send(wire(MsgType.GET_STATUS, 6))
    out.end()

    out.start("watchdog")
    out.send(hello)
    out.send(wire(MsgType.SET_ENABLE, 2, encode_enable(True)))
    out.advance(150)
    out.send(wire(MsgType.HEARTBEAT, 3))
    out.advance(200)
    out.send(wire(MsgType.GET_STATUS, 4))
    out.advance(201)
    out.send(wire(MsgType.GET_STATUS, 5))
    out.send(wire(MsgType.SET_TARGETS, 6, encode_targets([1, 1, 1, 1])))
    out.send(wire(MsgType.SET_ENABLE, 7, encode_enable(True)))
    out.send(wire(MsgType.GET_STATUS, 8))
    out.end()

    out.start("garbage_and_bad_values")
    out.send(hello)
    out.send(b"\x42\x42\x42\x00" + wire(MsgType.HEARTBEAT, 2))
    out.send(b"\x07" * 80 + b"\x00")
    out.send(wire(MsgType.SET_LIMITS, 3, encode_limits([20000] * 4, [100] * 4)))
    out.send(wire(MsgType.SET_LIMITS, 4, encode_limits([100] * 4, [0] * 4)))
    out.send(wire(MsgType.SET_LIMITS, 5, encode_limits([100] * 3, [100] * 3)))
    out.send(wire(MsgType.SET_ENABLE, 6, b"\x02"))
    out.send(wire(MsgType.SET_ENABLE, 7, encode_enable(True)))
    out.send(wire(MsgType.SET_TARGETS, 8, encode_targets([1, 2, 3])))
    out.send(wire(MsgType.SET_POSITION, 9, encode_set_position(0x10, [0, 0, 0, 0])))
    out.send(wire(MsgType.SET_TARGETS, 10, encode_targets([1000, 0, 0, 0])))
    out.advance(50)
    out.send(wire(MsgType.SET_POSITION, 11, encode_set_position(0x01, [0, 0, 0, 0])))
    out.send(wire(MsgType.HEARTBEAT, 12, b"\x00"))
    out.send(wire(MsgType.GET_STATUS, 13))
    out.end()

    write_motion_sessions(out, hello)
    write_fine_motion_sessions(out, hello)

    out.start("random_traffic")
    fuzz = random.Random(7)
    out.send(hello)
    out.send(
        wire(MsgType.SET_LIMITS, 2, encode_limits([3000, 5000, 500, 4000], [30000, 90000, 4000, 200000]))
    )
    seq = 3
    for _ in range(120):
        choice = fuzz.random()
        if choice < 0.3:
            targets = [fuzz.randrange(-3000, 3000) for _ in range(4)]
            out.send(wire(MsgType.SET_TARGETS, seq, encode_targets(targets)))
        elif choice < 0.45:
            out.send(wire(MsgType.GET_STATUS, seq))
        elif choice < 0.55:
            out.send(wire(MsgType.SET_ENABLE, seq, encode_enable(fuzz.random() < 0.8)))
        elif choice < 0.6:
            out.send(bytes(fuzz.randrange(256) for _ in range(fuzz.randrange(1, 30))) + b"\x00")
        elif choice < 0.65:
            out.send(
                wire(
                    MsgType.SET_POSITION,
                    seq,
                    encode_set_position(fuzz.randrange(16), [fuzz.randrange(-99, 99) for _ in range(4)]),
                )
            )
        else:
            out.advance(fuzz.randrange(1, 260))
            out.positions()
        seq = (seq + 1) & 0xFF
    out.send(wire(MsgType.GET_STATUS, seq))
    out.end()

    out.start("random_motion_traffic")
    fuzz = random.Random(11)
    out.send(hello)
    out.send(
        wire(MsgType.SET_LIMITS, 2, encode_limits([3000, 5000, 500, 4000], [30000, 90000, 4000, 200000]))
    )
    out.send(wire(MsgType.SET_ENABLE, 3, encode_enable(True)))
    seq = 4
    for _ in range(160):
        choice = fuzz.random()
        if choice < 0.4:
            targets = [fuzz.randrange(-3000, 3000) for _ in range(4)]
            velocities = [fuzz.randrange(-TOP_FEED, TOP_FEED + 1) for _ in range(4)]
            out.send(wire(MsgType.SET_MOTION, seq, encode_motion(targets, velocities)))
        elif choice < 0.5:
            targets = [fuzz.randrange(-3000, 3000) for _ in range(4)]
            out.send(wire(MsgType.SET_TARGETS, seq, encode_targets(targets)))
        elif choice < 0.6:
            out.send(wire(MsgType.GET_STATUS, seq))
        elif choice < 0.65:
            out.send(wire(MsgType.SET_ENABLE, seq, encode_enable(fuzz.random() < 0.8)))
        elif choice < 0.7:
            out.send(
                wire(
                    MsgType.SET_POSITION,
                    seq,
                    encode_set_position(fuzz.randrange(16), [fuzz.randrange(-99, 99) for _ in range(4)]),
                )
            )
        else:
            out.advance(fuzz.randrange(1, 80))
            out.positions()
            out.targets()
        seq = (seq + 1) & 0xFF
    out.send(wire(MsgType.GET_STATUS, seq))
    out.end()

    VECTORS.write_text("\n".join(out.lines) + "\n")
    print(f"wrote {len(out.lines)} lines to {VECTORS}")


if __name__ == "__main__":
    main()
