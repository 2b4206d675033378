"""README.md's interface table is the graph's: every topic and service the running sim graph's nodes
publish, subscribe to or offer is in it, and everything in it exists in the graph."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from harness import INSTALL, REPO, wait_until
from sensor_msgs.msg import JointState

RUNNER = INSTALL / "wrist_bringup/lib/wrist_bringup/graph_runner"
NODES = ("wrist_sim", "wrist_driver", "aruco_tracker", "wrist_controller", "wrist_model")
# What rclpy gives every node (parameters, type descriptions, the log, the clock) and the lifecycle's own
# services and events: ROS's interfaces, documented by ROS, not by this project.
INFRASTRUCTURE = re.compile(
    r"^/(rosout|parameter_events)$"
    r"|/(describe_parameters|get_parameter_types|get_parameters|list_parameters|set_parameters"
    r"|set_parameters_atomically|get_type_description)$"
    r"|^/wrist_driver/(get_state|get_available_states|get_available_transitions|get_transition_graph"
    r"|transition_event)$"
)


def readme_names() -> set[str]:
    """The names in the first column of README.md's `| topic / service | type | from → to |` table."""
    lines = (REPO / "README.md").read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("| topic / service |"))
    names = set()
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        names |= set(re.findall(r"`(/[^`]*)`", line.split("|")[1]))
    return names


def test_the_readme_table_is_read():
    names = readme_names()
    assert "/wrist/joint_states" in names and "/wrist_driver/zero" in names and len(names) > 15


@pytest.mark.timeout(300)
def test_the_readme_interface_table_lists_exactly_what_the_sim_graph_has(launcher, ros_node, tmp_path: Path):
    graph = launcher.command([str(RUNNER), "sim", f"port:={tmp_path / 'ttyWRIST'}"], "graph")
    truth = ros_node.collect(JointState, "/sim/ground_truth")
    motors = ros_node.collect(JointState, "/wrist/motor_state")

    def running():
        assert graph.alive, f"the graph stopped:\n{graph.log()[-3000:]}"
        return len(truth.snapshot()) >= 5 and len(motors.snapshot()) >= 5

    wait_until(running, 180.0, "the sim graph's loop running")
    node = ros_node.node
    present: dict[str, set[str]] = {}

    def discovered():
        present.clear()
        known = set(node.get_node_names())
        if not set(NODES) <= known:
            return False
        for name in NODES:
            for kind, query in (
                ("publishes", node.get_publisher_names_and_types_by_node),
                ("subscribes to", node.get_subscriber_names_and_types_by_node),
                ("offers", node.get_service_names_and_types_by_node),
            ):
                for topic, _types in query(name, "/"):
                    if not INFRASTRUCTURE.search(topic):
                        present.setdefault(topic, set()).add(f"{name} {kind}")
        # the last to appear: the lifecycle driver's service and the model's
        return "/wrist_driver/zero" in present and "/wrist_model/compute_statics" in present

    try:
        wait_until(discovered, 60.0, "every node's endpoints discovered", interval=0.1)
    except AssertionError as error:
        known = sorted(node.get_node_names_and_namespaces())
        raise AssertionError(f"{error}: nodes seen {known}; endpoints seen {sorted(present)}") from None
    documented = readme_names()
    missing = {name: sorted(who) for name, who in present.items() if name not in documented}
    assert not missing, f"in the graph, not in README.md's interface table: {missing}"
    absent = sorted(documented - set(present))
    assert not absent, f"in README.md's interface table, not in the running sim graph: {absent}"
