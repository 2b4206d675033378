"""A trajectory is a move (joint_trajectory_controller's semantics): the first point is reached from the current
desired state over its time_from_start, not jumped to."""

import numpy as np
import pytest

from wrist_control.governor import ReferenceGovernor
from wrist_control.loop import ControlLoop
from wrist_control.reference import SampledReference
from wrist_control.settings import SPECS, default_params_path
from wrist_model.wrist import WristModel
from wrist_parameters.specs import load_defaults

JOINTS = ["wrist_flexion", "wrist_deviation"]
TARGET = np.deg2rad(20.0)
H = 0.01  # the controller's period (s)


def one_point(start_time: float = 10.0, duration: float = 2.0) -> SampledReference:
    """20° of flexion at ``duration`` s from ``start_time``: the reference the issue's jump came from."""
    return SampledReference(JOINTS, [duration], [[TARGET, 0.0]], start_time=start_time)


def samples(reference: SampledReference, start: float, end: float):
    times = np.arange(round((end - start) / H) + 1) * H + start
    rows = [reference.sample(t) for t in times]
    return times, *(np.array([r[i] for r in rows]) for i in range(3))


def test_a_one_point_trajectory_from_rest_starts_at_the_current_state_and_arrives_on_time():
    reference = one_point().starting_from(np.zeros(2), np.zeros(2), now=10.0)
    times, angles, rates, accelerations = samples(reference, 10.0, 12.5)
    assert np.array_equal(angles[0], [0.0, 0.0]) and np.array_equal(rates[0], [0.0, 0.0])  # no jump
    assert angles[times >= 12.0 - 1e-9][0] == pytest.approx([TARGET, 0.0], abs=1e-12)
    assert angles[-1] == pytest.approx([TARGET, 0.0]) and rates[-1] == pytest.approx([0.0, 0.0])
    # A rest-to-rest cubic over T: monotonic, its peak rate 3Δ/(2T) at the middle, its acceleration ±6Δ/T².
    assert np.all(np.diff(angles[:, 0]) >= 0.0)
    assert np.abs(rates[:, 0]).max() == pytest.approx(1.5 * TARGET / 2.0, rel=1e-9)
    assert np.abs(accelerations[:, 0]).max() == pytest.approx(6.0 * TARGET / 4.0, rel=1e-9)
    assert np.abs(np.diff(rates[:, 0])).max() <= 6.0 * TARGET / 4.0 * H + 1e-12  # the rate has no step
    # Its rates and accelerations are those of its angles (a consistent feedforward).
    assert np.gradient(angles[:, 0], H)[1:199] == pytest.approx(rates[1:199, 0], abs=1e-3)
    assert np.gradient(rates[:, 0], H)[1:199] == pytest.approx(accelerations[1:199, 0], abs=1e-2)
    # Without the start state, the defect: the first point held from the start, a 20° jump.
    assert one_point().sample(10.0)[0] == pytest.approx([TARGET, 0.0])


def test_from_a_moving_state_the_velocity_is_continuous():
    position, velocity = np.array([0.1, -0.05]), np.array([0.4, 0.2])
    reference = one_point(start_time=9.5).starting_from(position, velocity, now=10.0)  # stamped 0.5 s ago
    times, angles, rates, _ = samples(reference, 10.0, 11.5)
    assert np.array_equal(angles[0], position) and np.array_equal(rates[0], velocity)
    # No step of the rate anywhere: per tick at most the cubic's acceleration, largest at an end (linear in t):
    # 0.4 rad/s² here, where a stop would step the rate by 0.4 rad/s.
    change, duration = np.array([TARGET, 0.0]) - position, 1.5
    peak = np.maximum(
        np.abs(6 * change / duration - 4 * velocity), np.abs(-6 * change / duration + 2 * velocity)
    )
    assert np.all(np.abs(np.diff(rates, axis=0)) <= peak / duration * H + 1e-12)
    assert angles[times >= 11.5 - 1e-9][0] == pytest.approx([TARGET, 0.0], abs=1e-12)  # still due at 11.5 s


def test_a_future_stamp_holds_the_current_state_until_the_start():
    position = np.array([0.05, 0.02])
    reference = one_point(start_time=11.0).starting_from(position, np.array([0.3, 0.0]), now=10.0)
    for t in (10.0, 10.5, 10.99):
        angles, rates, accelerations = reference.sample(t)
        assert np.array_equal(angles, position) and not rates.any() and not accelerations.any()
    _, angles, rates, _ = samples(reference, 11.0, 13.0)
    assert np.array_equal(angles[0], position) and np.array_equal(rates[0], [0.0, 0.0])
    assert angles[-1] == pytest.approx([TARGET, 0.0]) and np.abs(np.diff(rates, axis=0)).max() < 0.01


def test_a_future_stamp_with_a_point_at_zero_holds_then_jumps_to_it():
    reference = SampledReference(JOINTS, [0.0, 1.0], [[0.1, 0.0], [0.2, 0.0]], start_time=11.0)
    held = reference.starting_from(np.zeros(2), np.zeros(2), now=10.0)
    assert np.array_equal(held.sample(10.9)[0], [0.0, 0.0]) and held.sample(11.0)[0] == pytest.approx(
        [0.1, 0]
    )


def test_an_already_due_first_point_prepends_nothing():
    reference = one_point(start_time=7.0)  # its point was due at 9 s
    assert reference.starting_from(np.zeros(2), np.zeros(2), now=10.0) is reference
    stepped = SampledReference(JOINTS, [0.0, 1.0], [[0.3, 0.0], [0.2, 0.0]], start_time=10.0)
    assert stepped.starting_from(np.zeros(2), np.zeros(2), now=10.0) is stepped  # a point at 0, now


def test_the_start_state_does_not_change_the_reference_it_came_from():
    reference = one_point()
    moved = reference.starting_from(np.array([0.1, 0.0]), np.zeros(2), now=10.0)
    assert len(reference.times) == 1 and len(moved.times) == 2 and moved.end_time == reference.end_time
    assert np.array_equal(reference.sample(10.0)[0], [TARGET, 0.0])


def test_a_bad_start_state_is_refused_with_what_was_expected():
    with pytest.raises(ValueError, match="one value per joint"):
        one_point().starting_from(np.zeros(3), np.zeros(2), now=10.0)
    with pytest.raises(ValueError, match="finite"):
        one_point().starting_from(np.array([np.nan, 0.0]), np.zeros(2), now=10.0)


def test_the_governor_passes_the_move_through_unchanged():
    """The cubic to the first point is feasible (0.26 rad/s, 0.52 rad/s² within 1 rad/s, 5 rad/s²): the
    governor outputs it to the bit, so the move is exactly the one the trajectory asked for."""
    reference = one_point().starting_from(np.zeros(2), np.zeros(2), now=10.0)
    governor = ReferenceGovernor(max_rate=1.0, max_acceleration=5.0)
    governor.reset(np.zeros(2), np.zeros(2), 10.0)
    for k in range(251):
        t = 10.0 + k * H
        governed = governor.step(t, reference.sample(t))
        assert all(np.array_equal(g, r) for g, r in zip(governed, reference.sample(t), strict=True))
    assert not governor.limited.any()


@pytest.fixture(scope="module")
def wrist():
    return WristModel.from_yaml()


PARAMETERS = load_defaults(default_params_path(), "wrist_controller", SPECS)  # the controller as shipped


def run(loop: ControlLoop, start: float, end: float, angles=None):
    """Steps at 100 Hz; the wrist follows the desired motion exactly (or stays at ``angles``)."""
    results = []
    for k in range(round((end - start) / H)):
        t = start + k * H
        result = loop.step(t)
        results.append((t, result))
        state = (result.desired[0], result.desired[1]) if angles is None else (angles, np.zeros(2))
        loop.update_feedback(t, *state)
    return results


def test_the_loop_moves_from_the_measured_pose_with_tensions_within_bounds(wrist):
    """The issue: a one-point trajectory at 2 s made the desired angle jump. From the loop now: it starts where
    the wrist is, moves no faster than the cubic to the point, arrives on time, no tendon at its bound."""
    loop = ControlLoop(wrist, "computed_torque", PARAMETERS)
    loop.update_feedback(0.0, np.zeros(2), np.zeros(2))
    run(loop, 0.0, 0.5)
    loop.set_reference(one_point(start_time=0.0, duration=2.0), t=0.5)  # stamped 0.5 s ago: 1.5 s to go
    results = run(loop, 0.5, 3.0)
    desired = np.array([r.desired[0] for _, r in results])
    tensions = np.array([r.output.tensions for _, r in results])
    assert desired[0] == pytest.approx([0.0, 0.0], abs=1e-12)
    peak_rate = 3.0 * TARGET / (2.0 * 1.5)  # a rest-to-rest cubic's, 3Δ/(2T), over the 1.5 s left
    assert np.abs(np.diff(desired[:, 0])).max() <= peak_rate * H + 1e-12  # the governor's 1 rad/s: 0.01 rad
    at_two = next(r for t, r in results if t >= 2.0 - 1e-9)
    assert at_two.desired[0] == pytest.approx([TARGET, 0.0], abs=1e-9)
    assert tensions.max() < PARAMETERS["max_tension"] - 1.0 and not loop.governor.limited.any()


def test_the_loop_starts_from_its_moving_desired_state(wrist):
    """A trajectory replacing one under way: the desired motion goes on from where it is, at its rate."""
    loop = ControlLoop(wrist, "computed_torque", PARAMETERS)
    loop.update_feedback(0.0, np.zeros(2), np.zeros(2))
    loop.set_reference(SampledReference(JOINTS, [0.0, 1.0], [[0, 0], [0.5, 0]]), t=0.0)
    before = run(loop, 0.0, 0.5)[-1][1].desired  # 0.49 s: moving
    assert before[1][0] > 0.5
    loop.set_reference(SampledReference(JOINTS, [1.0], [[-0.2, 0.1]], start_time=0.5), t=0.5)
    after = run(loop, 0.5, 2.0)
    desired = np.array([r.desired[0] for _, r in after])
    rates = np.array([r.desired[1] for _, r in after])
    assert desired[0] == pytest.approx(before[0] + before[1] * H, abs=1e-9)  # carried on at its rate
    assert rates[0] == pytest.approx(before[1], abs=1e-9)
    assert np.abs(np.diff(rates, axis=0)).max() < 0.1  # rad/s per tick: no step of the rate
    assert desired[-1] == pytest.approx([-0.2, 0.1])


def test_the_loop_without_feedback_holds_the_first_point(wrist):
    """No state to start from yet: the reference is kept as it came (its first point held before it); the
    governor then takes the jump from the first measured pose, as fast as its bounds allow."""
    loop = ControlLoop(wrist, "computed_torque", PARAMETERS)
    reference = one_point(start_time=0.0)
    loop.set_reference(reference, t=0.0)
    assert loop.reference is reference
    loop.update_feedback(0.0, np.zeros(2), np.zeros(2))
    loop.step(0.0)
    assert loop.step(0.01).desired[0][0] > 0.0 and loop.governor.limited[0]
