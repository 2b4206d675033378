"""A ROS-free emulator of the wrist's Arduino Mega firmware on a pseudo-terminal, with fault injection.

API (the simulated rig, wrist_sim, uses exactly this)::

    from wrist_driver.emulator import DeviceEmulator, Faults
    emulator = DeviceEmulator(link_path=None, autostep=True, boot_delay=0.0, config=DeviceConfig(),
                              seed=None, clock=time.monotonic, boot_id=None)
        # link_path: where the stable symlink goes (None: a fresh temporary directory); autostep: motion on
        # the wall clock (False: only through step(dt)); boot_delay: seconds after start/reset/replug during
        # which input is swallowed, like the Mega's bootloader; config: the firmware constants (motor count,
        # microsteps/rev, watchdog_ms, max_step_rate); seed: for the fault injection's random choices and
        # the first boot id; clock: the wall clock the watchdog and uptime run on; boot_id: the first boot's
        # id in HELLO_REPLY (None: drawn from the seed, so two emulators are two boards); every reset() is
        # the next boot, its id counted on as the Mega counts its boots (device_model.next_boot_id).
    emulator.start()              # opens a pty pair, points the stable link at it, starts the I/O thread
    emulator.port                 # the stable path for the driver's `port` parameter (a symlink to the pty
                                  # slave, like /dev/serial/by-id/...); emulator.device_path is the pty itself
    emulator.positions            # np.ndarray[int64] (motor_count,): firmware step counters (steps)
    emulator.velocities           # np.ndarray[int64]: step rates (steps/s)
    emulator.shaft_steps          # np.ndarray[int64]: physical shaft positions (steps); unlike `positions`
                                  # they survive a firmware reset and a SET_POSITION (a zeroing redefines
                                  # the counters, it never turns a shaft), so a plant model reads these
    emulator.boot_id              # this boot's id (HELLO_REPLY), a new one after every reset()
    emulator.targets, emulator.moving, emulator.enabled, emulator.handshaken
    emulator.watchdog_tripped, emulator.watchdog_trips, emulator.crc_errors, emulator.frames_received
    emulator.step(dt)             # autostep=False only: advance the motion by dt seconds (whole ms carried)
    emulator.targets_received     # SET_TARGETS and SET_MOTION requests executed and acknowledged (retries
                                  # answered from the cache not counted): a lockstep's "reached"
    emulator.status_replies       # GET_STATUS requests answered with a new STATUS (retries answered from the
                                  # cache not counted), and emulator.last_status_time: the `clock` time the
                                  # newest was taken at (None before the first): which instant's state it holds
    emulator.feedforward          # np.ndarray[int64]: each target's velocity (millisteps/s; 0 = fixed target)
    emulator.last_frame_ms        # device time (ms, on `clock`) of the last valid frame (feeds the watchdog)
    emulator.on_frames = f        # f() is called on the I/O thread after each batch of frames was handled
    emulator.target_delay = d     # autostep=False only: received targets (with their velocities and the
                                  # lead, which then starts) take effect d s (of step() time) later, the
                                  # transport and firmware latency of a simulated rig
    emulator.faults = Faults(...) # garbage, drop, corrupt and late-reply probabilities (see Faults)
    emulator.inject_garbage(n)    # write n random non-frame bytes to the host now
    emulator.reset()              # firmware reset mid-run: handshake, enable and step counters lost
    emulator.unplug() / emulator.replug(reset=True)   # the USB device vanishes and comes back
    emulator.stop()               # ends the thread, closes the pty, removes the link

The watchdog and the uptime run on ``clock``: the wall clock by default, the rig's simulated time when a
simulated rig passes its own (then the watchdog measures host silence in sim time, as the loop sees it);
motion runs on the wall clock with ``autostep=True`` or only through ``step(dt)``.
All properties are thread-safe snapshots.
"""

from __future__ import annotations

import contextlib
import errno
import os
import random
import select
import tempfile
import termios
import threading
import time
import tty
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from wrist_driver.device_model import DeviceConfig, DeviceModel, next_boot_id
from wrist_driver.framing import Frame, FrameParser, encode_frame
from wrist_driver.messages import MsgType
from wrist_driver.stepper import PLAN_HZ, StepperChannel

Commanded = tuple[int, int, int, int]
"""What a request sets on a channel: target (steps), velocity (millisteps/s), target phase, lead (ms)."""


def _commanded(channel: StepperChannel) -> Commanded:
    return (channel.target, channel.feed_msps, channel.target_phase, channel.lead_ms)


def _restore(channel: StepperChannel, state: Commanded) -> None:
    channel.target, channel.feed_msps, channel.target_phase, channel.lead_ms = state


@dataclass
class Faults:
    """Fault injection, each a probability per reply (0 = never) or a delay.

    garbage_probability: random bytes (ending in a delimiter) are written before a reply.
    drop_probability: a reply is not sent at all (a lost ACK).
    corrupt_probability: one byte of a reply is flipped (the host sees a CRC error).
    late_probability / late_delay_s: a reply is held back by late_delay_s before sending.
    ignore_requests: the device reads but neither answers nor feeds its watchdog (a hung firmware).
    """

    garbage_probability: float = 0.0
    drop_probability: float = 0.0
    corrupt_probability: float = 0.0
    late_probability: float = 0.0
    late_delay_s: float = 0.05
    ignore_requests: bool = False


class DeviceEmulator:
    """The firmware's protocol and steppers behind a pty; see the module docstring for the API."""

    def __init__(
        self,
        link_path: str | None = None,
        *,
        autostep: bool = True,
        boot_delay: float = 0.0,
        config: DeviceConfig | None = None,
        seed: int | None = None,
        clock: Callable[[], float] = time.monotonic,
        boot_id: int | None = None,
    ) -> None:
        self._config = config or DeviceConfig()
        self._clock = clock
        self._autostep = autostep
        self._boot_delay = boot_delay
        self._random = random.Random(seed)
        if boot_id is None:
            # Its own stream, so the fault injection's choices stay what they were for a given seed.
            draw = random.Random(f"boot_id:{seed}") if seed is not None else random.Random()
            boot_id = 1 + draw.randrange(0xFFFFFFFE)
        if not 1 <= boot_id <= 0xFFFFFFFE:
            raise ValueError(f"boot_id must be within 1..0xFFFFFFFE (a u32 boot counter), got {boot_id}")
        self._lock = threading.RLock()
        self._temp_dir: str | None = None
        if link_path is None:
            self._temp_dir = tempfile.mkdtemp(prefix="wrist_emulator_")
            link_path = os.path.join(self._temp_dir, "usb-wrist_mega2560-if00")
        self._link_path = link_path
        self._master: int | None = None
        self._slave: int | None = None
        self._device_path: str | None = None
        self._parser = FrameParser()
        self._device = DeviceModel(self._config, boot_ms=self._now_ms(), boot_id=boot_id)
        self._shaft_offsets = np.zeros(self._config.motor_count, dtype=np.int64)
        self._boot_until = 0.0
        self._pending: list[tuple[float, bytes]] = []
        self._motion_ms = self._now_ms()
        self._manual_carry = 0.0
        self._thread: threading.Thread | None = None
        self._running = threading.Event()
        self.faults = Faults()
        self.target_delay = 0.0
        self.on_frames: Callable[[], None] | None = None  # called on the I/O thread after frames
        self._step_time = 0.0  # s of motion advanced through step(dt)
        # (step time due, each channel's commanded state as the request left it)
        self._delayed_targets: list[tuple[float, list[Commanded]]] = []
        self.targets_received = 0
        self.status_replies = 0
        self.last_status_time: float | None = None
        self.frames_received = 0
        self.replies_sent = 0
        self.resets = 0

    # -- lifecycle ------------------------------------------------------------------------------
    def start(self) -> DeviceEmulator:
        with self._lock:
            self._open_pty()
            self._boot_until = self._clock() + self._boot_delay
        self._running.set()
        self._thread = threading.Thread(target=self._run, name="wrist-device-emulator", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._running.clear()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        with self._lock:
            self._close_pty()
        if self._temp_dir is not None:
            with contextlib.suppress(OSError):
                os.rmdir(self._temp_dir)

    def __enter__(self) -> DeviceEmulator:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # -- state ----------------------------------------------------------------------------------
    @property
    def port(self) -> str:
        return self._link_path

    @property
    def device_path(self) -> str | None:
        return self._device_path

    @property
    def config(self) -> DeviceConfig:
        return self._config

    @property
    def positions(self) -> np.ndarray:
        with self._lock:
            return np.array([c.position for c in self._device.channels], dtype=np.int64)

    @property
    def targets(self) -> np.ndarray:
        with self._lock:
            return np.array([c.target for c in self._device.channels], dtype=np.int64)

    @property
    def feedforward(self) -> np.ndarray:
        with self._lock:
            return np.array([c.feed_msps for c in self._device.channels], dtype=np.int64)

    @property
    def velocities(self) -> np.ndarray:
        with self._lock:
            return np.array([c.velocity for c in self._device.channels], dtype=np.int64)

    @property
    def shaft_steps(self) -> np.ndarray:
        with self._lock:
            return self.positions + self._shaft_offsets

    @property
    def boot_id(self) -> int:
        with self._lock:
            return self._device.boot_id

    @property
    def moving(self) -> bool:
        """True while any motor has a speed, has not reached its target or has a moving target."""
        with self._lock:
            return any(c.moving for c in self._device.channels)

    @property
    def enabled(self) -> bool:
        with self._lock:
            return self._device.enabled

    @property
    def handshaken(self) -> bool:
        with self._lock:
            return self._device.handshaken

    @property
    def watchdog_tripped(self) -> bool:
        with self._lock:
            return self._device.watchdog_tripped

    @property
    def watchdog_trips(self) -> int:
        with self._lock:
            return self._device.watchdog_trips

    @property
    def crc_errors(self) -> int:
        with self._lock:
            return self._device.crc_errors

    @property
    def last_frame_ms(self) -> int:
        with self._lock:
            return self._device.last_valid_ms

    @property
    def plugged(self) -> bool:
        with self._lock:
            return self._master is not None

    # -- motion ---------------------------------------------------------------------------------
    def step(self, dt: float) -> None:
        """Advance the motion by dt seconds (manual mode); fractions of a millisecond carry over."""
        if self._autostep:
            raise RuntimeError("step(dt) drives the motion only for an emulator made with autostep=False")
        if dt < 0:
            raise ValueError(f"step(dt) needs dt >= 0 s, got {dt}")
        with self._lock:
            self._manual_carry += dt * PLAN_HZ
            ticks = int(self._manual_carry)
            self._manual_carry -= ticks
            for _ in range(ticks):
                self._step_time += 1.0 / PLAN_HZ
                while self._delayed_targets and self._delayed_targets[0][0] <= self._step_time + 1e-9:
                    _, commanded = self._delayed_targets.pop(0)
                    for channel, state in zip(self._device.channels, commanded, strict=True):
                        _restore(channel, state)
                self._device.plan_tick()
            self._device.check_watchdog(self._now_ms())

    # -- faults ---------------------------------------------------------------------------------
    def inject_garbage(self, count: int = 16) -> None:
        """Write ``count`` random bytes and a delimiter: never a valid frame (the CRC will not match)."""
        noise = bytes(self._random.randrange(1, 256) for _ in range(count)) + b"\x00"
        self._write(noise)

    def reset(self) -> None:
        """A firmware reset: the device reboots (handshake, enable, counters and step counters lost; the
        shafts stay where they are) with the next boot id."""
        with self._lock:
            self._shaft_offsets += self.positions
            boot_id = next_boot_id(self._device.boot_id)
            self._device = DeviceModel(self._config, boot_ms=self._now_ms(), boot_id=boot_id)
            self._parser = FrameParser()
            self._pending.clear()
            self._delayed_targets.clear()  # received by the firmware that was reset: lost with it
            self._boot_until = self._clock() + self._boot_delay
            self.resets += 1

    def unplug(self) -> None:
        """The USB device disappears: the pty closes (host reads fail) and the stable link is removed."""
        with self._lock:
            self._close_pty()

    def replug(self, reset: bool = True) -> None:
        """The device comes back on a new pty behind the same stable link; a real Mega reboots (reset)."""
        with self._lock:
            if reset:
                self.reset()
            self._open_pty()
            self._boot_until = self._clock() + self._boot_delay

    # -- internals ------------------------------------------------------------------------------
    def _now_ms(self) -> int:
        return int(self._clock() * 1000)

    def _open_pty(self) -> None:
        if self._master is not None:
            return
        master, slave = os.openpty()
        tty.setraw(slave, termios.TCSANOW)  # no echo, no line discipline: a plain byte pipe like USB CDC
        os.set_blocking(master, False)
        self._master, self._slave = master, slave
        self._device_path = os.ttyname(slave)
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self._link_path)
        os.symlink(self._device_path, self._link_path)

    def _close_pty(self) -> None:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self._link_path)
        for fd in (self._master, self._slave):
            if fd is not None:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self._master = self._slave = None
        self._device_path = None
        self._pending.clear()

    def _write(self, data: bytes) -> None:
        with self._lock:
            if self._master is None:
                return
            try:
                os.write(self._master, data)
            except OSError as error:
                if error.errno not in (errno.EAGAIN, errno.EIO):
                    raise

    def _run(self) -> None:
        while self._running.is_set():
            with self._lock:
                master = self._master
            if master is None:
                time.sleep(0.002)
            else:
                # Motion on the wall clock and held-back replies need the 1 ms tick; a manually stepped device
                # only has to answer, and its watchdog is checked as step() advances its time.
                wait = 0.001 if self._autostep or self._pending else 0.02
                try:
                    readable, _, _ = select.select([master], [], [], wait)
                except (OSError, ValueError):
                    readable = []
                if readable:
                    try:
                        data = os.read(master, 4096)
                    except OSError:
                        data = b""
                    if data:
                        self._receive(data)
                        if self.on_frames is not None:
                            self.on_frames()
            self._tick()

    def _receive(self, data: bytes) -> None:
        with self._lock:
            if self._clock() < self._boot_until:
                return  # the bootloader swallows what arrives while the Mega reboots
            before = self._parser.stats.rejected
            frames = self._parser.feed(data)
            for _ in range(self._parser.stats.rejected - before):
                self._device.note_crc_error()
            for frame in frames:
                self.frames_received += 1
                if self.faults.ignore_requests:
                    continue
                self._reply(self._handle(frame))

    def _handle(self, frame: Frame) -> Frame:
        """The device's answer to one frame; counts new targets (SET_TARGETS, SET_MOTION, SET_MOTION_FINE) and
        delays their effect by target_delay."""
        device = self._device
        new_request = device.last_request != (frame.msg_type, frame.seq)  # else a retry: the cached reply
        new_targets = (
            frame.msg_type in (MsgType.SET_TARGETS, MsgType.SET_MOTION, MsgType.SET_MOTION_FINE)
            and new_request
        )
        before = [_commanded(c) for c in device.channels]
        counted = [c.position for c in device.channels]
        reply = device.handle(frame, self._now_ms())
        if frame.msg_type == MsgType.SET_POSITION and reply.msg_type == MsgType.ACK:
            # A SET_POSITION redefines the counters; the shafts stay where they are.
            self._shaft_offsets += np.array(counted, dtype=np.int64) - [c.position for c in device.channels]
        if frame.msg_type == MsgType.GET_STATUS and reply.msg_type == MsgType.STATUS and new_request:
            self.status_replies += 1
            self.last_status_time = self._clock()
        if new_targets and reply.msg_type == MsgType.ACK:
            self.targets_received += 1
            if self.target_delay > 0.0 and not self._autostep:
                after = [_commanded(c) for c in device.channels]
                for channel, state in zip(device.channels, before, strict=True):
                    _restore(channel, state)
                self._delayed_targets.append((self._step_time + self.target_delay, after))
        return reply

    def _reply(self, reply: Frame) -> None:
        faults = self.faults
        wire = encode_frame(reply.msg_type, reply.seq, reply.body)
        if faults.drop_probability and self._random.random() < faults.drop_probability:
            return
        if faults.corrupt_probability and self._random.random() < faults.corrupt_probability:
            index = self._random.randrange(len(wire) - 1)
            flipped = wire[index] ^ (1 << self._random.randrange(8)) or 0x01
            wire = wire[:index] + bytes((flipped,)) + wire[index + 1 :]
        if faults.garbage_probability and self._random.random() < faults.garbage_probability:
            self.inject_garbage(self._random.randrange(1, 24))
        if faults.late_probability and self._random.random() < faults.late_probability:
            self._pending.append((self._clock() + faults.late_delay_s, wire))
            return
        self._write(wire)
        self.replies_sent += 1

    def _tick(self) -> None:
        with self._lock:
            now = self._clock()
            due = [item for item in self._pending if item[0] <= now]
            if due:
                self._pending = [item for item in self._pending if item[0] > now]
                for _, wire in due:
                    self._write(wire)
                    self.replies_sent += 1
            now_ms = int(now * 1000)
            if self._autostep:
                ticks = min(now_ms - self._motion_ms, 100)  # after a stall, do not replay seconds of motion
                for _ in range(max(ticks, 0)):
                    self._device.plan_tick()
            self._motion_ms = now_ms
            self._device.check_watchdog(now_ms)
