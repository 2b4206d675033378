"""The firmware's protocol logic in Python: request handling, watchdog and steppers, without any I/O.

This mirrors firmware/src/device.cpp rule for rule (the shared test vectors in test/vectors/ hold the two to
each other) and is what :mod:`wrist_driver.emulator` puts behind a pseudo-terminal. Times are integer
milliseconds from a caller-supplied clock.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from wrist_driver.framing import Frame
from wrist_driver.messages import (
    PROTOCOL_VERSION,
    BodyError,
    HelloReply,
    MsgType,
    NakReason,
    Status,
    StatusFlag,
    decode_limits,
    decode_motion,
    decode_motion_fine,
    decode_set_position,
    decode_targets,
)
from wrist_driver.stepper import MAX_MOTION_TARGET, MOTION_LEAD_MS, StepperChannel

FIRMWARE_VERSION = (1, 5, 0)
MAX_ACCELERATION = 1_000_000
"""Largest accepted acceleration limit (steps/s²)."""
FIRST_BOOT_ID = 1
"""The boot id of a board whose boot counter was never written (erased EEPROM): its first boot."""


def next_boot_id(stored: int) -> int:
    """The boot id after ``stored`` (the firmware's EEPROM boot counter, u32; 0xFFFFFFFF = erased).

    Ids run 1, 2, ... 0xFFFFFFFE: never 0, never the erased value, so an erased counter and one that ran
    out both start again at 1. Mirror of ``next_boot_id`` in firmware/src/device.cpp.
    """
    return FIRST_BOOT_ID if stored >= 0xFFFFFFFE else stored + 1


@dataclass
class DeviceConfig:
    """Compile-time constants of the firmware (firmware/src/config.h)."""

    motor_count: int = 4
    microsteps_per_rev: int = 6400  # 200 full steps x 32, the DM542 DIP switches' setting
    watchdog_ms: int = 200
    max_step_rate: int = 10_000
    motion_lead_ms: int = MOTION_LEAD_MS
    protocol_version: int = PROTOCOL_VERSION  # another only to emulate an older or newer firmware
    firmware_version: tuple[int, int, int] = FIRMWARE_VERSION


@dataclass
class DeviceModel:
    """Firmware state: handshake, enable, watchdog, counters, steppers and the last reply (for retries)."""

    config: DeviceConfig = field(default_factory=DeviceConfig)
    boot_ms: int = 0
    boot_id: int = FIRST_BOOT_ID  # u32, reported in HELLO_REPLY; constant for the life of this boot

    def __post_init__(self) -> None:
        self.channels = [StepperChannel() for _ in range(self.config.motor_count)]
        self.handshaken = False
        self.enabled = False
        self.watchdog_tripped = False
        self.watchdog_trips = 0
        self.crc_errors = 0
        self.last_valid_ms = self.boot_ms
        self._last_request: tuple[int, int] | None = None
        self._last_reply: Frame | None = None

    @property
    def last_request(self) -> tuple[int, int] | None:
        """(msg_type, seq) of the last request executed: a frame with the same key is a retry."""
        return self._last_request

    # -- requests -------------------------------------------------------------------------------
    def handle(self, frame: Frame, now_ms: int) -> Frame:
        """Answer one CRC-valid request frame; every request gets exactly one reply with its seq."""
        self.last_valid_ms = now_ms
        key = (frame.msg_type, frame.seq)
        if (
            self.handshaken
            and frame.msg_type != MsgType.HELLO
            and self._last_request == key
            and self._last_reply is not None
        ):
            return self._last_reply  # a retry of the request already executed: answer again, do not redo it
        reply = self._dispatch(frame, now_ms)
        self._last_request = key
        self._last_reply = reply
        return reply

    def _dispatch(self, frame: Frame, now_ms: int) -> Frame:
        seq, body = frame.seq, frame.body

        def ack() -> Frame:
            return Frame(MsgType.ACK, seq)

        def nak(reason: NakReason) -> Frame:
            return Frame(MsgType.NAK, seq, bytes((reason,)))

        n = self.config.motor_count
        if frame.msg_type == MsgType.HELLO:
            if len(body) != 1:
                return nak(NakReason.BAD_LENGTH)
            if body[0] != self.config.protocol_version:
                return nak(NakReason.VERSION)
            self.handshaken = True
            self._disable()
            return Frame(MsgType.HELLO_REPLY, seq, self.hello_reply().encode())
        if frame.msg_type not in (
            MsgType.HEARTBEAT,
            MsgType.GET_STATUS,
            MsgType.SET_ENABLE,
            MsgType.SET_LIMITS,
            MsgType.SET_TARGETS,
            MsgType.SET_POSITION,
            MsgType.SET_MOTION,
            MsgType.SET_MOTION_FINE,
        ):
            return nak(NakReason.UNKNOWN_TYPE)
        if not self.handshaken:
            return nak(NakReason.NOT_READY)
        if frame.msg_type == MsgType.HEARTBEAT:
            return ack() if not body else nak(NakReason.BAD_LENGTH)
        if frame.msg_type == MsgType.GET_STATUS:
            if body:
                return nak(NakReason.BAD_LENGTH)
            return Frame(MsgType.STATUS, seq, self.status(now_ms).encode())
        if frame.msg_type == MsgType.SET_ENABLE:
            if len(body) != 1:
                return nak(NakReason.BAD_LENGTH)
            if body[0] not in (0, 1):
                return nak(NakReason.BAD_VALUE)
            if body[0]:
                for channel in self.channels:
                    channel.stop_here()
                self.enabled = True
                self.watchdog_tripped = False
            else:
                self._disable()
            return ack()
        if frame.msg_type == MsgType.SET_LIMITS:
            if len(body) != 8 * n:
                return nak(NakReason.BAD_LENGTH)
            speeds, accelerations = decode_limits(body)
            if any(not 1 <= s <= self.config.max_step_rate for s in speeds) or any(
                not 1 <= a <= MAX_ACCELERATION for a in accelerations
            ):
                return nak(NakReason.BAD_VALUE)
            for channel, speed, acceleration in zip(self.channels, speeds, accelerations, strict=True):
                channel.max_speed = speed
                channel.acceleration = acceleration
            return ack()
        if frame.msg_type == MsgType.SET_TARGETS:
            if len(body) != 4 * n:
                return nak(NakReason.BAD_LENGTH)
            if not self.enabled:
                return nak(NakReason.DISABLED)
            for channel, target in zip(self.channels, decode_targets(body), strict=True):
                channel.set_target(target)
            return ack()
        if frame.msg_type == MsgType.SET_MOTION:
            if len(body) != 8 * n:
                return nak(NakReason.BAD_LENGTH)
            targets, velocities = decode_motion(body)
            if any(abs(t) > MAX_MOTION_TARGET for t in targets) or any(
                abs(v) > self.config.max_step_rate * 1000 for v in velocities
            ):
                return nak(NakReason.BAD_VALUE)
            if not self.enabled:
                return nak(NakReason.DISABLED)
            for channel, target, velocity in zip(self.channels, targets, velocities, strict=True):
                channel.set_motion(target, velocity, self.config.motion_lead_ms)
            return ack()
        if frame.msg_type == MsgType.SET_MOTION_FINE:
            if len(body) != 8 * n:
                return nak(NakReason.BAD_LENGTH)
            targets, velocities = decode_motion_fine(body)
            if any(abs(v) > self.config.max_step_rate * 1000 for v in velocities):
                return nak(NakReason.BAD_VALUE)
            if not self.enabled:
                return nak(NakReason.DISABLED)
            for channel, target, velocity in zip(self.channels, targets, velocities, strict=True):
                channel.set_motion_fine(target, velocity, self.config.motion_lead_ms)
            return ack()
        # SET_POSITION
        if len(body) != 1 + 4 * n:
            return nak(NakReason.BAD_LENGTH)
        try:
            mask, positions = decode_set_position(body)
        except BodyError:
            return nak(NakReason.BAD_LENGTH)
        if mask >> n:
            return nak(NakReason.BAD_VALUE)
        chosen = [i for i in range(n) if mask & (1 << i)]
        if any(self.channels[i].moving for i in chosen):
            return nak(NakReason.BUSY)
        for i in chosen:
            self.channels[i].position = positions[i]
            self.channels[i].stop_here()
        return ack()

    def _disable(self) -> None:
        self.enabled = False
        for channel in self.channels:
            channel.stop_here()

    # -- time -----------------------------------------------------------------------------------
    def check_watchdog(self, now_ms: int) -> bool:
        """Disable the motors if no valid frame came for longer than the watchdog; True on a new trip."""
        if self.enabled and now_ms - self.last_valid_ms > self.config.watchdog_ms:
            self._disable()
            self.watchdog_tripped = True
            self.watchdog_trips = (self.watchdog_trips + 1) & 0xFFFF
            return True
        return False

    def plan_tick(self) -> list[int]:
        """One millisecond of motion; returns the steps each motor took (zero while disabled)."""
        if not self.enabled:
            return [0] * len(self.channels)
        return [channel.plan_tick() for channel in self.channels]

    def note_crc_error(self) -> None:
        self.crc_errors = (self.crc_errors + 1) & 0xFFFF

    # -- replies --------------------------------------------------------------------------------
    def hello_reply(self) -> HelloReply:
        return HelloReply(
            self.config.protocol_version,
            self.config.firmware_version,
            self.config.motor_count,
            self.config.microsteps_per_rev,
            self.config.watchdog_ms,
            self.config.max_step_rate,
            self.config.motion_lead_ms,
            self.boot_id,
        )

    def status(self, now_ms: int) -> Status:
        flags = StatusFlag(0)
        if self.enabled:
            flags |= StatusFlag.ENABLED
        if self.watchdog_tripped:
            flags |= StatusFlag.WATCHDOG_TRIPPED
        if any(channel.velocity_msps for channel in self.channels):
            flags |= StatusFlag.MOVING
        if self.handshaken:
            flags |= StatusFlag.HANDSHAKEN
        return Status(
            (now_ms - self.boot_ms) & 0xFFFFFFFF,
            flags,
            self.watchdog_trips,
            self.crc_errors,
            tuple(channel.position for channel in self.channels),
            tuple(channel.velocity for channel in self.channels),
        )
