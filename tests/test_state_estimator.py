"""Through the sim graph: the controller's state estimator fuses the camera's joint states with the spools'
positions and publishes what it uses, with its covariance, while the camera's own stay on /wrist/joint_states.

The driver publishes /wrist/tendon_state (the cable each spool has reeled in) from the same status as
/wrist/motor_state, every 10 ms tick in the lockstep; the controller's /wrist/state_estimate at a tick must
be the fused estimate (source "fused", motor state of the tick before), within a small fraction of a degree
of the plant's true angle at that tick during a 30° motion, with a covariance that is a covariance.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from builtin_interfaces.msg import Duration
from harness import INSTALL, wait_until
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from wrist_interfaces.msg import StateEstimate

RUNNER = INSTALL / "wrist_bringup/lib/wrist_bringup/graph_runner"
TICK_NS = 10_000_000


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


@pytest.mark.timeout(600)
def test_the_controller_uses_the_fused_estimate_and_publishes_it_with_its_covariance(
    launcher, ros_node, tmp_path
):
    graph = launcher.command([str(RUNNER), "sim", f"port:={tmp_path / 'ttyWRIST'}"], "graph")
    estimates = ros_node.collect(StateEstimate, "/wrist/state_estimate", qos=2000)
    truth = ros_node.collect(JointState, "/sim/ground_truth", qos=2000)
    camera = ros_node.collect(JointState, "/wrist/joint_states", qos=2000)
    tendons = ros_node.collect(JointState, "/wrist/tendon_state", qos=2000)

    def alive_and(predicate):
        assert graph.alive, f"the graph stopped:\n{graph.log()[-3000:]}"
        return predicate()

    wait_until(
        lambda: alive_and(lambda: any(e.source == "fused" for e in estimates.snapshot())),
        240.0,
        "a fused state estimate",
    )
    reference = ros_node.publisher(JointTrajectory, "/wrist/reference")
    ros_node.wait_for_subscribers(reference, timeout=30.0)
    message = JointTrajectory(joint_names=["wrist_flexion", "wrist_deviation"])
    message.points = [
        JointTrajectoryPoint(positions=[math.radians(30.0), 0.0], time_from_start=Duration(sec=1)),
        JointTrajectoryPoint(positions=[math.radians(30.0), 0.0], time_from_start=Duration(sec=2)),
    ]
    start_ns = _ns(estimates.snapshot()[-1].header.stamp)
    reference.publish(message)
    end_ns = start_ns + 2_000_000_000
    wait_until(
        lambda: alive_and(lambda: _ns(estimates.snapshot()[-1].header.stamp) > end_ns),
        300.0,
        "the motion done",
    )
    true_at = {_ns(m.header.stamp): np.array(m.position[:2]) for m in truth.snapshot()}
    window = [e for e in estimates.snapshot() if start_ns <= _ns(e.header.stamp) <= end_ns]
    assert len(window) > 150, f"{len(window)} estimates in 2 s of 10 ms ticks"
    errors, motor_lags = [], set()
    for estimate in window:
        t_ns = _ns(estimate.header.stamp)
        assert estimate.source == "fused", f"at {t_ns * 1e-9:.2f} s: {estimate.source}"
        assert list(estimate.joint_names) == ["wrist_flexion", "wrist_deviation"]
        covariance = np.array(estimate.covariance).reshape(4, 4)
        np.testing.assert_allclose(covariance, covariance.T, atol=1e-18)
        assert np.all(np.linalg.eigvalsh(covariance) > 0.0), covariance
        motor_lags.add(t_ns - _ns(estimate.motor_state_stamp))
        if t_ns in true_at:
            errors.append(np.array(estimate.positions) - true_at[t_ns])
    errors = np.degrees(np.array(errors))
    assert len(errors) > 100
    # The estimate moved with the wrist: the motion is 30°, the estimate within a tenth of a degree of it.
    assert float(np.sqrt(np.mean(errors**2))) < 0.1, np.sqrt(np.mean(errors**2, axis=0))
    assert motor_lags == {TICK_NS}, f"motor state ages at the ticks: {sorted(motor_lags)} ns"
    # The camera's own joint states and the spools' cable stay on their topics.
    assert any(start_ns <= _ns(m.header.stamp) <= end_ns for m in camera.snapshot())
    moving = [m for m in tendons.snapshot() if start_ns <= _ns(m.header.stamp) <= end_ns]
    assert list(moving[0].name) == ["tendon_1", "tendon_2", "tendon_4", "tendon_5"]
    assert max(abs(p) for m in moving for p in m.position) > 1e-3  # m of cable: the spools turned
    assert window[-1].camera_updates > 0 and window[-1].motor_updates > 100
