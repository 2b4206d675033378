"""The sim graph: its driver shares the sim's port and wrist description, and the whole loop moves the wrist
where asked."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from builtin_interfaces.msg import Duration
from harness import INSTALL, wait_until
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from wrist_bringup.graph import load_graph
from wrist_driver.wrist_description import DESCRIBED

GRAPH = Path(__file__).resolve().parents[1] / "ros_ws/src/wrist_bringup/graphs/sim.yaml"


def test_the_sim_graph_gives_the_driver_no_copy_of_the_wrist_description():
    """The driver derives its mapping from wrist.yaml, as the sim does (its effective parameters are checked
    against the simulated rig in test_description_agreement.py); the graph only joins their ports."""
    graph = load_graph(GRAPH)
    driver = graph.node("wrist_driver").parameters
    copied = sorted(set(DESCRIBED) & set(driver))
    assert not copied, f"sim.yaml copies {copied} into the driver: they come from wrist.yaml"
    assert driver["port"] == graph.node("wrist_sim").parameters["link_path"]


@pytest.mark.timeout(300)
def test_closed_loop_moves_the_wrist_to_the_reference(launcher, ros_node, tmp_path):
    link = tmp_path / "ttyWRIST"
    runner = INSTALL / "wrist_bringup/lib/wrist_bringup/graph_runner"
    graph = launcher.command(
        [str(runner), "sim", "--set", f"wrist_sim.link_path={link}", "--set", f"wrist_driver.port={link}"],
        "graph",
    )
    truth = ros_node.collect(JointState, "/sim/ground_truth")
    motors = ros_node.collect(JointState, "/wrist/motor_state")
    measured = ros_node.collect(JointState, "/wrist/joint_states")

    def arrived(collector, count):
        assert graph.alive, f"the graph stopped:\n{graph.log()[-3000:]}"
        return len(collector.snapshot()) >= count

    wait_until(lambda: arrived(measured, 5), 120.0, "the tracker's joint states")
    wait_until(lambda: arrived(motors, 5), 60.0, "the driver's motor states (driver active)")
    wait_until(lambda: arrived(truth, 1), 60.0, "the sim's ground truth")
    reference = ros_node.publisher(JointTrajectory, "/wrist/reference")
    ros_node.wait_for_subscribers(reference, timeout=30.0)
    target = [0.5, -0.2]  # rad: 28.6° of flexion, 11.5° of ulnar deviation
    message = JointTrajectory(joint_names=["wrist_flexion", "wrist_deviation"])
    message.points = [
        JointTrajectoryPoint(positions=[0.0, 0.0], time_from_start=Duration(sec=0)),
        JointTrajectoryPoint(positions=target, time_from_start=Duration(sec=2)),
    ]
    message.header.stamp = truth.snapshot()[-1].header.stamp  # start now, in sim time
    reference.publish(message)

    def near_target():
        assert graph.alive, f"the graph stopped:\n{graph.log()[-3000:]}"
        latest = truth.snapshot()[-1]
        return np.allclose(latest.position, target, atol=np.deg2rad(1.0))

    wait_until(near_target, 180.0, "the true wrist angles within 1° of the reference's end", interval=0.1)


@pytest.mark.timeout(300)
def test_a_node_that_stops_answering_is_named_in_an_error_and_on_diagnostics(launcher, ros_node, tmp_path):
    """The lockstep never waits silently: a frozen tracker is named in an ERROR within the timeout."""
    import os
    import re
    import signal

    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

    link = tmp_path / "ttyWRIST"
    runner = INSTALL / "wrist_bringup/lib/wrist_bringup/graph_runner"
    graph = launcher.command(
        [str(runner), "sim", "--set", f"wrist_sim.link_path={link}", "--set", f"wrist_driver.port={link}",
         "--set", "wrist_sim.lockstep_timeout=2.0", "--set", "wrist_sim.real_time_factor=0.0"],
        "graph",
    )  # fmt: skip
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")

    def sim_status():
        assert graph.alive, f"the graph stopped:\n{graph.log()[-3000:]}"
        statuses = [s for m in diagnostics.snapshot() for s in m.status if s.name == "wrist_sim: rig"]
        return statuses[-1] if statuses else None

    def running_for(seconds: float):
        status = sim_status()
        values = {kv.key: kv.value for kv in status.values} if status else {}
        return values.get("phase") == "running" and float(values.get("sim_time_s", 0)) > seconds

    wait_until(lambda: running_for(1.0), 180.0, "the rig running in lockstep past 1 s of sim time")
    tracker_pid = int(re.search(r"started aruco_tracker \(pid (\d+)\)", graph.log()).group(1))
    os.kill(tracker_pid, signal.SIGSTOP)  # alive but silent: it handles no frame
    try:

        def named_in_an_error():
            status = sim_status()
            return (
                status is not None
                and status.level == DiagnosticStatus.ERROR
                and "aruco_tracker" in status.message
                and "did not answer" in status.message
            )

        wait_until(named_in_an_error, 30.0, "an ERROR on /diagnostics naming aruco_tracker", interval=0.1)
    finally:
        os.kill(tracker_pid, signal.SIGCONT)
    values = {kv.key: kv.value for kv in sim_status().values}
    assert int(values["tracker_timeouts"]) >= 1
    assert "aruco_tracker (tracker) did not answer within 2 s" in graph.log()


@pytest.mark.timeout(400)
def test_when_the_driver_comes_back_the_wrist_does_not_jump(launcher, ros_node, tmp_path):
    """Issue 13: the controller kept integrating while the driver was inactive, and on reactivation the wrist
    swung 13.7° → −6.7° in 0.6 s. Now it holds its integrals while no motor state comes and re-plans from the
    measured pose: after reactivation the true angle stays within 1° of the controller's desired motion."""
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState

    from wrist_interfaces.msg import ControllerState

    link = tmp_path / "ttyWRIST"
    runner = INSTALL / "wrist_bringup/lib/wrist_bringup/graph_runner"
    graph = launcher.command(
        [str(runner), "sim", "--set", f"wrist_sim.link_path={link}", "--set", f"wrist_driver.port={link}"],
        "graph",
    )
    truth = ros_node.collect(JointState, "/sim/ground_truth")
    states = ros_node.collect(ControllerState, "/wrist/controller_state")
    motors = ros_node.collect(JointState, "/wrist/motor_state")

    def alive_and(predicate):
        assert graph.alive, f"the graph stopped:\n{graph.log()[-3000:]}"
        return predicate()

    wait_until(lambda: alive_and(lambda: len(motors.snapshot()) >= 5), 180.0, "the driver's motor states")
    wait_until(
        lambda: alive_and(lambda: len(truth.snapshot()) >= 5), 120.0, "the sim's ground truth (running)"
    )
    reference = ros_node.publisher(JointTrajectory, "/wrist/reference")
    ros_node.wait_for_subscribers(reference, timeout=30.0)

    def send(target, seconds):
        message = JointTrajectory(joint_names=["wrist_flexion", "wrist_deviation"])
        message.points = [JointTrajectoryPoint(positions=target, time_from_start=Duration(sec=seconds))]
        message.header.stamp = truth.snapshot()[-1].header.stamp
        reference.publish(message)

    send([0.4, 0.0], 2)  # 23° of flexion
    wait_until(
        lambda: alive_and(lambda: abs(truth.snapshot()[-1].position[0] - 0.4) < np.deg2rad(1.0)),
        180.0, "the wrist at 23° of flexion", interval=0.1,
    )  # fmt: skip

    def transition(transition_id):
        request = ChangeState.Request(transition=Transition(id=transition_id))
        response = ros_node.call(ChangeState, "/wrist_driver/change_state", request, timeout=30.0)
        assert response.success, f"transition {transition_id} refused"

    transition(Transition.TRANSITION_DEACTIVATE)
    send([-0.2, 0.0], 1)  # the reference goes on while the commands reach nothing
    wait_until(
        lambda: alive_and(lambda: any(s.mode == "hold" for s in states.snapshot()[-20:])),
        120.0, "the controller holding (no motor state)", interval=0.1,
    )  # fmt: skip
    held_at = truth.snapshot()[-1].header.stamp
    held_ns = held_at.sec * 1_000_000_000 + held_at.nanosec
    wait_until(
        lambda: alive_and(lambda: _ns(truth.snapshot()[-1].header.stamp) > held_ns + 1_500_000_000),
        120.0, "1.5 s of sim time held", interval=0.1,
    )  # fmt: skip
    back_ns = _ns(truth.snapshot()[-1].header.stamp)
    transition(Transition.TRANSITION_ACTIVATE)
    wait_until(
        lambda: alive_and(lambda: _ns(truth.snapshot()[-1].header.stamp) > back_ns + 3_000_000_000),
        120.0, "3 s of sim time after reactivation", interval=0.1,
    )  # fmt: skip
    held = [s for s in states.snapshot() if _ns(s.header.stamp) > held_ns and s.mode == "hold"]
    assert held and all(abs(s.desired_positions[0] - s.measured_positions[0]) < 1e-9 for s in held)
    after = [m.position[0] for m in truth.snapshot() if _ns(m.header.stamp) > back_ns]
    assert len(after) > 100
    # From where it was (23°) to the new reference (-11.5°), never past either end by more than 1°: before,
    # the wound-up integral swung it 13.7° -> -6.7° against a -0.4° target.
    start, target = after[0], -0.2
    assert min(after) > target - np.deg2rad(1.0) and max(after) < start + np.deg2rad(1.0), (
        f"the wrist went to {np.rad2deg(min(after)):.2f}..{np.rad2deg(max(after)):.2f}° between "
        f"{np.rad2deg(start):.2f}° and {np.rad2deg(target):.2f}°"
    )
    assert abs(after[-1] - target) < np.deg2rad(1.0)  # and it got to the new reference


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec
