"""The five node executables exist, start on sim time, join the graph and stop cleanly on SIGINT within 2 s
(issue 11; a first start, with the kernels still compiling, is tests/test_cold_start.py)."""

from __future__ import annotations

import pytest

NODES = [
    ("wrist_model", "model_node"),
    ("wrist_control", "controller_node"),
    ("wrist_driver", "driver_node"),
    ("aruco_tracker", "tracker_node"),
    ("wrist_sim", "sim_node"),
]


@pytest.mark.parametrize(("package", "executable"), NODES, ids=[e for _, e in NODES])
def test_node_starts_and_stops_cleanly_on_sim_time(package, executable, launch_node, ros_node, tmp_path):
    name = f"probe_{executable}"
    parameters = {"use_sim_time": True}
    if executable == "sim_node":  # its emulated serial port, private to this test
        parameters["link_path"] = str(tmp_path / "ttyWRIST")
    process = launch_node(package, executable, parameters=parameters, name=name)
    ros_node.wait_for_node(name, timeout=30.0, process=process)
    assert process.alive, process.log()
    assert process.stop(timeout=2.0) == 0, process.log()  # SIGKILL after 2 s would give -9
    assert "Traceback" not in process.log()
