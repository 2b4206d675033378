"""The control loop's logic: no feedback, stale feedback, references, hold."""

import numpy as np
import pytest

from wrist_control.loop import ControlLoop
from wrist_control.reference import ReferenceError, SampledReference
from wrist_model.wrist import WristModel

PARAMETERS = {
    "kp": [400.0, 400.0],
    "ki": [0.0, 0.0],
    "kd": [40.0, 40.0],
    "pid_kp": [0.5, 0.5],
    "pid_ki": [1.0, 1.0],
    "pid_kd": [0.0, 0.0],
    "integral_limit": 0.1,
    "pid_integral_limit": 0.3,
    "min_tension": 2.0,
    "max_tension": 40.0,
    "feedback_timeout": 0.25,
    "feedback_prediction": "measured",
    "max_rate": 1.0,
    "max_acceleration": 5.0,
    "adaptation": False,
    "adaptation_memory": 30.0,
}


@pytest.fixture(scope="module")
def wrist():
    return WristModel.from_yaml()


def test_without_feedback_nothing_is_commanded(wrist):
    result = ControlLoop(wrist, "computed_torque", PARAMETERS).step(0.0)
    assert result.mode == "disabled" and result.output is None


def test_without_reference_the_first_measured_pose_is_held(wrist):
    loop = ControlLoop(wrist, "computed_torque", PARAMETERS)
    loop.update_feedback(0.0, np.array([0.2, -0.1]), np.zeros(2))
    result = loop.step(0.01)
    assert result.desired[0] == pytest.approx([0.2, -0.1])


def test_a_reference_replaces_the_initial_hold(wrist):
    loop = ControlLoop(wrist, "computed_torque", PARAMETERS)
    loop.update_feedback(0.0, np.array([0.2, -0.1]), np.zeros(2))
    loop.step(0.01)
    loop.set_reference(SampledReference(["wrist_flexion", "wrist_deviation"], [0.0, 1.0], [[0, 0], [0.5, 0]]))
    loop.update_feedback(2.0, np.array([0.2, -0.1]), np.zeros(2))
    assert loop.step(2.0).desired[0] == pytest.approx([0.5, 0.0])


def test_stale_feedback_holds_the_last_command(wrist):
    loop = ControlLoop(wrist, "pid", PARAMETERS)
    loop.update_feedback(0.0, np.zeros(2), np.zeros(2))
    first = loop.step(0.01)
    stale = loop.step(1.0)
    assert stale.mode == "hold" and "old" in stale.reason
    assert stale.output is first.output


def test_hold_freezes_the_reference(wrist):
    loop = ControlLoop(wrist, "computed_torque", PARAMETERS)
    loop.set_reference(SampledReference(["wrist_flexion", "wrist_deviation"], [0.0, 1.0], [[0, 0], [0.5, 0]]))
    loop.update_feedback(0.0, np.zeros(2), np.zeros(2))
    for k in range(51):
        moving, rate, _ = loop.step(0.01 * k).desired
    loop.hold(True, 0.5)
    assert loop.step(0.505).mode == "hold"  # what the state reports while held
    # It stops where a deceleration at max_acceleration (5 rad/s²) can, v²/2A on (0.75 rad/s here), and stays.
    assert rate == pytest.approx([0.75, 0.0])
    stops = [loop.step(0.01 * k).desired for k in range(51, 120)]
    assert stops[-1][0] == pytest.approx(moving + np.array([0.75**2 / 10.0, 0.0]), abs=1e-3)
    assert stops[-1][1] == pytest.approx([0.0, 0.0]) and stops[-2][0] == pytest.approx(stops[-1][0])
    assert max(s[0][0] for s in stops) <= stops[-1][0][0] + 1e-9
    loop.hold(False, 1.2)
    for k in range(120, 300):
        loop.step(0.01 * k)
    assert loop.step(3.0).desired[0] == pytest.approx([0.5, 0.0])


def test_reference_joint_order_follows_the_names():
    reference = SampledReference(["wrist_deviation", "wrist_flexion"], [0.0], [[0.1, 0.3]])
    assert reference.sample(0.0)[0] == pytest.approx([0.3, 0.1])


def test_reference_interpolates_between_points():
    reference = SampledReference(
        ["wrist_flexion", "wrist_deviation"], [0.0, 1.0], [[0, 0], [0.4, 0]], velocities=[[0, 0], [0, 0]]
    )
    position, velocity, _ = reference.sample(0.5)
    assert position == pytest.approx([0.2, 0.0]) and velocity[0] == pytest.approx(0.6)


@pytest.mark.parametrize(
    ("times", "positions", "message"),
    [
        ([0.0, 0.0], [[0, 0], [0, 0]], "strictly increasing"),
        ([0.0], [[0.0]], "every point needs 2 values"),
        ([0.0], [[float("nan"), 0.0]], "must be finite"),
        ([], [], "at least one"),
    ],
)
def test_bad_references_are_refused(times, positions, message):
    with pytest.raises(ReferenceError, match=message):
        SampledReference(["wrist_flexion", "wrist_deviation"], times, positions)


def test_lost_actuation_holds_the_integral_and_replans_from_the_measured_pose(wrist):
    """Commands that stop reaching the motors (no motor state for actuation_timeout): the loop says hold with
    the reason, the integral stays where it was, and when the motors are back the desired motion starts from the
    measured pose instead of jumping to where the reference went meanwhile."""
    parameters = {**PARAMETERS, "ki": [100.0, 100.0], "actuation_timeout": 0.25}
    loop = ControlLoop(wrist, "computed_torque", parameters)
    loop.set_reference(SampledReference(["wrist_flexion", "wrist_deviation"], [0.0, 4.0], [[0, 0], [0.8, 0]]))
    for k in range(50):  # 0.5 s with the motors answering and the wrist following
        t = 0.01 * k
        loop.update_actuation(t)
        loop.update_feedback(t, loop.step(t).desired[0] if k else np.zeros(2), np.zeros(2))
    integral = None
    for k in range(50, 150):  # 1 s with no motor state; the wrist stays where it was
        result = loop.step(0.01 * k)
        loop.update_feedback(0.01 * k, np.array([0.02, 0.0]), np.zeros(2))
        if result.mode == "hold" and integral is None:
            integral = loop.controller.integral.copy()
            assert 0.74 < 0.01 * k < 0.77  # 0.25 s after the last motor state
    assert result.mode == "hold" and "do not reach the motors" in result.reason
    assert result.desired[0] == pytest.approx([0.02, 0.0])  # the desired motion waits where the wrist is
    assert loop.controller.integral == pytest.approx(integral)  # frozen through the outage
    loop.update_actuation(1.5)
    back = loop.step(1.5)
    assert back.mode == "computed_torque" and not back.reason
    assert back.desired[0][0] == pytest.approx(0.02, abs=1e-3)  # from the measured pose, not the reference's
    assert loop.step(1.51).desired[1][0] <= 1.0 + 1e-9


def test_without_any_motor_state_there_is_nothing_to_hold_for(wrist):
    loop = ControlLoop(wrist, "computed_torque", {**PARAMETERS, "actuation_timeout": 0.25})
    loop.update_feedback(5.0, np.zeros(2), np.zeros(2))
    assert loop.step(5.0).mode == "computed_torque"


ESTIMATOR = {
    **PARAMETERS,
    "estimator": True,
    "estimator_camera_std": 5e-4,
    "estimator_motor_std": 2e-4,
    "estimator_acceleration_density": 4.0,
    "estimator_bias_density": 1e-6,
    "estimator_gate": 5.0,
}


def test_the_estimator_fuses_a_motor_state_at_the_first_tick_after_its_stamp(wrist):
    loop = ControlLoop(wrist, "computed_torque", ESTIMATOR)
    loop.update_feedback(0.0, np.zeros(2), np.zeros(2))
    result = loop.step(0.01)
    assert result.estimate.source == "camera"  # no motor state yet
    at_target = loop.proprioception.reeled_in(result.output.lengths, result.output.tensions)
    # The spools 2 mm of cable short on tendon 2 (radial + flexion), stamped this very tick: not yet.
    short = at_target.copy()
    short[1] -= 2e-3
    loop.update_actuation(0.01, short)
    assert loop.step(0.01).estimate.source == "camera" and loop.fused_motor_time is None
    result = loop.step(0.02)
    assert loop.fused_motor_time == 0.01 and result.estimate.source == "fused"
    assert loop.estimator.counters.motor_updates == 1
    # A spool that reeled in less than asked reads as the wrist short of where it was asked to be: the
    # motors' picture (angle + bias) is that, the camera's angle (0) is still the best known angle.
    motors = loop.proprioception.angles(0.01, short)
    assert np.linalg.norm(motors - result.desired[0]) > 1e-2  # 2 mm of cable is some 2.5° of bend
    np.testing.assert_allclose(result.estimate.angles + result.estimate.bias, motors, atol=1e-3)
    np.testing.assert_allclose(result.estimate.angles, 0.0, atol=1e-3)


def test_switching_the_estimator_off_gives_the_camera_s_joint_state_back(wrist):
    loop = ControlLoop(wrist, "computed_torque", ESTIMATOR)
    loop.configure("computed_torque", {**ESTIMATOR, "estimator": False})
    assert loop.estimator is None
    loop.update_feedback(0.0, np.array([0.1, 0.0]), np.zeros(2))
    assert loop.update_actuation(0.0, np.zeros(4)) is False
    result = loop.step(0.01)
    assert result.estimate is None
    np.testing.assert_allclose(result.measured[0], [0.1, 0.0])
