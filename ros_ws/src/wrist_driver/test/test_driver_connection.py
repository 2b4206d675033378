"""DeviceConnection across threads: the state readers never wait for serial I/O (wrist_driver.connection).

The I/O thread runs service() as in the node; the test thread plays the executor (diagnostics, commands,
lifecycle transitions) against the pty emulator made to hang (it reads but never answers) or vanish.
"""

import threading
import time

import pytest

from wrist_driver.connection import (
    ConnectionSettings,
    ConnectionState,
    DeviceConnection,
    DeviceConnectionError,
    open_serial,
)
from wrist_driver.emulator import DeviceEmulator, Faults
from wrist_driver.framing import FrameParser
from wrist_driver.mapping import MotorMapping
from wrist_driver.messages import MsgType

HANDSHAKE = 1.0  # s of HELLOs a reconnect spends on a hung device


def wait_until(predicate, timeout, what):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.002)


class IoThread:
    """The node's I/O loop around a connection."""

    def __init__(self, connection):
        self.connection = connection
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self.stop.is_set():
            self.connection.wait_for_work(min(self.connection.service(), 0.02))

    def join(self):
        self.stop.set()
        self.thread.join(timeout=5.0)
        assert not self.thread.is_alive()


@pytest.fixture
def emulator():
    with DeviceEmulator(seed=2) as device:
        yield device


@pytest.fixture
def connection(emulator):
    conn = DeviceConnection(
        ConnectionSettings(port=emulator.port, reconnect_period=0.02, handshake_timeout=HANDSHAKE),
        MotorMapping(),
    )
    conn.connect()
    io = IoThread(conn)
    yield conn
    conn.close()
    io.join()


def hang_and_wait_for_the_reconnect_handshake(emulator, connection):
    """Lose the link to a hung device and return once a reconnect is saying HELLO to it."""
    emulator.faults = Faults(ignore_requests=True)
    wait_until(lambda: connection.snapshot().state == ConnectionState.DISCONNECTED, 5.0, "the link lost")
    frames = emulator.frames_received
    wait_until(lambda: emulator.frames_received > frames + 2, 5.0, "HELLOs of a reconnect")


def test_snapshot_does_not_wait_for_a_reconnect_handshake(emulator, connection):
    connection.set_enabled(True)
    hang_and_wait_for_the_reconnect_handshake(emulator, connection)
    slowest = 0.0
    deadline = time.monotonic() + 1.5 * HANDSHAKE  # a whole handshake and the start of the next
    while time.monotonic() < deadline:
        start = time.monotonic()
        snapshot = connection.snapshot()
        slowest = max(slowest, time.monotonic() - start)
        assert snapshot.state == ConnectionState.DISCONNECTED
        time.sleep(0.005)
    assert slowest < 0.05, f"snapshot() blocked for {slowest:.3f} s"


def test_lifecycle_calls_during_a_reconnect_handshake_answer_at_once(emulator, connection):
    connection.set_enabled(True)
    hang_and_wait_for_the_reconnect_handshake(emulator, connection)
    start = time.monotonic()
    connection.submit_targets([5, 5, 5, 5])
    connection.set_enabled(False)
    with pytest.raises(DeviceConnectionError, match="disconnected"):
        connection.set_enabled(True)
    with pytest.raises(DeviceConnectionError, match="disconnected"):
        connection.zero([0, 0, 0, 0])
    assert time.monotonic() - start < 0.05
    assert not connection.snapshot().enabled_wanted  # the refused enable did not stay wanted


def test_close_during_a_reconnect_handshake_gives_up_at_once(emulator, connection):
    hang_and_wait_for_the_reconnect_handshake(emulator, connection)
    start = time.monotonic()
    connection.close()
    assert time.monotonic() - start < 0.1
    frames = emulator.frames_received
    time.sleep(0.2)  # the handshake under way stops saying HELLO within one reply_timeout
    assert emulator.frames_received <= frames + 1
    assert connection.snapshot().state == ConnectionState.CLOSED


def move_and_settle(emulator, connection, targets):
    connection.set_enabled(True)
    connection.submit_targets(targets)
    wait_until(
        lambda: (
            (status := connection.snapshot().status) is not None
            and list(status.positions) == targets
            and not emulator.moving
        ),
        5.0,
        f"the motors at {targets}",
    )


def test_unplugged_device_of_the_same_boot_comes_back_and_the_motors_with_it(emulator, connection):
    move_and_settle(emulator, connection, [40, -30, 0, 12])
    emulator.unplug()
    wait_until(lambda: connection.snapshot().state == ConnectionState.DISCONNECTED, 5.0, "the link lost")
    emulator.replug(reset=False)  # the USB link came back, the firmware kept running: the same boot
    wait_until(lambda: connection.snapshot().state == ConnectionState.CONNECTED, 5.0, "reconnected")
    wait_until(lambda: emulator.enabled, 5.0, "motors enabled again")
    snapshot = connection.snapshot()
    assert (snapshot.counters.disconnects, snapshot.counters.connects) == (1, 2)
    assert (snapshot.counters.same_boot_reconnects, snapshot.counters.device_resets) == (1, 0)
    assert snapshot.positions_known and snapshot.boot_id == emulator.boot_id
    assert emulator.positions.tolist() == [40, -30, 0, 12]  # its own counts, nothing written over them


def wait_for_status_polls(connection, count=5):
    """``count`` more STATUS polls by the I/O thread: the supervision has had its chances to act."""
    start = connection.snapshot().link_stats.get("requests", 0)
    wait_until(
        lambda: connection.snapshot().link_stats.get("requests", 0) >= start + count, 5.0, f"{count} polls"
    )


def test_a_rebooted_device_gets_no_old_counts_and_stays_off_until_zeroed(emulator, connection):
    move_and_settle(emulator, connection, [40, -30, 0, 12])
    shafts = emulator.shaft_steps.tolist()
    boot = emulator.boot_id
    emulator.unplug()
    wait_until(lambda: connection.snapshot().state == ConnectionState.DISCONNECTED, 5.0, "the link lost")
    emulator.replug(reset=True)  # the Mega rebooted: counters at 0, shafts where they were
    wait_until(lambda: connection.snapshot().state == ConnectionState.CONNECTED, 5.0, "reconnected")
    wait_for_status_polls(connection)
    snapshot = connection.snapshot()
    assert emulator.boot_id != boot and snapshot.boot_id == emulator.boot_id
    assert not snapshot.positions_known
    assert "rebooted or replaced" in snapshot.positions_problem and "re-zero" in snapshot.positions_problem
    assert snapshot.counters.device_resets == 1
    assert emulator.positions.tolist() == [0, 0, 0, 0]  # the old counts were not written onto the new boot
    assert not emulator.enabled  # wanted on, but held off: the positions are unknown
    with pytest.raises(DeviceConnectionError, match="positions unknown, re-zero needed"):
        connection.set_enabled(True)
    assert emulator.shaft_steps.tolist() == shafts
    connection.zero([5, 5, 5, 5])  # the operator re-zeroed (the shafts are where they are)
    assert connection.snapshot().positions_known
    assert emulator.positions.tolist() == [5, 5, 5, 5] and emulator.shaft_steps.tolist() == shafts
    connection.set_enabled(True)
    wait_until(lambda: emulator.enabled, 5.0, "motors enabled after the zeroing")


def test_another_board_on_the_same_path_gets_no_old_counts(emulator):
    connection = DeviceConnection(
        ConnectionSettings(port=emulator.port, reconnect_period=0.02, handshake_timeout=HANDSHAKE),
        MotorMapping(),
    )
    connection.connect()
    io = IoThread(connection)
    try:
        move_and_settle(emulator, connection, [25, 0, -25, 0])
        emulator.unplug()
        wait_until(lambda: connection.snapshot().state == ConnectionState.DISCONNECTED, 5.0, "the link lost")
        with DeviceEmulator(emulator.port, seed=99) as other:  # another board answers on the same path
            wait_until(lambda: connection.snapshot().state == ConnectionState.CONNECTED, 5.0, "reconnected")
            wait_for_status_polls(connection)
            snapshot = connection.snapshot()
            assert snapshot.boot_id == other.boot_id != emulator.boot_id
            assert not snapshot.positions_known and "replaced" in snapshot.positions_problem
            assert other.positions.tolist() == [0, 0, 0, 0] and not other.enabled
            assert other.handshaken
    finally:
        connection.close()
        io.join()


def test_a_reboot_between_two_connections_is_remembered(emulator):
    """cleanup then configure: a new connection, told of the boot the last one knew, is not fooled."""
    settings = ConnectionSettings(port=emulator.port, reconnect_period=0.02)
    first = DeviceConnection(settings, MotorMapping())
    first.connect()
    record = first.boot_record()
    first.close()
    assert record.boot_id == emulator.boot_id and record.positions_known
    emulator.reset()
    second = DeviceConnection(settings, MotorMapping(), previous_boot=record)
    second.connect()
    try:
        assert not second.snapshot().positions_known
        assert second.boot_record().boot_id == emulator.boot_id
        with pytest.raises(DeviceConnectionError, match="re-zero"):
            second.set_enabled(True)
    finally:
        second.close()
    third = DeviceConnection(settings, MotorMapping(), previous_boot=second.boot_record())
    third.connect()  # the same boot as the second saw: still unknown, it was never zeroed
    try:
        assert not third.snapshot().positions_known
    finally:
        third.close()


def test_with_restore_off_even_the_same_boot_needs_a_zero(emulator):
    settings = ConnectionSettings(
        port=emulator.port, reconnect_period=0.02, restore_positions_after_reset=False
    )
    connection = DeviceConnection(settings, MotorMapping())
    connection.connect()
    io = IoThread(connection)
    try:
        assert connection.snapshot().positions_known  # the first device is adopted
        emulator.unplug()
        wait_until(lambda: connection.snapshot().state == ConnectionState.DISCONNECTED, 5.0, "the link lost")
        emulator.replug(reset=False)
        wait_until(lambda: connection.snapshot().state == ConnectionState.CONNECTED, 5.0, "reconnected")
        assert not connection.snapshot().positions_known
        assert "restore_positions_after_reset is false" in connection.snapshot().positions_problem
    finally:
        connection.close()
        io.join()


class RacingPort:
    """A serial port that runs ``on_enable`` the first time the host writes SET_ENABLE(on) through it."""

    def __init__(self, port, on_enable):
        self._port = port
        self._parser = FrameParser()
        self._on_enable = on_enable

    def write(self, data):
        written = self._port.write(data)
        for frame in self._parser.feed(bytes(data)):
            if frame.msg_type == MsgType.SET_ENABLE and frame.body[:1] == b"\x01" and self._on_enable:
                self._on_enable, hook = None, self._on_enable
                hook()
        return written

    def read(self, size=1):
        return self._port.read(size)

    @property
    def in_waiting(self):
        return self._port.in_waiting

    def close(self):
        self._port.close()


def test_a_disable_racing_the_reconnect_is_applied_once_the_device_is_back(emulator):
    """The reconnect read 'enabled wanted' and enabled the device; the disable meanwhile must still win."""
    opened = []

    def open_port(path, baud):
        port = open_serial(path, baud)
        if opened:  # the reconnect's port: deactivate arrives while it enables the motors
            port = RacingPort(port, lambda: connection.set_enabled(False))
        opened.append(port)
        return port

    connection = DeviceConnection(
        ConnectionSettings(port=emulator.port, reconnect_period=0.02), MotorMapping(), open_port=open_port
    )
    connection.connect()
    io = IoThread(connection)
    try:
        connection.set_enabled(True)
        emulator.unplug()
        wait_until(lambda: connection.snapshot().state == ConnectionState.DISCONNECTED, 5.0, "the link lost")
        emulator.replug(reset=False)  # the same boot: the reconnect enables the motors again
        wait_until(lambda: connection.snapshot().state == ConnectionState.CONNECTED, 5.0, "reconnected")
        wait_until(lambda: not emulator.enabled and emulator.handshaken, 5.0, "the motors disabled again")
        assert len(opened) == 2 and isinstance(opened[1], RacingPort) and opened[1]._on_enable is None
        assert not connection.snapshot().enabled_wanted
    finally:
        connection.close()
        io.join()
