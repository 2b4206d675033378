"""Issue 11, finding 1: one description of the wrist (wrist_model's config/wrist.yaml), and graphs whose nodes
provably agree with it.

The graphs are started as ``graph_runner`` starts them (the shipped graph files and their params files) and
every node's parameters are read back through its parameter services: what is in force, not what a file
says. The driver's mapping must equal what ``wrist_model.transmission`` derives from wrist.yaml to the
last digit (and type), and every node's ``wrist_config`` must name that same file. Before, the rig graph's
driver ran on wrist_driver.yaml's own 6 mm spool, 0.1 m zero lengths and inextensible tendons.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from harness import INSTALL, wait_until
from rcl_interfaces.srv import GetParameters, ListParameters
from rclpy.parameter import parameter_value_to_python

from wrist_model.description import default_config_path
from wrist_model.plant import scale_config
from wrist_model.transmission import load_rig_transmission, rig_transmission
from wrist_model.wrist import WristModel
from wrist_sim.rig import RigConfig, SimulatedRig

RUNNER = INSTALL / "wrist_bringup/lib/wrist_bringup/graph_runner"
RIG_NODES = ("wrist_driver", "aruco_tracker", "wrist_controller", "wrist_model")


def call(probe, process, srv_type, name: str, request, deadline: float = 60.0):
    """A service call, asked again if DDS lost the request or its answer while the two ends were still
    discovering each other (the calls here only read, so asking twice is harmless)."""
    give_up = time.monotonic() + deadline
    while True:
        try:
            return probe.call(srv_type, name, request, timeout=10.0)
        except AssertionError:
            if not process.alive:
                raise AssertionError(f"the graph stopped:\n{process.log()[-3000:]}") from None
            if time.monotonic() > give_up:
                raise


def parameters(probe, process, node: str, names: list[str] | None = None) -> dict:
    """Every parameter of ``node`` (or ``names``) as the node holds it now, as Python values."""
    if names is None:
        listed = call(probe, process, ListParameters, f"/{node}/list_parameters", ListParameters.Request())
        names = list(listed.result.names)
    got = call(probe, process, GetParameters, f"/{node}/get_parameters", GetParameters.Request(names=names))
    return {name: parameter_value_to_python(value) for name, value in zip(names, got.values, strict=True)}


def typed(values: dict) -> dict:
    """Values with their types, so that 1600 and 1600.0, or a list and a tuple, differ."""
    return {
        name: (
            type(value).__name__,
            [(type(v).__name__, v) for v in value] if isinstance(value, list) else value,
        )
        for name, value in values.items()
    }


def resolved(wrist_config: str) -> Path:
    return Path(wrist_config).resolve() if wrist_config else default_config_path().resolve()


def driver_status(diagnostics) -> dict | None:
    for array in reversed(diagnostics.snapshot()):
        for status in array.status:
            if status.name.startswith("wrist_driver"):
                return {kv.key: kv.value for kv in status.values}
    return None


@pytest.mark.timeout(240)
def test_every_node_of_the_rig_graph_agrees_with_the_wrist_description(launcher, ros_node, tmp_path):
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    # As an operator starts it; the driver stays unconfigured (its port is nobody's), the camera is absent.
    graph = launcher.command([str(RUNNER), "rig", f"port:={tmp_path / 'ttyWRIST'}"], "graph")
    for node in RIG_NODES:
        ros_node.wait_for_node(node, timeout=120.0, process=graph)
    description = default_config_path().resolve()
    transmission = load_rig_transmission(description)
    every = {node: parameters(ros_node, graph, node) for node in RIG_NODES}

    driver = every["wrist_driver"]
    assert typed({name: driver[name] for name in transmission}) == typed(transmission)
    for node, values in every.items():  # each reads the wrist from the same file
        assert "wrist_config" in values, f"{node} has no wrist_config"
        assert resolved(values["wrist_config"]) == description, node
    # The controller's tension bounds are its own: they must stay within what the driver lets through.
    controller = every["wrist_controller"]
    assert controller["max_tension"] <= driver["motor_torque"] / driver["spool_radius"]
    assert controller["min_tension"] >= 0.0

    # The driver says where its mapping comes from, and that nothing overrides it.
    wait_until(
        lambda: f"tendon↔motor mapping from the wrist description {description}" in graph.log(),
        30.0,
        "the driver's line naming the description",
    )
    assert "disagrees with the wrist description" not in graph.log()
    status = wait_until(lambda: driver_status(diagnostics), 30.0, "the driver's /diagnostics")
    assert (status["wrist_config"], status["mapping_overrides"]) == (str(description), "")


@pytest.mark.timeout(300)
def test_the_sim_graph_s_driver_describes_the_nominal_rig_whatever_its_plant(launcher, ros_node, tmp_path):
    """The sim runs softer springs than the description (a mismatched plant); the driver's mapping is still
    the nominal wrist's, the one SimulatedRig.driver_mapping() gives, as the real rig's driver would be."""
    link = tmp_path / "ttyWRIST"
    graph = launcher.command(
        [str(RUNNER), "sim", f"port:={link}", "--set", "wrist_sim.spring_rate_factor=0.8"], "graph"
    )
    for node in ("wrist_sim", "wrist_driver"):
        ros_node.wait_for_node(node, timeout=120.0, process=graph)
    sim = parameters(ros_node, graph, "wrist_sim", ["wrist_config", "spring_rate_factor", "link_path"])
    assert sim["spring_rate_factor"] == 0.8
    rig = SimulatedRig(
        RigConfig(
            link_path=str(tmp_path / "unused"),
            wrist_config=sim["wrist_config"] or None,
            mismatch={"springs.rate": sim["spring_rate_factor"]},
        )
    )
    expected = rig.driver_mapping()
    driver = parameters(ros_node, graph, "wrist_driver", [*expected, "wrist_config", "port"])
    assert typed({name: driver[name] for name in expected}) == typed(expected)
    assert resolved(driver["wrist_config"]) == resolved(sim["wrist_config"])
    assert driver["port"] == sim["link_path"] == str(link)
    # The test has teeth: the mismatched plant's own zero is elsewhere.
    softer = rig_transmission(WristModel(scale_config(rig.nominal_model.config, {"springs.rate": 0.8})))
    assert softer["zero_lengths"] != driver["zero_lengths"]


def test_an_override_of_the_description_wins_and_is_named(launch_node, ros_node, tmp_path):
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    process = launch_node(
        "wrist_driver", "driver_node", parameters={"port": str(tmp_path / "tty"), "spool_radius": 0.006}
    )
    ros_node.wait_for_node("wrist_driver", timeout=30.0, process=process)
    transmission = load_rig_transmission()
    effective = parameters(ros_node, process, "wrist_driver", list(transmission))
    assert effective == {**transmission, "spool_radius": 0.006}
    warning = wait_until(
        lambda: next((x for x in process.log().splitlines() if "[WARN]" in x and "spool_radius" in x), None),
        30.0,
        "the WARN naming the override",
    )
    assert "0.006 m" in warning and "0.008 m" in warning and "motors.spool_radius" in warning
    assert sum("disagrees with the wrist description" in x for x in process.log().splitlines()) == 1
    status = wait_until(lambda: driver_status(diagnostics), 30.0, "the driver's /diagnostics")
    assert status["mapping_overrides"] == "spool_radius=0.006 (wrist.yaml: 0.008)"
