"""The state estimator's core (estimator.py) on synthetic data with a known truth."""

from __future__ import annotations

import numpy as np
import pytest

from wrist_control.estimator import EstimatorSettings, JointStateEstimator, Proprioception

CAMERA_STD, MOTOR_STD = 5e-4, 2e-4
BIAS = np.array([0.02, -0.01])  # rad: the motors' picture is off by this (stretch), unknown to the filter


def truth(t: float) -> tuple[np.ndarray, np.ndarray]:
    """A 0.5 Hz / 0.3 Hz motion of a few tenths of a radian (angles, rates): the paper's pace."""
    w = np.array([2 * np.pi * 0.5, 2 * np.pi * 0.3])
    return np.array([0.3, -0.2]) * np.sin(w * t), np.array([0.3, -0.2]) * w * np.cos(w * t)


def measurements(duration: float, camera_delay: float, seed: int = 0):
    """(arrival time, kind, stamp, value): motors every 10 ms (10 ms late), camera at 30 Hz (late)."""
    rng = np.random.default_rng(seed)
    events = []
    for k in range(1, round(duration / 0.01)):
        t = k * 0.01
        events.append((t + 0.01, "motors", t, truth(t)[0] + BIAS + rng.normal(0, MOTOR_STD, 2)))
    for n in range(round(duration * 30)):
        t = n / 30
        events.append((t + camera_delay, "camera", t, truth(t)[0] + rng.normal(0, CAMERA_STD, 2)))
    return sorted(events, key=lambda e: (e[0], e[1]))


def run(events, settings: EstimatorSettings | None = None):
    estimator = JointStateEstimator(settings or EstimatorSettings())
    errors, normalised = [], []
    for arrival, kind, stamp, value in events:
        if kind == "camera":
            estimator.add_camera(stamp, value)
        else:
            estimator.add_motors(stamp, value)
        estimate = estimator.estimate(arrival)
        if estimate is not None and arrival > 1.0:
            error = estimate.angles - truth(arrival)[0]
            errors.append(error)
            normalised.append(error**2 / np.diag(estimate.covariance)[:2])
    return estimator, np.array(errors), np.array(normalised)


def test_fusing_the_motors_beats_the_camera_alone_and_learns_their_bias():
    events = measurements(6.0, camera_delay=0.06)
    estimator, errors, normalised = run(events)
    _, camera_errors, _ = run([e for e in events if e[1] == "camera"])
    rms, camera_rms = np.sqrt(np.mean(errors**2, axis=0)), np.sqrt(np.mean(camera_errors**2, axis=0))
    # The camera alone is 60-93 ms late on a motion of up to 0.9 rad/s: its filter can only extrapolate.
    assert np.all(rms < 0.3 * camera_rms), (rms, camera_rms)
    assert np.all(rms < 2 * CAMERA_STD), rms  # 10 ms of extrapolation from the motors' 0.2 mrad
    final = estimator.estimate(6.0)
    assert final.source == "fused"
    assert np.allclose(final.bias, BIAS, atol=3 * np.sqrt(estimator._posteriors[-1].covariance[:, 2, 2]))
    # The covariance it publishes is never overconfident (the normalised squared error averages below 1:
    # the default acceleration density allows for faster motions than this one) nor meaninglessly loose.
    assert 0.02 < float(np.mean(normalised)) < 1.0


def test_a_late_camera_angle_gives_exactly_what_it_would_have_given_in_time():
    late = measurements(2.0, camera_delay=0.07, seed=3)
    in_time = sorted(late, key=lambda e: (e[2], e[1]))  # every measurement at its own stamp, in order
    late_estimator, _, _ = run(late)
    timely_estimator, _, _ = run(in_time)
    a, b = late_estimator.estimate(2.2), timely_estimator.estimate(2.2)
    np.testing.assert_allclose(a.angles, b.angles, rtol=0, atol=1e-10)  # the sums' order
    np.testing.assert_allclose(a.covariance, b.covariance, rtol=1e-9, atol=1e-16)


def test_a_camera_outlier_is_refused_and_counted_three_in_a_row_restart_at_the_camera():
    estimator, _, _ = run(measurements(1.5, camera_delay=0.05))
    before = estimator.estimate(1.5)
    far = truth(1.5)[0] + np.deg2rad([10.0, 0.0])
    assert not estimator.add_camera(1.49, far)
    assert estimator.counters.camera_rejected == 1
    assert "beyond 5 sigma" in estimator.counters.last_rejection
    np.testing.assert_array_equal(estimator.estimate(1.5).angles, before.angles)
    assert not estimator.add_camera(1.495, far)
    assert estimator.add_camera(1.5, far)  # the third: the wrist really is there
    assert estimator.counters.restarts == 1
    np.testing.assert_allclose(estimator.estimate(1.5).angles, far)


def test_a_camera_angle_older_than_the_history_is_dropped_and_counted():
    estimator, _, _ = run(measurements(2.0, camera_delay=0.05))
    assert not estimator.add_camera(0.5, truth(0.5)[0])
    assert estimator.counters.camera_too_late == 1
    assert "older than the estimator's history" in estimator.counters.last_rejection


def test_before_the_first_camera_angle_there_is_no_estimate_and_the_motors_set_the_bias():
    estimator = JointStateEstimator()
    estimator.add_motors(0.00, np.array([0.11, 0.0]))
    assert estimator.estimate(0.01) is None
    estimator.add_camera(0.01, np.array([0.10, 0.0]))
    estimate = estimator.estimate(0.01)
    np.testing.assert_allclose(estimate.angles, [0.10, 0.0])
    np.testing.assert_allclose(estimate.bias, [0.01, 0.0])
    assert estimate.source == "fused"


def test_without_motor_measurements_the_estimate_is_the_camera_s():
    estimator = JointStateEstimator()
    estimator.add_camera(0.0, np.array([0.2, 0.1]))
    assert estimator.estimate(0.0).source == "camera"


@pytest.mark.parametrize("name", ["camera_std", "motor_std", "acceleration_density", "gate", "history"])
@pytest.mark.parametrize("value", [0.0, -1.0, float("nan")])
def test_a_bad_noise_model_is_refused_by_name(name, value):
    with pytest.raises(ValueError, match=f"estimator {name} must be finite and > 0"):
        EstimatorSettings(**{name: value})


def proprioception() -> Proprioception:
    r = 0.0283
    jacobian = np.array([[r, -r], [-r, -r], [r, r], [-r, r]])  # the rig's four tendons (m/rad)
    return Proprioception(np.full(4, 0.095), 2.0, 1 / 3000, jacobian)


def test_spools_at_their_commanded_targets_read_as_the_desired_angles():
    sense = proprioception()
    assert sense.angles(0.0, np.zeros(4)) is None  # nothing commanded yet: nothing to linearise at
    lengths, tensions = np.array([0.094, 0.096, 0.0955, 0.0945]), np.array([5.0, 3.0, 4.0, 6.0])
    sense.record_command(0.01, np.array([0.2, -0.1]), lengths, tensions)
    at_target = sense.reeled_in(lengths, tensions)
    np.testing.assert_allclose(sense.angles(0.01, at_target), [0.2, -0.1])
    np.testing.assert_allclose(sense.angles(0.015, at_target), [0.2, -0.1])  # the newest command before
    assert sense.angles(0.005, at_target) is None


def test_a_spool_short_of_its_target_reads_as_the_wrist_short_of_the_desired_angle():
    sense = proprioception()
    lengths, tensions = np.full(4, 0.095), np.full(4, 2.0)
    sense.record_command(0.0, np.zeros(2), lengths, tensions)
    # Flexing by δ shortens tendons 1 and 3 by r δ... the J above: l = l0 + J a. Spools reel in −J δa.
    delta = np.array([0.01, 0.0])
    reeled = sense.reeled_in(lengths, tensions) - sense.inverse.T @ np.zeros(2)  # at target
    jacobian = np.linalg.pinv(sense.inverse)
    np.testing.assert_allclose(sense.angles(0.0, reeled - jacobian @ delta), delta, atol=1e-12)
    with pytest.raises(ValueError, match="length_jacobian must be 4 x 2"):
        Proprioception(np.zeros(4), 2.0, 0.0, np.zeros((3, 2)))
