"""Reader and runner of the shared protocol test vectors (protocol_vectors.txt), for the Python side.

The C++ side reads the same file in firmware/host/wrist_fw_host.cpp (--selftest). Line format, hex bytes
lowercase, ``-`` for no bytes, ``#`` starts a comment:

    crc <data> <crc16, 4 hex digits>
    cobs <raw> <encoded>
    frame <type> <seq> <body> <wire>                 wire = COBS(payload) 00
    parse <stream> <rejected> [<wire of each frame the parser yields>...]
    session <name> [<boot id>]                        a fresh device booted at t = 0 ms (boot id default 1)
      send <bytes fed to the device> <concatenated reply wire bytes, or ->
      advance <ms>                                    per ms: plan + step, then the watchdog check
      positions <step count of each motor>
      targets <target of each motor, steps: a SET_MOTION's moves>
    end
"""

from __future__ import annotations

from pathlib import Path

from wrist_driver.device_model import FIRST_BOOT_ID, DeviceModel
from wrist_driver.framing import FrameParser, cobs_encode, crc16, encode_frame

VECTORS = Path(__file__).with_name("protocol_vectors.txt")


def unhex(text: str) -> bytes:
    return b"" if text == "-" else bytes.fromhex(text)


def tohex(data: bytes) -> str:
    return data.hex() if data else "-"


class Session:
    """A device model fed bytes the way the emulator feeds it, on a millisecond clock."""

    def __init__(self, boot_id: int = FIRST_BOOT_ID) -> None:
        self.device = DeviceModel(boot_ms=0, boot_id=boot_id)
        self.parser = FrameParser()
        self.now_ms = 0

    def send(self, data: bytes) -> bytes:
        before = self.parser.stats.rejected
        frames = self.parser.feed(data)
        for _ in range(self.parser.stats.rejected - before):
            self.device.note_crc_error()
        replies = b""
        for frame in frames:
            reply = self.device.handle(frame, self.now_ms)
            replies += encode_frame(reply.msg_type, reply.seq, reply.body)
        return replies

    def advance(self, milliseconds: int) -> None:
        for _ in range(milliseconds):
            self.now_ms += 1
            self.device.plan_tick()
            self.device.check_watchdog(self.now_ms)

    def positions(self) -> list[int]:
        return [channel.position for channel in self.device.channels]

    def targets(self) -> list[int]:
        return [channel.target for channel in self.device.channels]


def check_line(tokens: list[str], session: Session | None) -> str | None:
    """Check one non-session line against the Python implementation; a message if it disagrees."""
    kind = tokens[0]
    if kind == "crc":
        got = f"{crc16(unhex(tokens[1])):04x}"
        return None if got == tokens[2] else f"crc16 gives {got}, vector says {tokens[2]}"
    if kind == "cobs":
        got = tohex(cobs_encode(unhex(tokens[1])))
        return None if got == tokens[2] else f"cobs gives {got}, vector says {tokens[2]}"
    if kind == "frame":
        got = tohex(encode_frame(int(tokens[1], 16), int(tokens[2], 16), unhex(tokens[3])))
        return None if got == tokens[4] else f"frame gives {got}, vector says {tokens[4]}"
    if kind == "parse":
        parser = FrameParser()
        frames = parser.feed(unhex(tokens[1]))
        got = [str(parser.stats.rejected)] + [tohex(encode_frame(f.msg_type, f.seq, f.body)) for f in frames]
        return None if got == tokens[2:] else f"parser gives {got}, vector says {tokens[2:]}"
    raise ValueError(f"unknown vector kind {kind!r}")


def run_file(path: Path = VECTORS) -> tuple[int, list[str]]:
    """Check every vector; returns (vectors checked, failure messages with line numbers)."""
    failures: list[str] = []
    checked = 0
    session: Session | None = None
    name = ""
    for number, raw in enumerate(path.read_text().splitlines(), start=1):
        tokens = raw.split("#", 1)[0].split()
        if not tokens:
            continue
        kind = tokens[0]
        problem = None
        if kind == "session":
            session, name = Session(*(int(t) for t in tokens[2:3])), tokens[1]
            continue
        if kind == "end":
            session = None
            continue
        checked += 1
        if kind in ("send", "advance", "positions", "targets"):
            if session is None:
                raise ValueError(f"line {number}: {kind} outside a session")
            if kind == "send":
                got = tohex(session.send(unhex(tokens[1])))
                if got != tokens[2]:
                    problem = f"session {name}: reply {got}, vector says {tokens[2]}"
            elif kind == "advance":
                session.advance(int(tokens[1]))
            else:
                want = [int(t) for t in tokens[1:]]
                got = session.positions() if kind == "positions" else session.targets()
                if got != want:
                    problem = f"session {name}: {kind} {got}, vector says {want}"
        else:
            problem = check_line(tokens, session)
        if problem:
            failures.append(f"line {number}: {problem}")
    return checked, failures
