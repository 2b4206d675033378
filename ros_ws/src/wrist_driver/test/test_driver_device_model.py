"""The firmware's protocol rules (device_model) and the step generator, fixed and moving targets."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wrist_driver.device_model import FIRST_BOOT_ID, DeviceConfig, DeviceModel, next_boot_id
from wrist_driver.framing import Frame
from wrist_driver.messages import (
    HelloReply,
    MsgType,
    NakReason,
    Status,
    encode_enable,
    encode_hello,
    encode_limits,
    encode_motion,
    encode_motion_fine,
    encode_set_position,
    encode_targets,
)
from wrist_driver.stepper import MAX_MOTION_TARGET, MOTION_LEAD_MS, StepperChannel

MAX_STEP_RATE = DeviceConfig().max_step_rate  # steps/s (config.h)
TOO_FAST = MAX_STEP_RATE * 1000 + 1  # millisteps/s: just beyond it


def request(device, msg_type, seq, body=b"", now_ms=0):
    return device.handle(Frame(msg_type, seq, body), now_ms)


def ready_device():
    device = DeviceModel()
    request(device, MsgType.HELLO, 1, encode_hello())
    request(device, MsgType.SET_ENABLE, 2, encode_enable(True))
    return device


def test_commands_before_the_handshake_are_refused_not_ready():
    reply = request(DeviceModel(), MsgType.SET_ENABLE, 1, encode_enable(True))
    assert (reply.msg_type, reply.body) == (MsgType.NAK, bytes((NakReason.NOT_READY,)))


def test_targets_while_disabled_are_refused():
    device = DeviceModel()
    request(device, MsgType.HELLO, 1, encode_hello())
    reply = request(device, MsgType.SET_TARGETS, 2, encode_targets([1, 2, 3, 4]))
    assert reply.body == bytes((NakReason.DISABLED,))


def test_a_retried_request_is_answered_from_the_cache_without_running_twice():
    device = ready_device()
    request(device, MsgType.SET_POSITION, 3, encode_set_position(0b0001, [100, 0, 0, 0]))
    device.channels[0].position = 5  # had SET_POSITION run again, this would be overwritten
    device.channels[0].target = 5
    reply = request(device, MsgType.SET_POSITION, 3, encode_set_position(0b0001, [100, 0, 0, 0]))
    assert reply.msg_type == MsgType.ACK
    assert device.channels[0].position == 5


def test_limits_beyond_the_step_rate_are_refused_bad_value():
    reply = request(ready_device(), MsgType.SET_LIMITS, 3, encode_limits([20_000] * 4, [1000] * 4))
    assert reply.body == bytes((NakReason.BAD_VALUE,))


def test_a_wrong_body_length_is_refused():
    reply = request(ready_device(), MsgType.SET_TARGETS, 3, encode_targets([1, 2, 3]))
    assert reply.body == bytes((NakReason.BAD_LENGTH,))


def test_watchdog_disables_after_silence_and_counts_the_trip():
    device = ready_device()
    assert not device.check_watchdog(200)
    assert device.check_watchdog(201)
    status = Status.decode(request(device, MsgType.GET_STATUS, 9, now_ms=202).body)
    assert (status.enabled, status.watchdog_tripped, status.watchdog_trips) == (False, True, 1)


def test_motors_reach_their_targets_and_stop():
    device = ready_device()
    request(device, MsgType.SET_TARGETS, 3, encode_targets([500, -250, 0, 1]))
    for _ in range(3000):
        device.plan_tick()
    assert [c.position for c in device.channels] == [500, -250, 0, 1]
    assert all(c.velocity_msps == 0 for c in device.channels)


@pytest.mark.parametrize("distance", [1, 7, 300, -4000])
def test_step_generator_never_exceeds_its_speed_limit(distance):
    channel = StepperChannel(target=distance, max_speed=800, acceleration=5000)
    for _ in range(20_000):
        channel.plan_tick()
        assert abs(channel.velocity_msps) <= 800 * 1000
    assert channel.position == distance


def test_step_generator_changes_speed_by_at_most_the_acceleration_per_millisecond():
    channel = StepperChannel(target=5000, max_speed=3000, acceleration=20000)
    previous = 0
    for _ in range(5000):
        channel.plan_tick()
        assert abs(channel.velocity_msps - previous) <= 20000 or channel.velocity_msps == 0
        previous = channel.velocity_msps


# -- SET_MOTION: moving targets ---------------------------------------------------------------------


def motion(device, seq, targets, velocities):
    return request(device, MsgType.SET_MOTION, seq, encode_motion(targets, velocities))


def trunc_steps(velocity_msps, ticks):
    """Whole steps a target moving at velocity_msps gains in `ticks` ms, toward zero."""
    magnitude = abs(velocity_msps) * ticks // 1_000_000
    return magnitude if velocity_msps >= 0 else -magnitude


@pytest.mark.parametrize("velocity", [300_000, -123_456, 4_999_999, 1, -1_000_000])
def test_a_moving_target_advances_exactly_along_its_velocity_for_the_lead_then_holds(velocity):
    device = ready_device()
    assert motion(device, 3, [100, 0, 0, 0], [velocity, 0, 0, 0]).msg_type == MsgType.ACK
    for tick in range(1, MOTION_LEAD_MS + 40):
        device.plan_tick()
        expected = 100 + trunc_steps(velocity, min(tick, MOTION_LEAD_MS))
        assert device.channels[0].target == expected, f"tick {tick}"
    assert device.channels[0].feed_msps == 0


def test_a_streamed_ramp_runs_the_motor_at_a_steady_speed_where_fixed_targets_make_it_saw():
    """The issue's symptom: the same 10 ms commands as fixed targets make the motor's speed saw at 100 Hz."""

    def stream(with_velocity):
        device = ready_device()
        request(device, MsgType.SET_LIMITS, 3, encode_limits([3000] * 4, [32000] * 4))
        speeds = []
        velocity = 400_000  # 400 steps/s
        for k in range(60):
            target = velocity * 10 * k // 1_000_000
            if with_velocity:
                motion(device, 4 + k, [target, 0, 0, 0], [velocity, 0, 0, 0])
            else:
                request(device, MsgType.SET_TARGETS, 4 + k, encode_targets([target, 0, 0, 0]))
            for _ in range(10):
                device.plan_tick()
                speeds.append(device.channels[0].velocity_msps)
        return speeds[100:]  # after the start-up

    fixed, moving = stream(False), stream(True)
    assert max(fixed) - min(fixed) > 100_000  # a 100 Hz sawtooth of more than 100 steps/s
    assert set(moving) == {400_000}  # exactly at the feedforward: moving with the target, phase and all


def test_the_feedforward_never_drives_a_motor_beyond_its_speed_limit():
    device = ready_device()
    request(device, MsgType.SET_LIMITS, 3, encode_limits([1000] * 4, [8000] * 4))
    for k in range(30):
        target = 2_000 * 10 * k // 1000
        motion(device, 4 + k, [target, -target, 0, 0], [2_000_000, -2_000_000, 0, 0])
        for _ in range(10):
            device.plan_tick()
            assert all(abs(c.velocity_msps) <= 1_000_000 for c in device.channels)
    assert device.channels[0].velocity_msps == 1_000_000  # clipped at v_max, still running


def test_a_silent_host_leaves_the_motor_holding_at_the_last_command_plus_the_lead():
    device = ready_device()
    velocities = [250_000, -250_000, 0, 7_000]
    motion(device, 3, [50, -50, 5, 0], velocities)
    for _ in range(2000):
        device.plan_tick()
    expected = [50 + trunc_steps(250_000, 50), -50 + trunc_steps(-250_000, 50), 5, trunc_steps(7_000, 50)]
    assert [c.position for c in device.channels] == expected
    assert not any(c.moving for c in device.channels)


def test_set_targets_ends_a_feedforward():
    device = ready_device()
    motion(device, 3, [0, 0, 0, 0], [1_000_000] * 4)
    for _ in range(10):
        device.plan_tick()
    request(device, MsgType.SET_TARGETS, 4, encode_targets([5, 5, 5, 5]))
    assert all(c.feed_msps == 0 for c in device.channels)
    for _ in range(1000):
        device.plan_tick()
        assert all(c.target == 5 for c in device.channels)
    assert [c.position for c in device.channels] == [5, 5, 5, 5]


def test_enable_and_disable_end_a_feedforward():
    device = ready_device()
    motion(device, 3, [0, 0, 0, 0], [1_000_000] * 4)
    device.plan_tick()
    request(device, MsgType.SET_ENABLE, 4, encode_enable(True))
    assert all(c.feed_msps == 0 and c.target == c.position for c in device.channels)
    motion(device, 5, [0, 0, 0, 0], [1_000_000] * 4)
    request(device, MsgType.SET_ENABLE, 6, encode_enable(False))
    assert all(c.feed_msps == 0 and not c.moving for c in device.channels)


def test_set_position_is_busy_for_a_motor_whose_target_moves_even_at_zero_speed():
    device = ready_device()
    motion(device, 3, [0, 0, 0, 0], [0, 10, 0, 0])  # motor 2: 0.01 steps/s, at its target, speed 0
    assert device.channels[1].velocity_msps == 0 and device.channels[1].target == device.channels[1].position
    busy = request(device, MsgType.SET_POSITION, 4, encode_set_position(0b0010, [7, 7, 7, 7]))
    assert busy.body == bytes((NakReason.BUSY,))
    assert request(device, MsgType.SET_POSITION, 5, encode_set_position(0b0001, [7, 7, 7, 7])).msg_type == (
        MsgType.ACK
    )


@pytest.mark.parametrize(
    ("targets", "velocities", "reason"),
    [
        ([0, 0, 0, 0], [TOO_FAST, 0, 0, 0], NakReason.BAD_VALUE),
        ([0, 0, 0, 0], [0, 0, 0, -TOO_FAST], NakReason.BAD_VALUE),
        ([MAX_MOTION_TARGET + 1, 0, 0, 0], [0, 0, 0, 0], NakReason.BAD_VALUE),
        ([0, -(2**31), 0, 0], [0, 0, 0, 0], NakReason.BAD_VALUE),
        ([0, 0, 0], [0, 0, 0], NakReason.BAD_LENGTH),
    ],
)
def test_out_of_range_or_short_motions_are_refused(targets, velocities, reason):
    device = ready_device()
    reply = motion(device, 3, targets, velocities)
    assert reply.body == bytes((reason,))
    assert all(c.target == 0 and c.feed_msps == 0 for c in device.channels)


def test_a_motion_while_disabled_is_refused():
    device = DeviceModel()
    request(device, MsgType.HELLO, 1, encode_hello())
    assert motion(device, 2, [1, 2, 3, 4], [0] * 4).body == bytes((NakReason.DISABLED,))


def test_an_older_host_is_refused_by_version_and_the_reply_names_the_lead_and_the_boot():
    device = DeviceModel(boot_id=0x1234ABCD)
    for older in (1, 2, 3):
        assert request(device, MsgType.HELLO, older, encode_hello(older)).body == bytes((NakReason.VERSION,))
    hello = HelloReply.decode(request(device, MsgType.HELLO, 4, encode_hello()).body)
    assert (hello.protocol_version, hello.motion_lead_ms, hello.boot_id) == (4, MOTION_LEAD_MS, 0x1234ABCD)


def test_a_device_model_boots_as_the_first_boot_unless_told():
    assert DeviceModel().hello_reply().boot_id == FIRST_BOOT_ID == 1


@pytest.mark.parametrize(
    ("stored", "following"),
    [(0xFFFFFFFF, 1), (0, 1), (1, 2), (41, 42), (0xFFFFFFFD, 0xFFFFFFFE), (0xFFFFFFFE, 1)],
    ids=["erased", "zero", "second", "counting", "last", "ran-out"],
)
def test_the_boot_counter_counts_on_and_never_yields_0_or_the_erased_value(stored, following):
    assert next_boot_id(stored) == following


channel_commands = st.lists(
    st.tuples(st.integers(-3000, 3000), st.integers(1, 120)),  # (target, ms until the next command)
    min_size=1,
    max_size=12,
)


@given(
    channel_commands,
    st.integers(1, MAX_STEP_RATE),
    st.integers(1, 1_000_000),
)
@settings(max_examples=200, deadline=None)
def test_a_motion_with_zero_velocity_moves_exactly_as_a_fixed_target(commands, max_speed, acceleration):
    fixed = StepperChannel(max_speed=max_speed, acceleration=acceleration)
    moving = StepperChannel(max_speed=max_speed, acceleration=acceleration)
    for target, duration in commands:
        fixed.set_target(target)
        moving.set_motion(target, 0)
        for _ in range(duration):
            assert fixed.plan_tick() == moving.plan_tick()
        assert (fixed.position, fixed.velocity_msps, fixed.phase) == (
            moving.position,
            moving.velocity_msps,
            moving.phase,
        )


# -- SET_MOTION_FINE: moving targets to 1/1000 step ------------------------------------------------------


def fine_motion(device, seq, targets, velocities):
    return request(device, MsgType.SET_MOTION_FINE, seq, encode_motion_fine(targets, velocities))


@pytest.mark.parametrize(
    ("millisteps", "velocity", "target", "phase"),
    [
        (1250, 1000, 1, 250_000),
        (-1750, -1000, -2, 250_000),  # floor division: -1.75 steps is -2 steps and a quarter
        (-1, 5, -1, 999_000),
        (1500, 0, 2, 0),  # at rest: the nearest step, halves up, no phase
        (-1500, 0, -1, 0),
        (-1501, 0, -2, 0),
        (2**31 - 1, 0, 2147484, 0),
        (-(2**31), 0, -2147484, 0),
    ],
)
def test_a_fine_target_is_whole_steps_and_a_sub_step_phase(millisteps, velocity, target, phase):
    device = ready_device()
    assert fine_motion(device, 3, [millisteps, 0, 0, 0], [velocity, 0, 0, 0]).msg_type == MsgType.ACK
    channel = device.channels[0]
    assert (channel.target, channel.target_phase, channel.feed_msps) == (target, phase, velocity)


def test_a_motor_on_a_fine_ramp_steps_where_the_trajectory_crosses_each_step():
    """Commands every 10 ms where a 137.5 steps/s ramp from 0.3 steps is: once locked on, the motor's count is
    the trajectory's whole steps at every millisecond (one plan ahead: a plan moves the target, then the motor
    by the same speed); with whole-step targets (SET_MOTION, rounded) it is off by up to a step, and jumps when
    a command's rounding moves."""
    velocity = 137_500  # millisteps/s

    def stream(fine: bool) -> list[int]:
        device = ready_device()
        request(device, MsgType.SET_LIMITS, 3, encode_limits([3000] * 4, [32000] * 4))
        errors = []
        for k in range(80):
            exact = 300 + velocity * 10 * k // 1000  # millisteps at the command
            if fine:
                fine_motion(device, 4 + k, [exact, 0, 0, 0], [velocity, 0, 0, 0])
            else:
                motion(device, 4 + k, [(exact + 500) // 1000, 0, 0, 0], [velocity, 0, 0, 0])
            for tick in range(1, 11):
                device.plan_tick()
                trajectory = (300 + velocity * (10 * k + tick + 1) // 1000) // 1000
                errors.append(device.channels[0].position - trajectory)
        return errors[200:]  # once locked on

    assert set(stream(True)) == {0}
    assert set(stream(False)) != {0}


def test_out_of_range_or_short_fine_motions_are_refused_whole():
    device = ready_device()
    assert fine_motion(device, 3, [0] * 4, [0, 0, 0, TOO_FAST]).body == bytes((NakReason.BAD_VALUE,))
    assert request(device, MsgType.SET_MOTION_FINE, 4, encode_targets([1, 2, 3, 4])).body == bytes(
        (NakReason.BAD_LENGTH,)
    )
    assert [c.target for c in device.channels] == [0, 0, 0, 0]  # nothing of either applied
