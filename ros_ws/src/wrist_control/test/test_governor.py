"""The reference governor: steps become bounded motions, feasible references pass unchanged."""

import numpy as np
import pytest

from wrist_control.governor import ReferenceGovernor
from wrist_control.trajectories import Trajectory

H = 0.01  # the controller's period (s)


def run(governor: ReferenceGovernor, sample, duration: float):
    rows = [governor.step(k * H, sample(k * H)) for k in range(round(duration / H) + 1)]
    return (np.array([r[i] for r in rows]) for i in range(3))


def test_a_step_becomes_a_motion_within_the_bounds_that_reaches_the_target_without_overshoot():
    governor = ReferenceGovernor(max_rate=1.0, max_acceleration=5.0)
    governor.reset(np.zeros(2), None, 0.0)
    target = np.array([np.deg2rad(50.0), np.deg2rad(-20.0)])
    angles, rates, accelerations = run(governor, lambda t: (target, np.zeros(2), np.zeros(2)), 2.0)
    assert np.abs(rates).max() <= 1.0 + 1e-12 and np.abs(accelerations).max() <= 5.0 + 1e-9
    assert np.all(np.diff(angles[:, 0]) >= -1e-12) and np.all(np.diff(angles[:, 1]) <= 1e-12)
    assert angles[-1] == pytest.approx(target, abs=1e-12) and rates[-1] == pytest.approx([0.0, 0.0])
    # Time-optimal: 0.87 rad at 1 rad/s after 0.2 s of acceleration arrives within ~1.1 s, not later.
    arrived = np.flatnonzero(np.all(np.abs(angles - target) < 1e-9, axis=1))[0] * H
    assert 0.9 < arrived < 1.2
    # Its own position integrates its rates (the controller's feedforward is consistent), but for the lock onto
    # the target: a snap of at most ½ A h².
    mismatch = np.abs(np.diff(angles[:, 0]) - 0.5 * H * (rates[1:, 0] + rates[:-1, 0]))
    assert np.count_nonzero(mismatch > 1e-9) <= 1 and mismatch.max() <= 0.5 * 5.0 * H * H


def test_a_feasible_trajectory_passes_through_exactly():
    governor = ReferenceGovernor(max_rate=1.0, max_acceleration=5.0)
    trajectory = Trajectory(np.array([[0.0, 0.0], [np.deg2rad(50.0), 0.0]]), np.array([2.0]))
    governor.reset(np.zeros(2), None, 0.0)
    angles, rates, accelerations = run(governor, trajectory.sample, 2.5)
    for k, t in enumerate(np.arange(len(angles)) * H):
        p, v, a = trajectory.sample(t)
        assert (
            np.array_equal(angles[k], p)
            and np.array_equal(rates[k], v)
            and np.array_equal(accelerations[k], a)
        )
    assert not governor.limited.any()


def test_an_absurd_point_velocity_is_bounded():
    governor = ReferenceGovernor(max_rate=1.0, max_acceleration=5.0)
    governor.reset(np.zeros(2), None, 0.0)
    angles, rates, _ = run(
        governor, lambda t: (np.array([1e6 * t, 0.0]), np.array([1e6, 0.0]), np.zeros(2)), 0.5
    )
    assert np.abs(rates).max() <= 1.0 + 1e-12 and angles[-1, 0] < 0.5
    assert governor.limited[0] and not governor.limited[1]


def test_it_starts_from_the_given_state_and_stops_where_it_can():
    governor = ReferenceGovernor(max_rate=1.0, max_acceleration=5.0)
    governor.reset(np.array([0.3, 0.0]), np.array([0.5, 0.0]), 0.0)
    assert governor.stopping_point() == pytest.approx([0.3 + 0.25 / 10.0, 0.0])
    p, v, _ = governor.step(0.0, (np.zeros(2), np.zeros(2), np.zeros(2)))
    assert p == pytest.approx([0.3, 0.0]) and v == pytest.approx([0.5, 0.0])


@pytest.mark.parametrize("rate, acceleration", [(0.0, 5.0), (1.0, -1.0), (np.nan, 5.0), (1.0, np.inf)])
def test_bad_bounds_are_refused_with_their_name(rate, acceleration):
    with pytest.raises(
        ValueError, match="max_rate" if not (np.isfinite(rate) and rate > 0) else "max_acceleration"
    ):
        ReferenceGovernor(rate, acceleration)


def test_a_reference_swinging_beyond_the_range_is_followed_to_its_edge_only():
    """A point velocity of 1e6 rad/s makes the Hermite reference swing to millions of degrees between its
    points; the desired motion stops at the wrist's ±50° and never passes it."""
    from wrist_control.reference import SampledReference

    reference = SampledReference(
        ["wrist_flexion", "wrist_deviation"],
        [0.0, 1.0],
        [[0.0, 0.0], [0.5, 0.0]],
        velocities=[[1e6, 0], [0, 0]],
    )
    governor = ReferenceGovernor(max_rate=1.0, max_acceleration=5.0)
    governor.reset(np.zeros(2), None, 0.0)
    angles, rates, _ = run(governor, reference.sample, 3.0)
    assert np.abs(reference.sample(0.3)[0][0]) > 1e3  # the reference itself is absurd there
    assert np.abs(angles[:, 0]).max() <= governor.angle_limit + 1e-12 and np.abs(rates).max() <= 1.0 + 1e-12
    assert angles[-1] == pytest.approx([0.5, 0.0])  # and its end is reached
