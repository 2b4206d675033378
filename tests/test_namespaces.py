"""Two sim graphs side by side on one host, each under its own namespace: no crosstalk, clean stops.

Every topic and service name in the nodes is relative, so ``namespace:=/left`` moves a whole wrist: its
topics, its services, its /clock (the sim graph remaps /clock to clock) and its emulated port.
"""

from __future__ import annotations

import signal

import numpy as np
import pytest
from builtin_interfaces.msg import Duration
from harness import INSTALL, wait_until
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from wrist_interfaces.msg import TendonCommand

RUNNER = INSTALL / "wrist_bringup/lib/wrist_bringup/graph_runner"
NODES = ("wrist_sim", "wrist_driver", "aruco_tracker", "wrist_controller", "wrist_model")
# Names every node has whatever its namespace (ROS's own, by convention absolute).
GLOBAL_TOPICS = {"/rosout", "/parameter_events"}


def _move(truth, target: list[float]) -> JointTrajectory:
    """One point, 2 s from now: joint_trajectory_controller moves there from the current state."""
    message = JointTrajectory(joint_names=["wrist_flexion", "wrist_deviation"])
    message.points = [JointTrajectoryPoint(positions=target, time_from_start=Duration(sec=2))]
    message.header.stamp = truth.snapshot()[-1].header.stamp  # start now, in this graph's sim time
    return message


@pytest.mark.timeout(420)
def test_two_namespaced_sim_graphs_run_side_by_side_without_crosstalk(launcher, ros_node, tmp_path):
    wrists = {"/left": [0.35, 0.0], "/right": [-0.25, 0.15]}  # rad: each wrist its own target
    graphs, truths, commands = {}, {}, {}
    for namespace in wrists:
        port = tmp_path / namespace.strip("/") / "ttyWRIST"
        port.parent.mkdir()
        graphs[namespace] = launcher.command(
            [str(RUNNER), "sim", f"namespace:={namespace}", f"port:={port}"],
            f"graph{namespace.replace('/', '-')}",
        )
        truths[namespace] = ros_node.collect(JointState, f"{namespace}/sim/ground_truth")
        commands[namespace] = ros_node.collect(TendonCommand, f"{namespace}/wrist/tendon_command")

    def alive():
        for namespace, graph in graphs.items():
            assert graph.alive, f"the {namespace} graph stopped:\n{graph.log()[-3000:]}"
        return True

    for namespace in wrists:
        wait_until(
            lambda n=namespace: (
                alive() and len(truths[n].snapshot()) >= 5 and len(commands[n].snapshot()) >= 5
            ),
            180.0,
            f"the {namespace} wrist's loop running (ground truth and tendon commands)",
        )

    # A second graph on a port already in use refuses to start, naming the port; the first is untouched.
    taken = tmp_path / "left" / "ttyWRIST"
    intruder = launcher.command([str(RUNNER), "sim", "namespace:=/left", f"port:={taken}"], "graph-intruder")
    wait_until(lambda: not intruder.alive, 60.0, "the graph on a taken port to stop")
    assert intruder.popen.returncode == 1, intruder.log()
    assert f"{taken} is the emulated port of a simulated rig still running" in intruder.log()
    assert "Traceback" not in intruder.log()

    # Each wrist's graph sees only its own nodes: one publisher per topic, from its own namespace.
    graph = ros_node.node
    publisher_of = {
        "wrist/tendon_command": "wrist_controller",
        "wrist/controller_state": "wrist_controller",
        "wrist/joint_states": "wrist_sim",
        "wrist/motor_state": "wrist_driver",
        "clock": "wrist_sim",
    }
    for namespace in wrists:
        for topic, node in publisher_of.items():
            publishers = graph.get_publishers_info_by_topic(f"{namespace}/{topic}")
            found = [(p.node_namespace, p.node_name) for p in publishers]
            assert found == [(namespace, node)], f"{namespace}/{topic}: {found}"
        subscribers = graph.get_subscriptions_info_by_topic(f"{namespace}/clock")
        assert {s.node_namespace for s in subscribers} == {namespace}, subscribers
    root = {name for name, _ in graph.get_topic_names_and_types()} - GLOBAL_TOPICS
    assert all(name.startswith(("/left/", "/right/")) for name in root), sorted(root)
    names = {(ns, name) for name, ns in graph.get_node_names_and_namespaces()}
    for namespace in wrists:
        assert {(namespace, node) for node in NODES} <= names, sorted(names)

    # Each wrist goes where its own reference says, and nowhere near the other's.
    for namespace, target in wrists.items():
        reference = ros_node.publisher(JointTrajectory, f"{namespace}/wrist/reference")
        ros_node.wait_for_subscribers(reference, timeout=30.0)
        reference.publish(_move(truths[namespace], target))

    def arrived():
        alive()
        return all(
            np.allclose(truths[n].snapshot()[-1].position, target, atol=np.deg2rad(1.0))
            for n, target in wrists.items()
        )

    wait_until(arrived, 240.0, "both wrists within 1° of their own targets", interval=0.1)

    # Mid-motion (each on its way back to 0), SIGINT stops every node with exit code 0, no traceback.
    for namespace in wrists:
        reference = ros_node.publisher(JointTrajectory, f"{namespace}/wrist/reference")
        reference.publish(_move(truths[namespace], [0.0, 0.0]))
    start = {n: truths[n].snapshot()[-1].position for n in wrists}
    wait_until(
        lambda: (
            alive()
            and all(
                np.abs(np.subtract(truths[n].snapshot()[-1].position, start[n])).max() > np.deg2rad(2.0)
                for n in wrists
            )
        ),
        120.0,
        "both wrists moving back",
        interval=0.05,
    )
    for process in graphs.values():
        process.popen.send_signal(signal.SIGINT)
    for process in graphs.values():
        assert process.stop(timeout=30.0) == 0, process.log()[-4000:]
        log = process.log()
        assert "Traceback" not in log, log[-4000:]
        for node in NODES:
            assert f"graph: {node}: exit code 0" in log, log[-4000:]
