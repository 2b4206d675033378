"""Host side of the serial protocol: stop-and-wait requests with sequence numbers, timeouts and retries.

One request is outstanding at a time (so the Mega's 64-byte receive buffer never holds more than one frame).
A request is retransmitted with the same sequence number when no matching reply arrives within
``reply_timeout``; the firmware answers a retransmission from its reply cache without executing it twice.
Replies whose seq does not match the outstanding request (late answers to earlier tries) are discarded and
counted. Transport errors (the device vanished) raise :class:`LinkClosedError`.
"""

from __future__ import annotations

import contextlib
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from wrist_driver.framing import Frame, FrameParser, encode_frame
from wrist_driver.messages import (
    HelloReply,
    MsgType,
    NakReason,
    Status,
    describe_nak,
    encode_enable,
    encode_hello,
    encode_limits,
    encode_motion,
    encode_motion_fine,
    encode_set_position,
    encode_targets,
)


class SerialPort(Protocol):
    """What the link needs of a pyserial ``Serial``."""

    def write(self, data: bytes) -> int | None: ...
    def read(self, size: int = 1) -> bytes: ...
    @property
    def in_waiting(self) -> int: ...
    def close(self) -> None: ...


class LinkError(RuntimeError):
    """Base class of link failures."""


class LinkClosedError(LinkError):
    """The port failed (device unplugged, port closed)."""


class LinkTimeoutError(LinkError):
    """No matching reply after all retries."""


class NakError(LinkError):
    """The device refused a request."""

    def __init__(self, request: MsgType, reason: int) -> None:
        super().__init__(f"device refused {request.name}: {describe_nak(reason)}")
        self.request = request
        self.reason = reason


@dataclass
class LinkStats:
    requests: int = 0
    replies: int = 0
    retries: int = 0
    timeouts: int = 0
    naks: int = 0
    stale_replies: int = 0
    unexpected_replies: int = 0

    def as_dict(self) -> dict[str, int]:
        return dict(self.__dict__)


_EXPECTED_REPLY = {
    MsgType.HELLO: MsgType.HELLO_REPLY,
    MsgType.GET_STATUS: MsgType.STATUS,
}


class DeviceLink:
    """Requests over an open serial port. Not thread-safe: one I/O thread owns a link."""

    def __init__(
        self,
        port: SerialPort,
        *,
        reply_timeout: float = 0.05,
        max_retries: int = 3,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self._port = port
        self.reply_timeout = reply_timeout
        self.max_retries = max_retries
        self._clock = clock
        self._seq = 0
        self.parser = FrameParser()
        self._inbox: deque[Frame] = deque()
        self.stats = LinkStats()
        self.last_reply_time: float | None = None

    def close(self) -> None:
        # Closing a port whose device vanished can fail; it is closed either way.
        with contextlib.suppress(OSError):
            self._port.close()

    def request(self, msg_type: MsgType, body: bytes = b"") -> Frame:
        """Send a request and return its reply; raises NakError, LinkTimeoutError or LinkClosedError."""
        self._seq = (self._seq + 1) & 0xFF
        seq = self._seq
        wire = encode_frame(msg_type, seq, body)
        self.stats.requests += 1
        for attempt in range(self.max_retries + 1):
            if attempt:
                self.stats.retries += 1
            self._send(wire)
            reply = self._await(seq, self._clock() + self.reply_timeout)
            if reply is None:
                continue
            self.stats.replies += 1
            self.last_reply_time = self._clock()
            if reply.msg_type == MsgType.NAK:
                self.stats.naks += 1
                raise NakError(msg_type, reply.body[0] if reply.body else 0)
            expected = _EXPECTED_REPLY.get(msg_type, MsgType.ACK)
            if reply.msg_type != expected:
                self.stats.unexpected_replies += 1
                raise LinkError(
                    f"device answered {msg_type.name} with message type 0x{reply.msg_type:02x}, "
                    f"expected {expected.name}"
                )
            return reply
        self.stats.timeouts += 1
        raise LinkTimeoutError(
            f"no reply to {msg_type.name} (seq {seq}) after {self.max_retries + 1} tries "
            f"of {self.reply_timeout * 1000:.0f} ms"
        )

    def _send(self, wire: bytes) -> None:
        try:
            self._port.write(wire)
        except (OSError, ValueError) as error:  # pyserial's SerialException is an OSError
            raise LinkClosedError(f"writing to the serial port failed: {error}") from error

    def _await(self, seq: int, deadline: float) -> Frame | None:
        while True:
            while self._inbox:
                frame = self._inbox.popleft()
                if frame.seq == seq and frame.msg_type >= MsgType.ACK:
                    return frame
                self.stats.stale_replies += 1
            remaining = deadline - self._clock()
            if remaining <= 0:
                return None
            try:
                waiting = self._port.in_waiting
                chunk = self._port.read(waiting if waiting else 1)
            except (OSError, ValueError, TypeError) as error:
                raise LinkClosedError(f"reading from the serial port failed: {error}") from error
            # Frames after the awaited one in the same chunk stay queued for the next request.
            self._inbox.extend(self.parser.feed(chunk))

    # -- typed requests -------------------------------------------------------------------------
    def hello(self) -> HelloReply:
        return HelloReply.decode(self.request(MsgType.HELLO, encode_hello()).body)

    def status(self) -> Status:
        return Status.decode(self.request(MsgType.GET_STATUS).body)

    def heartbeat(self) -> None:
        self.request(MsgType.HEARTBEAT)

    def set_enable(self, enabled: bool) -> None:
        self.request(MsgType.SET_ENABLE, encode_enable(enabled))

    def set_limits(self, max_speeds: list[int], accelerations: list[int]) -> None:
        self.request(MsgType.SET_LIMITS, encode_limits(max_speeds, accelerations))

    def set_targets(self, targets: list[int]) -> None:
        self.request(MsgType.SET_TARGETS, encode_targets(targets))

    def set_motion(self, targets: list[int], velocities_msps: list[int]) -> None:
        """Targets (steps) moving at these velocities (millisteps/s) until the device's motion lead ends."""
        self.request(MsgType.SET_MOTION, encode_motion(targets, velocities_msps))

    def set_motion_fine(self, targets_millisteps: list[int], velocities_msps: list[int]) -> None:
        """Targets to 1/1000 step (millisteps) moving at these velocities (millisteps/s): SET_MOTION_FINE."""
        self.request(MsgType.SET_MOTION_FINE, encode_motion_fine(targets_millisteps, velocities_msps))

    def set_position(self, mask: int, positions: list[int]) -> None:
        self.request(MsgType.SET_POSITION, encode_set_position(mask, positions))


def is_not_ready(error: Exception) -> bool:
    """True for the NAK a freshly reset device gives before its handshake."""
    return isinstance(error, NakError) and error.reason == NakReason.NOT_READY
