"""The driver's device connection: open, handshake, configure, keep alive, recover. ROS-free.

:class:`DeviceConnection` owns the serial port and a :class:`~wrist_driver.link.DeviceLink`. One I/O thread
calls :meth:`service` in a loop; other threads hand it targets and their velocities with
:meth:`submit_motion` (or fixed targets with :meth:`submit_targets`) and read :meth:`snapshot`. Lifecycle
transitions call :meth:`connect`, :meth:`set_enabled` and :meth:`close`.

Who paces the STATUS polls (``status_clock``):

- ``"wall"``: the I/O thread polls every ``status_period`` of its own (wall) clock; the newest reply is in
  :meth:`snapshot`, for whoever republishes it.
- ``"node"``: the node asks for each poll with :meth:`request_status`, tagged with its own time (its node
  clock, sim time under the simulated rig); the I/O thread makes one STATUS exchange for it, before anything
  else it has to send, and hands the reply with that tag to ``on_status`` (on the I/O thread). A request not
  yet served is replaced by a newer one (``status_polls_superseded``); one that cannot be served (link down,
  a reboot found instead) is dropped and counted (``status_polls_dropped``), never answered later with
  another instant's state. The I/O thread still polls on its own when no STATUS was exchanged for
  ``heartbeat_period`` (instead of a HEARTBEAT), so the device stays supervised (watchdog trips, enable,
  reboots) while the node clock stands still; those replies go to :meth:`snapshot` only.

Recovery rules: a transport error or a request unanswered after all retries marks the link DISCONNECTED and
the port is reopened every ``reconnect_period`` until a handshake succeeds (a stable /dev/serial/by-id path
finds the device again after it re-enumerates). Every handshake reads the device's boot id (HELLO_REPLY):

- the first device a connection (or the node before it: ``previous_boot``) ever sees is adopted with its step
  counts, as at start-up;
- the same boot (boot id unchanged, uptime not gone back) kept counting while the link was down: the host
  carries on with the device's own counts (writing back its last reading, up to a status period old, would
  be the error) and re-enables the motors if they should be enabled; with
  ``restore_positions_after_reset`` false it treats even that as positions unknown;
- another boot (a NOT_READY refusal, an uptime that went back, a new boot id: the firmware rebooted, or
  another board answers on the port) never gets the old counts: its counters restart at 0 while the shafts
  may have moved (turned by hand, or pulled by the tendons while the drivers were off). The positions are
  then unknown: the motors stay disabled, :meth:`set_enabled` refuses, until :meth:`zero` defines them.

A watchdog trip seen in STATUS is counted and, if the motors should be enabled, they are re-enabled.
"""

from __future__ import annotations

import contextlib
import enum
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from wrist_driver.link import (
    DeviceLink,
    LinkClosedError,
    LinkError,
    LinkTimeoutError,
    NakError,
    SerialPort,
    is_not_ready,
)
from wrist_driver.mapping import MotorMapping
from wrist_driver.messages import PROTOCOL_VERSION, BodyError, HelloReply, NakReason, Status

STATUS_CLOCKS = ("node", "wall")
"""Who paces the STATUS polls: the node (request_status) or the I/O thread's wall clock (module docstring)."""


class ConnectionState(enum.Enum):
    CLOSED = "closed"
    DISCONNECTED = "disconnected"
    CONNECTED = "connected"


class DeviceConnectionError(RuntimeError):
    """Opening or handshaking with the device failed; the message says why."""


@dataclass(frozen=True)
class BootRecord:
    """Which boot of the device the host knows and whether it trusts its step counts (carried over from one
    connection to the next, so a cleanup and configure does not forget a reboot)."""

    boot_id: int
    uptime_ms: int
    positions_known: bool
    problem: str = ""  # why the positions are unknown


@dataclass(frozen=True)
class ConnectionSettings:
    port: str = "/dev/serial/by-id/usb-Arduino__www.arduino.cc__0042-if00"
    baud_rate: int = 115200
    reply_timeout: float = 0.05
    max_retries: int = 3
    handshake_timeout: float = 4.0
    reconnect_period: float = 0.5
    status_period: float = 0.02
    heartbeat_period: float = 0.05
    restore_positions_after_reset: bool = True
    status_clock: str = "wall"  # one of STATUS_CLOCKS

    def __post_init__(self) -> None:
        if self.status_clock not in STATUS_CLOCKS:
            raise ValueError(f"status_clock must be one of {list(STATUS_CLOCKS)}, got {self.status_clock!r}")

    @property
    def own_poll_period(self) -> float:
        """Wall time (s) after which the I/O thread polls STATUS by itself (module docstring)."""
        return self.status_period if self.status_clock == "wall" else self.heartbeat_period


def open_serial(port: str, baud_rate: int) -> SerialPort:
    """Open a pyserial port: short read timeout so the link can keep its own deadlines."""
    import serial  # deferred: pyserial is only needed when a real port is opened

    try:
        return serial.Serial(port, baudrate=baud_rate, timeout=0.005, write_timeout=0.5, exclusive=True)
    except (serial.SerialException, OSError, ValueError) as error:
        raise DeviceConnectionError(f"cannot open serial port {port!r} at {baud_rate} Bd: {error}") from error


@dataclass
class ConnectionCounters:
    connects: int = 0
    disconnects: int = 0
    device_resets: int = 0  # another boot than the one known: a reboot, or another board
    same_boot_reconnects: int = 0  # reconnected to the boot it knew: step counts carried on
    watchdog_trips: int = 0
    re_enables: int = 0
    targets_sent: int = 0
    targets_superseded: int = 0  # replaced by a newer command before the link was free to send them
    targets_failed: int = 0
    failures_by_reason: dict[str, int] = field(default_factory=dict)
    # status_clock "node": polls asked for (request_status), answered (handed to on_status), replaced by a
    # newer request before they were served, dropped (not connected, link lost, a reboot found instead)
    status_polls_requested: int = 0
    status_polls_answered: int = 0
    status_polls_superseded: int = 0
    status_polls_dropped: int = 0


@dataclass(frozen=True)
class Snapshot:
    state: ConnectionState
    hello: HelloReply | None
    status: Status | None
    status_time: float | None
    last_reply_time: float | None
    enabled_wanted: bool
    link_stats: dict[str, int]
    host_crc_errors: int
    counters: ConnectionCounters
    last_error: str
    last_failure: str
    boot_id: int | None = None
    positions_known: bool = True
    positions_problem: str = ""  # why not known: what to do about it


class DeviceConnection:
    """See the module docstring. Two locks, taken in this order and never the other way round:

    ``_io_lock`` serialises requests on the installed link (one request outstanding); ``_lock`` guards the
    state the other threads read (:meth:`snapshot`) or hand over (:meth:`submit_targets`) and is held only
    for short updates, never across serial I/O. A reconnect handshakes on a link of its own, outside both
    locks, and installs it when it is ready, so a lost or hung device never blocks :meth:`snapshot`.
    """

    def __init__(
        self,
        settings: ConnectionSettings,
        mapping: MotorMapping,
        *,
        open_port: Callable[[str, int], SerialPort] = open_serial,
        clock: Callable[[], float] = time.monotonic,
        log: Callable[[str], None] = lambda _message: None,
        warn: Callable[[str], None] | None = None,
        previous_boot: BootRecord | None = None,
        on_status: Callable[[int, Status], None] | None = None,
    ) -> None:
        self.settings = settings
        # status_clock "node": called on the I/O thread with (the request's tag, its STATUS), outside the locks
        self._on_status = on_status
        self._status_request: int | None = None  # tag of the poll asked for and not yet served
        self.mapping = mapping
        self._open_port = open_port
        self._clock = clock
        self._log = log
        self._warn = warn or log
        self._lock = threading.RLock()  # state; short critical sections only
        self._io_lock = threading.RLock()  # the installed link; held through its requests
        self._work = threading.Event()
        self._link: DeviceLink | None = None
        self._state = ConnectionState.CLOSED
        self._hello: HelloReply | None = None
        self._status: Status | None = None
        self._status_time: float | None = None
        self._enabled_wanted = False
        self._pending_targets: tuple[list[int], list[int]] | None = None  # (millisteps, millisteps/s)
        self._next_attempt = 0.0
        self._last_tx = 0.0
        self._last_uptime: int | None = previous_boot.uptime_ms if previous_boot else None
        self._boot_id: int | None = previous_boot.boot_id if previous_boot else None
        self._positions_known = previous_boot.positions_known if previous_boot else True
        self._positions_problem = previous_boot.problem if previous_boot else ""
        self._device_trips: int | None = None
        self._retired_stats: dict[str, int] = {}
        self._retired_crc_errors = 0
        self.counters = ConnectionCounters()
        self.last_error = ""
        self.last_failure = ""

    # -- transitions (any thread) ---------------------------------------------------------------
    def connect(self) -> HelloReply:
        """Open the port and handshake within handshake_timeout; raises DeviceConnectionError on failure."""
        with self._lock:
            self._state = ConnectionState.DISCONNECTED
        try:
            link, hello = self._handshake()
            self._install(link, hello)
        except DeviceConnectionError as error:
            with self._lock:
                self.last_error = str(error)
            raise
        return hello

    def close(self) -> None:
        """Disable the motors (best effort) and close the port; a reconnect under way gives up."""
        with self._lock:
            was_connected = self._state == ConnectionState.CONNECTED
            self._state = ConnectionState.CLOSED
            self._enabled_wanted = False
            self._pending_targets = None
            self._drop_status_request()
        self._work.set()
        with self._io_lock:
            if self._link is not None and was_connected:
                # Closing anyway if this fails: the firmware watchdog disables the motors without us.
                with contextlib.suppress(LinkError):
                    self._link.set_enable(False)
            self._drop_link()

    def set_enabled(self, enabled: bool) -> None:
        """Enable or disable the motors now; raises DeviceConnectionError if the device does not confirm.

        Never waits for a reconnect: while the device is away, enabling is refused at once and disabling
        is recorded for the reconnect to apply. A failed enable leaves the motors wanted off. The I/O
        thread's supervision brings the device to the wanted state should a handshake have raced this.
        """
        with self._lock:
            self._pending_targets = None
            if self._state != ConnectionState.CONNECTED:
                self._enabled_wanted = False
                if enabled:
                    raise DeviceConnectionError(f"cannot enable the motors: link is {self._state.value}")
                return
            if enabled and not self._positions_known:
                self._enabled_wanted = False
                raise DeviceConnectionError(f"cannot enable the motors: {self._positions_problem}")
        with self._io_lock:
            with self._lock:
                link = self._link if self._state == ConnectionState.CONNECTED else None
                self._enabled_wanted = enabled and link is not None
                state = self._state
            if link is None:
                if enabled:
                    raise DeviceConnectionError(f"cannot enable the motors: link is {state.value}")
                return
            try:
                link.set_enable(enabled)
                self._refresh_status(link)
            except LinkError as error:
                if enabled:
                    with self._lock:
                        self._enabled_wanted = False
                self._on_link_error(error)
                raise DeviceConnectionError(
                    f"device did not confirm {'enable' if enabled else 'disable'}: {error}"
                ) from error

    def zero(self, positions: list[int]) -> None:
        """Define the motors' current positions as these step counts (SET_POSITION on every motor).

        Raises DeviceConnectionError with the reason: not connected, or the device refused (motors moving).
        """
        if self._connected_link() is None:
            raise DeviceConnectionError(f"cannot zero: link is {self.state.value}")
        with self._io_lock:
            link = self._connected_link()
            if link is None:
                raise DeviceConnectionError(f"cannot zero: link is {self.state.value}")
            try:
                link.set_position((1 << self.mapping.motor_count) - 1, list(positions))
            except LinkError as error:
                self._on_link_error(error)
                raise DeviceConnectionError(f"zeroing failed: {error}") from error
            with self._lock:
                recovered = not self._positions_known
                self._positions_known, self._positions_problem = True, ""
            if recovered:
                self._log(
                    f"positions defined by zeroing at steps {list(positions)}: the motors may be enabled"
                )
            try:
                self._refresh_status(link)
                self._supervise(link)  # enables the motors if they are wanted (they were held off unknown)
            except LinkError as error:
                self._on_link_error(error)
                raise DeviceConnectionError(f"zeroed, but the device stopped answering: {error}") from error

    def submit_motion(self, targets: list[int], velocities_msps: list[int]) -> None:
        """Queue whole-step targets (steps) and their velocities (millisteps/s) for the I/O thread; a newer
        command replaces one not yet sent."""
        self.submit_fine_motion([1000 * int(t) for t in targets], velocities_msps)

    def submit_fine_motion(self, targets_millisteps: list[int], velocities_msps: list[int]) -> None:
        """Queue targets to 1/1000 step (millisteps) and their velocities (millisteps/s) for the I/O thread
        (SET_MOTION_FINE); a newer command replaces one not yet sent."""
        if len(velocities_msps) != len(targets_millisteps):
            raise ValueError(
                f"{len(targets_millisteps)} targets but {len(velocities_msps)} velocities; expected one each"
            )
        with self._lock:
            if self._pending_targets is not None:
                self.counters.targets_superseded += 1
            self._pending_targets = (list(targets_millisteps), list(velocities_msps))
        self._work.set()

    def submit_targets(self, targets: list[int]) -> None:
        """Queue fixed step targets (velocity 0) for the I/O thread; a newer command replaces one not yet sent."""
        self.submit_motion(targets, [0] * len(targets))

    def request_status(self, tag: int) -> bool:
        """status_clock "node": ask the I/O thread for one STATUS exchange, its reply handed to ``on_status``
        with ``tag`` (the node's time of the request, ns). False (counted as dropped) when not connected: no
        reply will come. A request not yet served is replaced (counted as superseded)."""
        with self._lock:
            self.counters.status_polls_requested += 1
            if self._state != ConnectionState.CONNECTED:
                self.counters.status_polls_dropped += 1
                return False
            if self._status_request is not None:
                self.counters.status_polls_superseded += 1
            self._status_request = tag
        self._work.set()
        return True

    def wait_for_work(self, timeout: float) -> None:
        """For the I/O thread between service() rounds: sleep up to ``timeout`` s, less if targets arrive."""
        self._work.wait(timeout)

    @property
    def state(self) -> ConnectionState:
        with self._lock:
            return self._state

    def boot_record(self) -> BootRecord | None:
        """The boot the host knows (None before the first handshake): hand it to the next connection."""
        with self._lock:
            if self._boot_id is None:
                return None
            return BootRecord(
                self._boot_id, self._last_uptime or 0, self._positions_known, self._positions_problem
            )

    # -- I/O thread -----------------------------------------------------------------------------
    def service(self) -> float:
        """One round of I/O, one exchange: reconnect, or else a requested STATUS, a STATUS due, targets or a
        heartbeat, in that order. Returns the idle time (s)."""
        self._work.clear()  # before looking for targets: one submitted after this wakes the next wait
        with self._lock:
            state, next_attempt = self._state, self._next_attempt
            if state != ConnectionState.CONNECTED:
                self._drop_status_request()  # answered after the reconnect, it would hold a later state
        if state == ConnectionState.CLOSED:
            return 0.05
        if state == ConnectionState.DISCONNECTED:
            if self._clock() >= next_attempt:
                self._reconnect()
            with self._lock:
                return max(0.0, self._next_attempt - self._clock())
        answered: tuple[int, Status] | None = None
        with self._io_lock:
            with self._lock:
                link = self._connected_link()
                if link is None:
                    return 0.0  # closed or lost meanwhile
                now = self._clock()
                request, self._status_request = self._status_request, None
                status_due = request is None and (
                    self._status_time is None or now - self._status_time >= self.settings.own_poll_period
                )
                targets = None
                if self._pending_targets is not None and request is None and not status_due:
                    targets, self._pending_targets = self._pending_targets, None
                heartbeat_due = now - self._last_tx >= self.settings.heartbeat_period
            try:
                if request is not None:
                    status = self._refresh_status(link)
                    if status is None:  # the device rebooted: that STATUS is no state of the motors
                        with self._lock:
                            self.counters.status_polls_dropped += 1
                    else:
                        answered = (request, status)  # the device's state, whatever supervision finds next
                    self._supervise(link)
                elif targets is not None:
                    self._send_targets(link, targets)
                elif status_due:
                    self._refresh_status(link)
                    self._supervise(link)
                elif heartbeat_due:
                    link.heartbeat()
                    with self._lock:
                        self._last_tx = self._clock()
            except LinkError as error:
                if request is not None and answered is None:
                    with self._lock:
                        self.counters.status_polls_dropped += 1
                self._on_link_error(error)
                if answered is None:
                    return 0.0
        if answered is not None:
            with self._lock:
                self.counters.status_polls_answered += 1
            if self._on_status is not None:
                self._on_status(*answered)
        with self._lock:
            if (
                self._pending_targets is not None
                or self._status_request is not None
                or self._status_time is None
            ):
                return 0.0
            now = self._clock()
            return max(
                0.0,
                min(
                    self._status_time + self.settings.own_poll_period - now,
                    self._last_tx + self.settings.heartbeat_period - now,
                ),
            )

    def snapshot(self) -> Snapshot:
        """The state for diagnostics and commands; never waits for serial I/O."""
        with self._lock:
            stats = dict(self._retired_stats)
            crc = self._retired_crc_errors
            link = self._link
            if link is not None:
                # The I/O thread updates these counters outside the lock: a read may be one request behind.
                for key, value in link.stats.as_dict().items():
                    stats[key] = stats.get(key, 0) + value
                crc += link.parser.stats.rejected
            return Snapshot(
                self._state,
                self._hello,
                self._status,
                self._status_time,
                link.last_reply_time if link is not None else None,
                self._enabled_wanted,
                stats,
                crc,
                ConnectionCounters(
                    **{**self.counters.__dict__, "failures_by_reason": dict(self.counters.failures_by_reason)}
                ),
                self.last_error,
                self.last_failure,
                self._boot_id,
                self._positions_known,
                self._positions_problem,
            )

    # -- internals ------------------------------------------------------------------------------
    def _connected_link(self) -> DeviceLink | None:
        with self._lock:
            return self._link if self._state == ConnectionState.CONNECTED else None

    def _closed(self) -> bool:
        with self._lock:
            return self._state == ConnectionState.CLOSED

    def _handshake(self) -> tuple[DeviceLink, HelloReply]:
        """Open the port, say HELLO until answered, check and configure the device: on a link of its own.

        No lock is held meanwhile (the link is not installed yet); it gives up early once close() was called.
        """
        port = self._open_port(self.settings.port, self.settings.baud_rate)
        link = DeviceLink(port, reply_timeout=self.settings.reply_timeout, max_retries=0, clock=self._clock)
        try:
            hello = self._say_hello(link)
            problems = []
            if hello.motor_count != self.mapping.motor_count:
                problems.append(
                    f"firmware drives {hello.motor_count} motors, mapping expects {self.mapping.motor_count}"
                )
            if hello.microsteps_per_rev != self.mapping.microsteps_per_rev:
                problems.append(
                    f"firmware reports {hello.microsteps_per_rev} microsteps/rev, microsteps_per_rev is "
                    f"{self.mapping.microsteps_per_rev} (check the DM542 DIP switches)"
                )
            if hello.protocol_version != PROTOCOL_VERSION:
                problems.append(
                    f"firmware answered with protocol version {hello.protocol_version}, the driver speaks "
                    f"{PROTOCOL_VERSION} (flash the firmware built from the same source)"
                )
            speed = self.mapping.speed_limit_steps()
            if speed > hello.max_step_rate:
                problems.append(
                    f"max_speed needs {speed} steps/s, firmware allows at most {hello.max_step_rate}"
                )
            if problems:
                raise DeviceConnectionError("; ".join(problems))
            link.max_retries = self.settings.max_retries
            try:
                self._configure_device(link, hello, rebooted=False)
            except LinkError as error:
                raise DeviceConnectionError(
                    f"configuring the device after handshake failed: {error}"
                ) from error
        except BaseException:
            self._retire(link)
            raise
        return link, hello

    def _say_hello(self, link: DeviceLink) -> HelloReply:
        deadline = self._clock() + self.settings.handshake_timeout
        last_problem = "no reply"
        # Opening the port resets a Mega (DTR); its bootloader ignores us for ~1.5 s, so keep saying HELLO.
        while self._clock() < deadline:
            if self._closed():
                raise DeviceConnectionError("connection closed during the handshake")
            try:
                return link.hello()
            except LinkClosedError as error:
                raise DeviceConnectionError(
                    f"serial port {self.settings.port!r} failed during handshake: {error}"
                ) from error
            except NakError as error:
                raise DeviceConnectionError(f"firmware refused the handshake: {error}") from error
            except BodyError as error:
                raise DeviceConnectionError(
                    f"firmware's handshake reply does not match protocol {PROTOCOL_VERSION}: {error} (flash the "
                    "firmware built from the same source)"
                ) from error
            except LinkError as error:
                last_problem = str(error)
        raise DeviceConnectionError(
            f"no handshake from {self.settings.port!r} within {self.settings.handshake_timeout:.1f} s "
            f"({last_problem}); is the firmware running and the baud rate {self.settings.baud_rate}?"
        )

    def _install(self, link: DeviceLink, hello: HelloReply) -> None:
        with self._io_lock, self._lock:
            if self._state == ConnectionState.CLOSED:
                self._retire(link)
                raise DeviceConnectionError("connection closed during the handshake")
            self._link = link
            self._hello = hello
            self._state = ConnectionState.CONNECTED
            self.counters.connects += 1
            self.last_error = ""
        self._work.set()  # targets may be waiting; and supervision catches up with the enable wish
        self._log(f"connected to firmware {hello.firmware_version_text} on {self.settings.port}")

    def _configure_device(self, link: DeviceLink, hello: HelloReply, rebooted: bool) -> None:
        """After a HELLO: whose step counts to trust (module docstring), the limits, the enable state.

        ``rebooted``: the device said so (NOT_READY, an uptime that went back) whatever its boot id; else the
        boot id and the uptime decide.
        """
        status = link.status()
        with self._lock:
            known_boot, known_uptime = self._boot_id, self._last_uptime
            self._boot_id, self._last_uptime, self._hello = hello.boot_id, status.uptime_ms, hello
        same_boot = (
            not rebooted
            and known_boot == hello.boot_id
            and (known_uptime is None or status.uptime_ms >= known_uptime)
        )
        if known_boot is None:
            self._log(
                f"device boot {hello.boot_id_text} (uptime {status.uptime_ms} ms): its step counts adopted"
            )
        elif same_boot:
            with self._lock:
                self.counters.same_boot_reconnects += 1
            if self.settings.restore_positions_after_reset:
                self._log(f"same device boot {hello.boot_id_text}: its step counts carried on")
            else:
                self._lose_positions(
                    f"reconnected to device boot {hello.boot_id_text}: positions treated as unknown "
                    "(restore_positions_after_reset is false), re-zero needed (/wrist_driver/zero)"
                )
        else:
            with self._lock:
                self.counters.device_resets += 1
            self._lose_positions(
                f"device rebooted or replaced (boot id {known_boot:#010x} -> {hello.boot_id_text}, uptime "
                f"{status.uptime_ms} ms, was {known_uptime} ms): positions unknown, re-zero needed "
                "(/wrist_driver/zero); the old step counts are not restored onto another boot"
            )
        n = self.mapping.motor_count
        link.set_limits([self.mapping.speed_limit_steps()] * n, [self.mapping.acceleration_limit_steps()] * n)
        with self._lock:
            self._device_trips = status.watchdog_trips
            enable = self._enabled_wanted and self._positions_known
        if enable:
            link.set_enable(True)
            with self._lock:
                self.counters.re_enables += 1
        self._refresh_status(link)

    def _lose_positions(self, problem: str) -> None:
        """The device's step counts no longer describe the shafts: hold the motors off until zeroed."""
        with self._lock:
            self._positions_known, self._positions_problem = False, problem
        self._warn(problem)

    def _reconnect(self) -> None:
        try:
            link, hello = self._handshake()
            self._install(link, hello)
        except DeviceConnectionError as error:
            with self._lock:
                if self._state != ConnectionState.CLOSED:
                    self.last_error = str(error)
                self._next_attempt = self._clock() + self.settings.reconnect_period

    def _send_targets(self, link: DeviceLink, motion: tuple[list[int], list[int]]) -> None:
        try:
            link.set_motion_fine(*motion)
            with self._lock:
                self._last_tx = self._clock()
                self.counters.targets_sent += 1
        except NakError as error:
            self._count_failure(error)
            if is_not_ready(error):
                self._handle_reboot(link)
            elif error.reason == NakReason.DISABLED:
                self._refresh_status(link)
                self._supervise(link)
        except LinkError as error:
            self._count_failure(error)
            raise

    def _count_failure(self, error: LinkError) -> None:
        if isinstance(error, NakError):
            try:
                key = f"nak_{NakReason(error.reason).name.lower()}"
            except ValueError:
                key = f"nak_{error.reason}"
        else:
            key = type(error).__name__
        with self._lock:
            self.counters.targets_failed += 1
            self.counters.failures_by_reason[key] = self.counters.failures_by_reason.get(key, 0) + 1
            self.last_failure = f"targets not applied: {error}"

    def _drop_status_request(self) -> None:
        """Forget a requested poll that will not be served (called with ``_lock`` held)."""
        if self._status_request is not None:
            self._status_request = None
            self.counters.status_polls_dropped += 1

    def _refresh_status(self, link: DeviceLink) -> Status | None:
        """One STATUS exchange; the reply (also kept for :meth:`snapshot`), or None when it showed a reboot
        (handled here: the device's counts then describe no shaft)."""
        try:
            status = link.status()
        except NakError as error:
            if is_not_ready(error):
                self._handle_reboot(link)
                return None
            raise
        now = self._clock()
        with self._lock:
            rebooted = self._last_uptime is not None and status.uptime_ms < self._last_uptime
            if not rebooted:  # else the old uptime stays, for the reboot's handling to compare with
                self._last_uptime = status.uptime_ms
                self._status = status
                self._status_time = now
                self._last_tx = now
        if rebooted:
            self._handle_reboot(link)
            return None
        return status

    def _supervise(self, link: DeviceLink) -> None:
        """React to what STATUS says: count watchdog trips, bring the motors to the enable state wanted."""
        with self._lock:
            status = self._status
            if status is None:
                return
            tripped = self._device_trips is not None and status.watchdog_trips != self._device_trips
            if tripped:
                self.counters.watchdog_trips += (status.watchdog_trips - self._device_trips) & 0xFFFF
            self._device_trips = status.watchdog_trips
            wanted = self._enabled_wanted and self._positions_known
        if tripped:
            self._log(
                f"firmware watchdog tripped (device count {status.watchdog_trips}): motors were disabled"
            )
        if wanted != status.enabled:
            link.set_enable(wanted)
            if wanted:
                with self._lock:
                    self.counters.re_enables += 1
            self._refresh_status(link)

    def _handle_reboot(self, link: DeviceLink) -> None:
        hello = link.hello()
        self._configure_device(link, hello, rebooted=True)

    def _on_link_error(self, error: LinkError) -> None:
        if isinstance(error, (LinkClosedError, LinkTimeoutError)):
            message = f"link lost: {error}"
            with self._lock:
                self.last_error = message
                if self._state == ConnectionState.CONNECTED:
                    self._state = ConnectionState.DISCONNECTED
                    self.counters.disconnects += 1
                self._next_attempt = self._clock() + self.settings.reconnect_period
            self._drop_link()
            self._log(message)
        else:
            with self._lock:
                self.last_error = str(error)

    def _drop_link(self) -> None:
        """Uninstall and close the link; called with the I/O lock held (or before any link is installed)."""
        with self._lock:
            link, self._link = self._link, None
        if link is not None:
            self._retire(link)

    def _retire(self, link: DeviceLink) -> None:
        """Keep a closed link's counters in the totals, and close it."""
        with self._lock:
            for key, value in link.stats.as_dict().items():
                self._retired_stats[key] = self._retired_stats.get(key, 0) + value
            self._retired_crc_errors += link.parser.stats.rejected
        link.close()
