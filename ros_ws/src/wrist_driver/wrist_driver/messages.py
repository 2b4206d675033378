"""Message types of the wrist serial protocol (PROTOCOL.md) and their body codecs.

All integers are little-endian. Host requests use types 0x01..0x3F, device replies 0x80..0xBF. Every
request is answered by exactly one reply carrying the request's sequence number: ACK, NAK (with a reason),
HELLO_REPLY (for HELLO) or STATUS (for GET_STATUS).
"""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass

PROTOCOL_VERSION = 4
"""4: SET_MOTION_FINE (moving targets to 1/1000 of a microstep); 3: boot_id in HELLO_REPLY (which boot of the
firmware answers); 2: SET_MOTION (targets with a velocity) and motion_lead_ms in HELLO_REPLY; 1 had neither."""


class MsgType(enum.IntEnum):
    HELLO = 0x01
    HEARTBEAT = 0x02
    GET_STATUS = 0x03
    SET_ENABLE = 0x04
    SET_LIMITS = 0x05
    SET_TARGETS = 0x06
    SET_POSITION = 0x07
    SET_MOTION = 0x08
    SET_MOTION_FINE = 0x09

    ACK = 0x80
    NAK = 0x81
    HELLO_REPLY = 0x82
    STATUS = 0x83


class NakReason(enum.IntEnum):
    BAD_LENGTH = 1
    UNKNOWN_TYPE = 2
    NOT_READY = 3
    BAD_VALUE = 4
    DISABLED = 5
    VERSION = 6
    BUSY = 7


NAK_DESCRIPTIONS = {
    NakReason.BAD_LENGTH: "body length does not match the message type",
    NakReason.UNKNOWN_TYPE: "unknown message type",
    NakReason.NOT_READY: "no handshake since the device booted (send HELLO first)",
    NakReason.BAD_VALUE: "a field is out of range",
    NakReason.DISABLED: "motors are disabled (enable them first; a watchdog trip disables them)",
    NakReason.VERSION: (
        f"the firmware does not speak this driver's protocol version {PROTOCOL_VERSION} "
        "(flash the firmware built from the same source, wrist_driver/firmware)"
    ),
    NakReason.BUSY: "motors must be at rest for this command",
}


def describe_nak(reason: int) -> str:
    try:
        return f"{NakReason(reason).name}: {NAK_DESCRIPTIONS[NakReason(reason)]}"
    except ValueError:
        return f"unknown NAK reason {reason}"


class StatusFlag(enum.IntFlag):
    ENABLED = 0x01
    WATCHDOG_TRIPPED = 0x02
    MOVING = 0x04
    HANDSHAKEN = 0x08


class BodyError(ValueError):
    """A message body whose size or contents do not match its type."""


@dataclass(frozen=True)
class HelloReply:
    protocol_version: int
    firmware_version: tuple[int, int, int]
    motor_count: int
    microsteps_per_rev: int
    watchdog_ms: int
    max_step_rate: int
    motion_lead_ms: int = 50
    """How long (ms) a SET_MOTION target keeps moving along its velocity without a newer command."""
    boot_id: int = 1
    """Which boot of the firmware this is (u32, chosen at boot: the Mega counts its boots in EEPROM). The
    step counters are continuous only within one boot: the host trusts its saved counts on the same boot id."""

    _FORMAT = struct.Struct("<BBBBBHHHHI")

    def encode(self) -> bytes:
        return self._FORMAT.pack(
            self.protocol_version,
            *self.firmware_version,
            self.motor_count,
            self.microsteps_per_rev,
            self.watchdog_ms,
            self.max_step_rate,
            self.motion_lead_ms,
            self.boot_id,
        )

    @classmethod
    def decode(cls, body: bytes) -> HelloReply:
        if len(body) != cls._FORMAT.size:
            version = f"protocol version {body[0]}" if body else "no protocol version"
            raise BodyError(
                f"HELLO_REPLY body must be {cls._FORMAT.size} bytes (protocol {PROTOCOL_VERSION}), got "
                f"{len(body)} ({version})"
            )
        version, major, minor, patch, motors, microsteps, watchdog_ms, max_rate, lead, boot = (
            cls._FORMAT.unpack(body)
        )
        return cls(version, (major, minor, patch), motors, microsteps, watchdog_ms, max_rate, lead, boot)

    @property
    def firmware_version_text(self) -> str:
        return ".".join(str(part) for part in self.firmware_version)

    @property
    def boot_id_text(self) -> str:
        return f"{self.boot_id:#010x}"


@dataclass(frozen=True)
class Status:
    """Device status: uptime (ms), flags, counters and per-motor step positions and rates (steps/s)."""

    uptime_ms: int
    flags: StatusFlag
    watchdog_trips: int
    crc_errors: int
    positions: tuple[int, ...]
    velocities: tuple[int, ...]

    _HEAD = struct.Struct("<IBHH")

    def encode(self) -> bytes:
        head = self._HEAD.pack(self.uptime_ms, int(self.flags), self.watchdog_trips, self.crc_errors)
        motors = b"".join(
            struct.pack("<ii", p, v) for p, v in zip(self.positions, self.velocities, strict=True)
        )
        return head + motors

    @classmethod
    def decode(cls, body: bytes) -> Status:
        if len(body) < cls._HEAD.size or (len(body) - cls._HEAD.size) % 8:
            raise BodyError(f"STATUS body must be {cls._HEAD.size} + 8 n bytes, got {len(body)}")
        uptime, flags, trips, crc_errors = cls._HEAD.unpack_from(body)
        count = (len(body) - cls._HEAD.size) // 8
        pairs = struct.unpack_from(f"<{2 * count}i", body, cls._HEAD.size)
        return cls(uptime, StatusFlag(flags), trips, crc_errors, tuple(pairs[0::2]), tuple(pairs[1::2]))

    @property
    def enabled(self) -> bool:
        return bool(self.flags & StatusFlag.ENABLED)

    @property
    def watchdog_tripped(self) -> bool:
        return bool(self.flags & StatusFlag.WATCHDOG_TRIPPED)


def encode_hello(protocol_version: int = PROTOCOL_VERSION) -> bytes:
    return struct.pack("<B", protocol_version)


def encode_enable(enabled: bool) -> bytes:
    return struct.pack("<B", 1 if enabled else 0)


def encode_limits(max_speeds: list[int], accelerations: list[int]) -> bytes:
    """Per-motor speed (steps/s) and acceleration (steps/s²) limits, both unsigned 32-bit."""
    return b"".join(struct.pack("<II", s, a) for s, a in zip(max_speeds, accelerations, strict=True))


def decode_limits(body: bytes) -> tuple[list[int], list[int]]:
    if len(body) % 8:
        raise BodyError(f"SET_LIMITS body must be 8 n bytes, got {len(body)}")
    values = struct.unpack(f"<{len(body) // 4}I", body)
    return list(values[0::2]), list(values[1::2])


def encode_targets(targets: list[int]) -> bytes:
    """Absolute step targets, signed 32-bit, one per motor."""
    return struct.pack(f"<{len(targets)}i", *targets)


def decode_targets(body: bytes) -> list[int]:
    if len(body) % 4:
        raise BodyError(f"SET_TARGETS body must be 4 n bytes, got {len(body)}")
    return list(struct.unpack(f"<{len(body) // 4}i", body))


def encode_motion(targets: list[int], velocities_msps: list[int]) -> bytes:
    """SET_MOTION: per motor an absolute target (steps, i32) and its velocity (millisteps/s, i32)."""
    return b"".join(struct.pack("<ii", t, v) for t, v in zip(targets, velocities_msps, strict=True))


def decode_motion(body: bytes) -> tuple[list[int], list[int]]:
    """SET_MOTION body → (targets in steps, velocities in millisteps/s)."""
    if len(body) % 8:
        raise BodyError(f"SET_MOTION body must be 8 n bytes, got {len(body)}")
    values = struct.unpack(f"<{len(body) // 4}i", body)
    return list(values[0::2]), list(values[1::2])


def encode_motion_fine(targets_millisteps: list[int], velocities_msps: list[int]) -> bytes:
    """SET_MOTION_FINE: per motor an absolute target (millisteps: 1/1000 microstep, i32) and its velocity
    (millisteps/s, i32)."""
    return encode_motion(targets_millisteps, velocities_msps)


def decode_motion_fine(body: bytes) -> tuple[list[int], list[int]]:
    """SET_MOTION_FINE body → (targets in millisteps, velocities in millisteps/s)."""
    if len(body) % 8:
        raise BodyError(f"SET_MOTION_FINE body must be 8 n bytes, got {len(body)}")
    return decode_motion(body)


def encode_set_position(mask: int, positions: list[int]) -> bytes:
    """Redefine the current step count of the motors in ``mask`` (bit i = motor i+1): zeroing."""
    return struct.pack(f"<B{len(positions)}i", mask, *positions)


def decode_set_position(body: bytes) -> tuple[int, list[int]]:
    if len(body) < 1 or (len(body) - 1) % 4:
        raise BodyError(f"SET_POSITION body must be 1 + 4 n bytes, got {len(body)}")
    mask = body[0]
    return mask, list(struct.unpack_from(f"<{(len(body) - 1) // 4}i", body, 1))
