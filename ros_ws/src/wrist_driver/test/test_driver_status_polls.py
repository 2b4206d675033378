"""STATUS polls paced by the node (status_clock "node", wrist_driver.connection) against the emulator on a
pty, and the emulator's answer to a poll at one instant whatever command came with it.

The simulated rig's view: the emulator is stepped (autostep False) on a sim clock the test holds, the node's
requests are made by the test (the node makes them on its node-clock timer), and service() is called by hand
where the order of the exchanges matters.
"""

from __future__ import annotations

import time

import pytest
import serial

from wrist_driver.connection import ConnectionSettings, ConnectionState, DeviceConnection
from wrist_driver.diagnostics import CommandCounters, driver_report
from wrist_driver.emulator import DeviceEmulator
from wrist_driver.framing import FrameParser, encode_frame
from wrist_driver.mapping import MotorMapping
from wrist_driver.messages import MsgType, Status, encode_enable, encode_hello, encode_motion


def wait_until(predicate, timeout, what, action=None):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if action is not None:
            action()
        if predicate():
            return
        time.sleep(0.002)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


class SteppedRig:
    """An emulator stepped on a sim clock, as wrist_sim runs it, and a connection in node mode to it."""

    def __init__(self, heartbeat_period: float = 0.05, command_latency: float = 0.005) -> None:
        self.time = 0.0
        self.emulator = DeviceEmulator(autostep=False, clock=lambda: self.time, seed=3).start()
        self.emulator.target_delay = command_latency
        self.replies: list[tuple[int, Status]] = []
        self.connection = DeviceConnection(
            ConnectionSettings(
                port=self.emulator.port, status_clock="node", heartbeat_period=heartbeat_period
            ),
            MotorMapping(),
            on_status=lambda tag, status: self.replies.append((tag, status)),
        )
        self.connection.connect()
        self.connection.set_enabled(True)

    def step(self, seconds: float) -> None:
        self.time += seconds
        self.emulator.step(seconds)

    def close(self) -> None:
        self.connection.close()
        self.emulator.stop()


@pytest.fixture
def rig():
    stepped = SteppedRig()
    yield stepped
    stepped.close()


def test_a_requested_poll_is_answered_once_with_its_tag_and_the_device_state_of_that_instant(rig):
    rig.connection.submit_motion([200, -100, 0, 50], [0, 0, 0, 0])
    wait_until(
        lambda: rig.emulator.targets_received == 1, 5.0, "the motion at the device", rig.connection.service
    )
    for k in range(1, 6):
        rig.step(0.01)  # the motors move between polls
        polls = rig.emulator.status_replies
        assert rig.connection.request_status(k * 10_000_000)
        wait_until(lambda k=k: len(rig.replies) == k, 5.0, f"the reply to poll {k}", rig.connection.service)
        tag, status = rig.replies[-1]
        assert tag == k * 10_000_000
        assert list(status.positions) == rig.emulator.positions.tolist()
        assert list(status.velocities) == rig.emulator.velocities.tolist()
        assert rig.emulator.status_replies == polls + 1 and rig.emulator.last_status_time == rig.time
    assert rig.replies[0][1].positions != rig.replies[-1][1].positions  # they did move
    counters = rig.connection.snapshot().counters
    assert (counters.status_polls_requested, counters.status_polls_answered) == (5, 5)
    assert (counters.status_polls_superseded, counters.status_polls_dropped) == (0, 0)


def test_a_requested_poll_goes_out_before_a_pending_command(rig):
    rig.connection.submit_motion([30, 0, 0, 0], [0, 0, 0, 0])
    rig.connection.request_status(7)
    polls, commands = rig.emulator.status_replies, rig.emulator.targets_received
    rig.connection.service()  # one exchange: the poll, its stamp as close as it can be to its reply
    assert (rig.emulator.status_replies, rig.emulator.targets_received) == (polls + 1, commands)
    assert [tag for tag, _ in rig.replies] == [7]
    rig.connection.service()
    assert rig.emulator.targets_received == commands + 1


def test_a_request_not_yet_served_is_replaced_by_the_newer_one_and_counted(rig):
    rig.connection.request_status(10)
    rig.connection.request_status(20)
    rig.connection.service()
    assert [tag for tag, _ in rig.replies] == [20]
    counters = rig.connection.snapshot().counters
    assert (counters.status_polls_requested, counters.status_polls_superseded) == (2, 1)
    assert counters.status_polls_answered == 1


def test_a_request_while_disconnected_is_dropped_and_never_answered_after_the_reconnect(rig):
    assert rig.connection.request_status(1)
    rig.emulator.unplug()  # before it was served
    wait_until(
        lambda: rig.connection.snapshot().state == ConnectionState.DISCONNECTED,
        5.0,
        "the link lost",
        rig.connection.service,
    )
    assert not rig.connection.request_status(2)
    rig.emulator.replug(reset=False)
    wait_until(
        lambda: rig.connection.snapshot().state == ConnectionState.CONNECTED,
        5.0,
        "reconnected",
        rig.connection.service,
    )
    for _ in range(5):
        rig.connection.service()
    assert rig.replies == []  # neither the lost poll nor the refused one is answered with a later state
    counters = rig.connection.snapshot().counters
    assert counters.status_polls_dropped == counters.status_polls_requested - counters.status_polls_answered
    assert counters.status_polls_dropped >= 2


def test_without_requests_it_polls_by_itself_only_after_a_heartbeat_period_and_publishes_none():
    rig = SteppedRig(heartbeat_period=1.0)
    try:
        polls = rig.emulator.status_replies
        last = rig.connection.snapshot().status_time  # the enable's poll, on the link's (monotonic) clock
        assert rig.connection.service() > 0.5  # idle until a heartbeat period after it, not status_period
        while time.monotonic() - last < 0.5:  # served busily for half of it
            rig.connection.service()
            time.sleep(0.002)
        assert rig.emulator.status_replies == polls  # no wall-clock poll every status_period (0.02 s)
        wait_until(
            lambda: rig.emulator.status_replies > polls, 5.0, "a keep-alive poll", rig.connection.service
        )
        assert rig.replies == []
        assert rig.connection.snapshot().counters.status_polls_requested == 0
    finally:
        rig.close()


def test_status_clock_must_be_node_or_wall():
    with pytest.raises(ValueError, match=r"status_clock must be one of \['node', 'wall'\], got 'sim'"):
        ConnectionSettings(status_clock="sim")
    assert ConnectionSettings().own_poll_period == ConnectionSettings().status_period  # wall: as before
    assert ConnectionSettings(status_clock="node").own_poll_period == ConnectionSettings().heartbeat_period


def test_the_poll_counters_are_on_the_diagnostics(rig):
    rig.connection.request_status(5)
    rig.connection.service()
    values = dict(
        driver_report("active", rig.connection.snapshot(), CommandCounters(), time.monotonic(), 1.0).values
    )
    assert values["status_polls_requested"] == "1" and values["status_polls_answered"] == "1"
    assert values["status_polls_superseded"] == "0" and values["status_polls_dropped"] == "0"


def exchange(port, parser, wire, timeout=2.0):
    port.write(wire)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        frames = parser.feed(port.read(64))
        if frames:
            return frames[0]
    raise AssertionError(f"no reply to {wire.hex()} within {timeout} s")


@pytest.mark.parametrize("command_latency", [0.005, 0.0])
def test_a_status_at_one_instant_is_the_same_before_or_after_that_instant_s_command(command_latency):
    """The rig holds the device at t_k while the driver's poll and the controller's command of that tick
    reach it in either order: a command sets targets and their velocity (in force command_latency later;
    with none, at once, but a target moves no motor before the next millisecond's plan), and STATUS reports
    positions and speeds, so the answer does not depend on the order."""
    answers = {}
    for order in ("status first", "command first"):
        sim_time = [0.0]
        with DeviceEmulator(autostep=False, clock=lambda t=sim_time: t[0], seed=5) as emulator:
            emulator.target_delay = command_latency
            port = serial.Serial(emulator.port, 115200, timeout=0.005)
            parser = FrameParser()
            try:
                exchange(port, parser, encode_frame(MsgType.HELLO, 1, encode_hello()))
                exchange(port, parser, encode_frame(MsgType.SET_ENABLE, 2, encode_enable(True)))
                seq = 3
                statuses = []
                for k in range(40):  # 0.4 s of 10 ms ticks: a motion that speeds up, then reverses
                    target = 8 * k * k if k < 25 else 8 * 24 * 24 - 300 * (k - 24)
                    command = encode_frame(
                        MsgType.SET_MOTION, seq, encode_motion([target, -target, 0, 0], [0, 0, 0, 0])
                    )
                    poll = encode_frame(MsgType.GET_STATUS, seq + 1, b"")
                    first, second = (poll, command) if order == "status first" else (command, poll)
                    replies = [exchange(port, parser, first), exchange(port, parser, second)]
                    seq += 2
                    (status,) = [r for r in replies if r.msg_type == MsgType.STATUS]
                    statuses.append(Status.decode(status.body))
                    sim_time[0] += 0.01
                    emulator.step(0.01)
                answers[order] = [(s.positions, s.velocities, s.flags) for s in statuses]
            finally:
                port.close()
    assert answers["status first"] == answers["command first"]
    assert len({positions for positions, _, _ in answers["status first"]}) > 30  # they moved all along


def test_a_retransmitted_poll_is_answered_from_the_cache_and_not_counted_again():
    with DeviceEmulator(autostep=False, clock=lambda: 0.0) as emulator:
        port = serial.Serial(emulator.port, 115200, timeout=0.005)
        parser = FrameParser()
        try:
            exchange(port, parser, encode_frame(MsgType.HELLO, 1, encode_hello()))
            wire = encode_frame(MsgType.GET_STATUS, 2, b"")
            assert exchange(port, parser, wire).msg_type == MsgType.STATUS
            assert exchange(port, parser, wire).msg_type == MsgType.STATUS  # the same seq: a retry
            assert emulator.status_replies == 1 and emulator.last_status_time == 0.0
        finally:
            port.close()


def test_a_link_in_node_mode_still_supervises_the_device_through_its_own_polls():
    """A node clock that stands still (the sim paused) asks for no poll; the device stays supervised."""
    rig = SteppedRig(heartbeat_period=0.02)
    try:
        rig.time = 0.5
        rig.emulator.step(0.0)  # 500 ms of sim time without a frame: the firmware watchdog trips
        assert not rig.emulator.enabled
        wait_until(
            lambda: rig.emulator.enabled and rig.connection.snapshot().counters.watchdog_trips == 1,
            5.0,
            "the trip seen by a keep-alive poll and the motors enabled again",
            rig.connection.service,
        )
        assert rig.replies == []
    finally:
        rig.close()
