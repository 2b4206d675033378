"""The pty emulator and the host link/connection together, including the injected faults."""

import time

import pytest
import serial

from wrist_driver.connection import (
    ConnectionSettings,
    ConnectionState,
    DeviceConnection,
    DeviceConnectionError,
)
from wrist_driver.device_model import DeviceConfig, next_boot_id
from wrist_driver.emulator import DeviceEmulator, Faults
from wrist_driver.framing import FrameParser, encode_frame
from wrist_driver.link import DeviceLink, NakError
from wrist_driver.mapping import MotorMapping
from wrist_driver.messages import (
    MsgType,
    NakReason,
    StatusFlag,
    encode_enable,
    encode_hello,
    encode_motion,
    encode_targets,
)
from wrist_driver.stepper import MOTION_LEAD_MS


def wait_until(predicate, timeout, what, action=None):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if action is not None:
            action()
        if predicate():
            return
        time.sleep(0.002)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


@pytest.fixture
def emulator():
    with DeviceEmulator(seed=1) as device:
        yield device


@pytest.fixture
def link(emulator):
    port = serial.Serial(emulator.port, 115200, timeout=0.005)
    device_link = DeviceLink(port, reply_timeout=0.05, max_retries=5)
    yield device_link
    device_link.close()


@pytest.fixture
def connection(emulator):
    conn = DeviceConnection(ConnectionSettings(port=emulator.port, reconnect_period=0.05), MotorMapping())
    conn.connect()
    yield conn
    conn.close()


def test_handshake_reports_the_firmware_constants(link):
    hello = link.hello()
    assert (hello.protocol_version, hello.motor_count) == (4, 4)
    assert hello.microsteps_per_rev == DeviceConfig().microsteps_per_rev  # config.h's, 3200
    assert hello.motion_lead_ms == 50


def test_boot_ids_come_from_the_seed_and_count_on_at_every_reset():
    with DeviceEmulator(seed=1) as first, DeviceEmulator(seed=1) as again, DeviceEmulator(seed=2) as other:
        assert (
            first.boot_id == again.boot_id != other.boot_id
        )  # deterministic per seed: another seed, another board
        boot = first.boot_id
        first.reset()
        assert first.boot_id == next_boot_id(boot)
    with DeviceEmulator(boot_id=7) as fixed:
        port = serial.Serial(fixed.port, 115200, timeout=0.005)
        device_link = DeviceLink(port)
        assert device_link.hello().boot_id == 7
        fixed.reset()
        assert device_link.hello().boot_id == 8
        device_link.close()
    with pytest.raises(ValueError, match=r"boot_id must be within 1\.\.0xFFFFFFFE"):
        DeviceEmulator(boot_id=0)


def test_zeroing_redefines_the_counters_and_never_moves_the_shafts(emulator, link):
    """A SET_POSITION (zeroing, or a restore after a reboot) turns no shaft: the plant must not move."""
    link.hello()
    link.set_enable(True)
    link.set_targets([30, -20, 0, 5])
    wait_until(
        lambda: emulator.positions.tolist() == [30, -20, 0, 5] and not emulator.moving,
        5.0,
        "moved",
        link.heartbeat,  # within the device watchdog
    )
    shafts = emulator.shaft_steps.tolist()
    link.set_position(0b1111, [0, 0, 0, 0])  # zero here
    assert emulator.positions.tolist() == [0, 0, 0, 0]
    assert emulator.shaft_steps.tolist() == shafts
    link.set_position(0b0001, [-5000, 0, 0, 0])  # a stale "restore" onto motor 1 alone
    assert emulator.shaft_steps.tolist() == shafts
    emulator.reset()  # the counters restart at zero, the shafts stay
    assert emulator.positions.tolist() == [0, 0, 0, 0]
    assert emulator.shaft_steps.tolist() == shafts
    link.hello()
    link.set_enable(True)
    link.set_targets([10, 0, 0, 0])  # motion after the zeroing moves the shafts by as much
    wait_until(
        lambda: not emulator.moving and emulator.positions[0] == 10, 5.0, "moved again", link.heartbeat
    )
    assert emulator.shaft_steps.tolist() == [shafts[0] + 10, *shafts[1:]]


def test_targets_reach_the_emulated_steppers(emulator, link):
    link.hello()
    link.set_enable(True)
    link.set_targets([40, -30, 20, -10])
    wait_until(lambda: emulator.positions.tolist() == [40, -30, 20, -10], 5.0, "steppers at their targets")


def test_requests_survive_dropped_corrupted_and_garbage_replies(emulator, link):
    link.hello()
    emulator.faults = Faults(drop_probability=0.2, corrupt_probability=0.2, garbage_probability=0.3)
    for _ in range(30):
        link.heartbeat()
    assert link.stats.retries > 0
    assert link.parser.stats.rejected > 0


def test_late_replies_are_discarded_as_stale_not_mistaken_for_later_ones(emulator, link):
    link.hello()
    emulator.faults = Faults(late_probability=1.0, late_delay_s=0.2)
    link.status()  # answered by the first late reply; each retry sent meanwhile earns one more answer
    emulator.faults = Faults()
    assert link.stats.retries > 0
    wait_until(
        lambda: link.stats.stale_replies == link.stats.retries,
        5.0,
        "every duplicate answer skipped",
        link.status,
    )
    assert link.stats.unexpected_replies == 0


def test_a_reset_device_refuses_until_the_next_handshake(emulator, link):
    link.hello()
    emulator.reset()
    with pytest.raises(NakError, match="NOT_READY"):
        link.heartbeat()


def test_unplug_marks_the_connection_lost_and_replug_restores_it(emulator, connection):
    emulator.unplug()
    wait_until(
        lambda: connection.snapshot().state == ConnectionState.DISCONNECTED,
        5.0,
        "disconnect",
        connection.service,
    )
    emulator.replug()
    wait_until(
        lambda: connection.snapshot().state == ConnectionState.CONNECTED, 5.0, "reconnect", connection.service
    )
    assert connection.snapshot().counters.disconnects == 1


def test_a_reboot_mid_run_is_noticed_and_the_old_counts_are_never_restored(emulator, connection):
    connection.set_enabled(True)
    connection.submit_targets([120, 0, 0, -80])
    wait_until(
        lambda: (
            (status := connection.snapshot().status) is not None
            and list(status.positions) == [120, 0, 0, -80]
            and not status.flags & StatusFlag.MOVING
            and not emulator.moving
        ),
        5.0,
        "motion",
        connection.service,
    )
    shafts = emulator.shaft_steps.tolist()
    emulator.reset()
    wait_until(
        lambda: connection.snapshot().counters.device_resets == 1, 5.0, "reboot noticed", connection.service
    )
    for _ in range(5):
        connection.service()
    assert emulator.positions.tolist() == [0, 0, 0, 0]  # the new boot's own counters, not the old counts
    assert emulator.shaft_steps.tolist() == shafts
    assert not emulator.enabled and not connection.snapshot().positions_known
    connection.zero([120, 0, 0, -80])  # the operator knows better (or re-tensioned): zero where it is
    assert emulator.enabled  # wanted on all along: enabled once the positions are defined again


def test_a_watchdog_trip_is_counted_and_the_motors_re_enabled(emulator, connection):
    connection.set_enabled(True)
    wait_until(lambda: emulator.watchdog_tripped, 5.0, "watchdog trip while the host is silent")
    wait_until(
        lambda: connection.snapshot().counters.watchdog_trips == 1 and emulator.enabled,
        5.0,
        "trip counted and motors re-enabled",
        connection.service,
    )


def test_manual_mode_moves_only_when_stepped():
    with DeviceEmulator(autostep=False) as emulator:
        port = serial.Serial(emulator.port, 115200, timeout=0.005)
        device_link = DeviceLink(port)
        device_link.hello()
        device_link.set_enable(True)
        device_link.set_targets([10, 10, 10, 10])
        assert emulator.positions.tolist() == [0, 0, 0, 0]
        emulator.step(1.0)
        device_link.close()
        assert emulator.positions.tolist() == [10, 10, 10, 10]


def test_a_stepped_device_counts_new_targets_and_applies_them_after_its_latency():
    """The simulated rig's view: targets reached the device (counted once, retries not), in force later."""
    sim_time = [0.0]
    with DeviceEmulator(autostep=False, clock=lambda: sim_time[0]) as emulator:
        emulator.target_delay = 0.005
        frames = []
        emulator.on_frames = lambda: frames.append(emulator.targets_received)
        port = serial.Serial(emulator.port, 115200, timeout=0.005)
        device_link = DeviceLink(port)
        device_link.hello()
        device_link.set_enable(True)
        device_link.set_targets([400, 400, 400, 400])
        assert emulator.targets_received == 1
        # on_frames runs on the emulator's thread after the frames were handled, so after the ACK went out
        wait_until(lambda: frames and frames[-1] == 1, 2.0, "on_frames after the SET_TARGETS")
        assert emulator.targets.tolist() == [0, 0, 0, 0]  # received, not yet in force
        emulator.step(0.004)
        assert emulator.targets.tolist() == [0, 0, 0, 0]
        emulator.step(0.002)
        assert emulator.targets.tolist() == [400, 400, 400, 400]  # in force 5 ms after it arrived
        device_link.close()


def test_the_watchdog_of_a_stepped_device_runs_on_its_clock_not_the_wall():
    sim_time = [0.0]
    with DeviceEmulator(autostep=False, clock=lambda: sim_time[0]) as emulator:
        port = serial.Serial(emulator.port, 115200, timeout=0.005)
        device_link = DeviceLink(port)
        device_link.hello()
        device_link.set_enable(True)
        time.sleep(0.4)  # twice the 200 ms watchdog of wall time, none of sim time: still enabled
        emulator.step(0.0)
        assert emulator.enabled and emulator.watchdog_trips == 0
        assert emulator.last_frame_ms == 0
        sim_time[0] = 0.25
        emulator.step(0.25)  # 250 ms of sim time without a frame: the watchdog trips
        assert not emulator.enabled and emulator.watchdog_trips == 1
        device_link.close()


def test_handshake_keeps_trying_through_the_boot_after_a_reset_on_open():
    with DeviceEmulator(boot_delay=0.4) as emulator:
        connection = DeviceConnection(
            ConnectionSettings(port=emulator.port, handshake_timeout=3.0), MotorMapping()
        )
        try:
            connection.connect()
            assert connection.snapshot().link_stats["requests"] >= 2  # the HELLOs lost in the bootloader
        finally:
            connection.close()


def test_a_microstep_mismatch_fails_the_connection_naming_both_values(emulator):
    firmware = DeviceConfig().microsteps_per_rev
    mapping = MotorMapping(microsteps_per_rev=firmware // 2)  # DIP switches at half: 8 microsteps, not 16
    connection = DeviceConnection(ConnectionSettings(port=emulator.port), mapping)
    with pytest.raises(DeviceConnectionError, match=rf"{firmware} microsteps/rev.*{firmware // 2}"):
        connection.connect()


def test_a_command_replaced_before_it_was_sent_is_counted_as_superseded(emulator, connection):
    connection.set_enabled(True)
    connection.submit_targets([10, 0, 0, 0])
    connection.submit_targets([20, 0, 0, 0])
    wait_until(
        lambda: emulator.targets.tolist() == [20, 0, 0, 0], 5.0, "the newer targets", connection.service
    )
    counters = connection.snapshot().counters
    assert (counters.targets_superseded, counters.targets_sent) == (1, 1)


def exchange(port, parser, wire, timeout=2.0):
    """Write one request's wire bytes and return the reply frame (raw: retransmissions are ours to make)."""
    port.write(wire)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        frames = parser.feed(port.read(64))
        if frames:
            return frames[0]
    raise AssertionError(f"no reply to {wire.hex()} within {timeout} s")


def test_a_motion_counts_as_a_target_received_once_not_for_its_retransmission_or_a_refusal():
    sim_time = [0.0]
    with DeviceEmulator(autostep=False, clock=lambda: sim_time[0]) as emulator:
        port = serial.Serial(emulator.port, 115200, timeout=0.005)
        parser = FrameParser()
        try:
            exchange(port, parser, encode_frame(MsgType.HELLO, 1, encode_hello()))
            refused = exchange(
                port, parser, encode_frame(MsgType.SET_MOTION, 2, encode_motion([5] * 4, [0] * 4))
            )
            assert refused.body == bytes((NakReason.DISABLED,))
            assert emulator.targets_received == 0
            exchange(port, parser, encode_frame(MsgType.SET_ENABLE, 3, encode_enable(True)))
            wire = encode_frame(
                MsgType.SET_MOTION, 4, encode_motion([10, -10, 0, 0], [100_000, -100_000, 0, 0])
            )
            assert exchange(port, parser, wire).msg_type == MsgType.ACK
            assert exchange(port, parser, wire).msg_type == MsgType.ACK  # answered from the cache
            assert emulator.targets_received == 1
            assert emulator.feedforward.tolist() == [100_000, -100_000, 0, 0]
            wire = encode_frame(MsgType.SET_TARGETS, 5, encode_targets([1, 1, 1, 1]))
            assert exchange(port, parser, wire).msg_type == MsgType.ACK
            assert emulator.targets_received == 2
            assert emulator.feedforward.tolist() == [0, 0, 0, 0]
        finally:
            port.close()


def test_a_delayed_motion_takes_effect_after_the_latency_and_its_lead_starts_then():
    sim_time = [0.0]
    with DeviceEmulator(autostep=False, clock=lambda: sim_time[0]) as emulator:
        emulator.target_delay = 0.005
        device_link = DeviceLink(serial.Serial(emulator.port, 115200, timeout=0.005))
        try:
            device_link.hello()
            device_link.set_enable(True)
            device_link.set_motion([100, 0, 0, 0], [1_000_000, 0, 0, 0])  # 1 step per ms
            assert emulator.targets_received == 1
            emulator.step(0.004)
            assert (emulator.targets.tolist(), emulator.feedforward.tolist()) == ([0] * 4, [0] * 4)
            emulator.step(0.001)  # in force from the 5th ms: the target then moves at once
            assert emulator.targets[0] == 101 and emulator.feedforward[0] == 1_000_000
            emulator.step(0.1)
            assert emulator.targets[0] == 100 + MOTION_LEAD_MS  # 50 ms of advance from when it took effect
            assert emulator.feedforward[0] == 0
        finally:
            device_link.close()


def test_submitted_motions_reach_the_device_with_their_velocities(emulator, connection):
    connection.set_enabled(True)
    connection.submit_motion([30, 0, 0, -30], [200_000, 0, 0, -200_000])
    wait_until(lambda: emulator.targets_received == 1, 5.0, "the motion at the device", connection.service)
    assert connection.snapshot().counters.targets_sent == 1
    # Moving: held 50 ms x 200 steps/s = 10 steps beyond the command once the lead ran out.
    wait_until(
        lambda: emulator.positions.tolist() == [40, 0, 0, -40] and not emulator.moving,
        5.0,
        "the motors holding after the lead",
        connection.service,
    )


def test_a_firmware_of_another_protocol_version_is_refused_clearly():
    with DeviceEmulator(config=DeviceConfig(protocol_version=3)) as old:
        connection = DeviceConnection(ConnectionSettings(port=old.port), MotorMapping())
        with pytest.raises(DeviceConnectionError, match=r"VERSION.*protocol version 4.*flash the firmware"):
            connection.connect()
        connection.close()
