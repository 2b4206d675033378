"""Issue 11, finding 2: every node changes its parameters by one protocol (wrist_parameters), tested through
the parameter services. A value in range alone but impossible with another one (``ros2 param set`` of a
cross-invalid value) is refused with the reason, naming both; the node lives, ``get_parameters`` shows the
old values and the node still works. A batch that is only valid together (set_parameters_atomically) is
accepted and in force.

(``set_parameters`` of several parameters is, as rclpy implements it, one change per parameter: a batch that
only works whole goes through ``set_parameters_atomically``.)
"""

from __future__ import annotations

from pathlib import Path

import pytest
from harness import wait_until

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from lifecycle_msgs.msg import Transition  # noqa: E402
from rcl_interfaces.srv import GetParameters, SetParameters, SetParametersAtomically  # noqa: E402
from rclpy.parameter import Parameter, parameter_value_to_python  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_srvs.srv import SetBool  # noqa: E402
from test_controller_node import _feed  # noqa: E402
from test_driver_node import TENDONS, Driver  # noqa: E402
from test_tracker_node import DEVIATION, FLEXION, Camera, image_message, publish_until  # noqa: E402

from aruco_tracker.layout import default_layout_path, load_layout  # noqa: E402
from aruco_tracker.renderer import MarkerRenderer  # noqa: E402
from wrist_driver.emulator import DeviceEmulator  # noqa: E402
from wrist_interfaces.msg import TendonCommand  # noqa: E402
from wrist_interfaces.srv import ComputeDynamics, ComputeStatics  # noqa: E402
from wrist_model.description import default_config_path  # noqa: E402


def set_each(probe, node: str, **values):
    """``ros2 param set`` of each value (one change per parameter); the results, in order."""
    request = SetParameters.Request(
        parameters=[Parameter(n, value=v).to_parameter_msg() for n, v in values.items()]
    )
    return probe.call(SetParameters, f"/{node}/set_parameters", request, timeout=30.0).results


def set_together(probe, node: str, **values):
    """All of ``values`` as one change (set_parameters_atomically); its result."""
    request = SetParametersAtomically.Request(
        parameters=[Parameter(n, value=v).to_parameter_msg() for n, v in values.items()]
    )
    return probe.call(
        SetParametersAtomically, f"/{node}/set_parameters_atomically", request, timeout=30.0
    ).result


def get(probe, node: str, *names: str) -> list:
    response = probe.call(
        GetParameters, f"/{node}/get_parameters", GetParameters.Request(names=list(names)), 30.0
    )
    return [parameter_value_to_python(value) for value in response.values]


def refused(result, *names: str) -> str:
    assert not result.successful, "the change was accepted"
    for name in names:
        assert name in result.reason, f"{name!r} not named in the reason: {result.reason}"
    return result.reason


def diagnostic_values(collector, prefix: str) -> dict[str, str] | None:
    for array in reversed(collector.snapshot()):
        for status in array.status:
            if status.name.startswith(prefix):
                return {kv.key: kv.value for kv in status.values}
    return None


def test_controller_refuses_a_cross_invalid_tension_and_takes_a_batch_that_is_valid_together(
    launch_node, ros_node
):
    process = launch_node("wrist_control", "controller_node")
    commands = ros_node.collect(TendonCommand, "/wrist/tendon_command")
    feedback = ros_node.publisher(JointState, "/wrist/joint_states")
    (result,) = set_each(ros_node, "wrist_controller", min_tension=42.0)
    assert (
        refused(result, "min_tension", "max_tension")
        == "min_tension (42.0 N) must be below max_tension (40.0 N)"
    )
    # Beyond what the wrist description's motors can hold: the driver would refuse every command.
    (result,) = set_each(ros_node, "wrist_controller", max_tension=60.0)
    refused(result, "max_tension", "wrist_config", "43.75 N")
    assert process.alive
    assert get(ros_node, "wrist_controller", "min_tension", "max_tension") == [2.0, 40.0]
    ros_node.wait_for_subscribers(feedback, timeout=30.0)
    _feed(ros_node, feedback, commands, "a tendon command after the refusals")
    assert all(2.0 - 1e-9 <= t <= 40.0 + 1e-9 for t in commands.snapshot()[-1].tensions)

    # 42 N alone is above max_tension 40 N; with max_tension 43 N in the same change it is fine.
    result = set_together(ros_node, "wrist_controller", min_tension=42.0, max_tension=43.0)
    assert result.successful, result.reason
    assert get(ros_node, "wrist_controller", "min_tension", "max_tension") == [42.0, 43.0]

    def within(message) -> bool:
        return bool(message.tensions) and all(42.0 - 1e-9 <= t <= 43.0 + 1e-9 for t in message.tensions)

    _feed(ros_node, feedback, commands, "tensions within the new bounds", predicate=within)
    assert process.alive


@pytest.fixture(scope="module")
def renderer() -> MarkerRenderer:
    return MarkerRenderer(load_layout(default_layout_path()))


def test_tracker_refuses_a_window_min_above_its_max_and_takes_a_batch_that_is_valid_together(
    launch_node, ros_node, renderer
):
    process = launch_node("aruco_tracker", "tracker_node")
    camera = Camera(ros_node, renderer)
    joint_states = ros_node.collect(JointState, "/wrist/joint_states")
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    (result,) = set_each(ros_node, "aruco_tracker", adaptive_threshold_window_min=9)
    assert refused(result, "adaptive_threshold_window_min", "adaptive_threshold_window_max") == (
        "adaptive_threshold_window_min (9 px) must be at most adaptive_threshold_window_max (7 px)"
    )
    assert process.alive
    names = ("adaptive_threshold_window_min", "adaptive_threshold_window_max", "wrist_limit")
    assert get(ros_node, "aruco_tracker", *names) == [7, 7, 0.872665]
    pixels = renderer.render(FLEXION, DEVIATION)
    publish_until(
        camera,
        lambda: image_message(pixels, "mono8", camera.next_stamp()),
        lambda: bool(joint_states.snapshot()),
        "a joint state after the refusal",
    )

    # A window of 9..11 px, and a range of 0.1 + 0.05 rad that the rendered 20 deg flexion is beyond.
    result = set_together(
        ros_node,
        "aruco_tracker",
        adaptive_threshold_window_min=9,
        adaptive_threshold_window_max=11,
        wrist_limit=0.1,
        range_margin=0.05,
    )
    assert result.successful, result.reason
    assert get(ros_node, "aruco_tracker", *names) == [9, 11, 0.1]

    def rejected_for_range() -> bool:
        values = diagnostic_values(diagnostics, "aruco_tracker")
        return values is not None and int(values.get("rejected_range", "0")) > 0

    publish_until(
        camera,
        lambda: image_message(pixels, "mono8", camera.next_stamp()),
        rejected_for_range,
        "frames beyond the new wrist_limit rejected (rejected_range on /diagnostics)",
    )
    assert process.alive


@pytest.fixture
def emulator():
    with DeviceEmulator(seed=4) as device:
        yield device


def test_driver_refuses_a_cross_invalid_travel_and_takes_a_batch_that_is_valid_together(
    launch_node, ros_node, emulator
):
    driver = Driver(launch_node, ros_node, emulator.port)
    (result,) = set_each(ros_node, "wrist_driver", travel_min=9.5)
    assert refused(result, "travel_min", "travel_max") == (
        "travel_min (9.5 rad) must be below travel_max (9.42477796 rad)"
    )
    # No single change from the defaults breaks this one: 0.5 s is below the 4 s handshake, then 0.4 s is not.
    first, second = set_each(ros_node, "wrist_driver", reply_timeout=0.5, handshake_timeout=0.4)
    assert first.successful, first.reason
    refused(second, "reply_timeout", "handshake_timeout")
    (result,) = set_each(ros_node, "wrist_driver", zero_lengths=[0.1, 0.1, 0.1])
    refused(result, "zero_lengths", "motor_tendons")
    assert driver.process.alive
    names = ("travel_min", "travel_max", "reply_timeout", "handshake_timeout", "zero_lengths")
    assert get(ros_node, "wrist_driver", *names) == [-9.42477796, 9.42477796, 0.5, 4.0, [0.1] * 4]

    # 9.5 rad alone is above travel_max; with travel_max 12 rad in the same change it is fine. Read at
    # configure: a command at the zero (spool angle 0) is then outside the travel.
    result = set_together(ros_node, "wrist_driver", travel_min=9.5, travel_max=12.0)
    assert result.successful, result.reason
    assert get(ros_node, "wrist_driver", "travel_min", "travel_max") == [9.5, 12.0]
    driver.activate()

    def refused_for_travel() -> bool:
        driver.send([0.1] * len(TENDONS))
        return int(driver.value("refused_travel") or 0) > 0

    wait_until(refused_for_travel, 20.0, "a command at the zero refused for its travel", interval=0.05)
    assert "[9.5000, 12.0000] rad" in driver.value("last_refusal")
    # Configured: the [configure] parameters are refused whatever their value.
    (result,) = set_each(ros_node, "wrist_driver", travel_min=-9.0)
    refused(result, "travel_min", "cleanup first")
    assert driver.transition(Transition.TRANSITION_DEACTIVATE) and driver.process.alive


def _stiffer_spools(tmp_path: Path) -> Path:
    """wrist.yaml with 4 mm spools: the motors' stall tension is 0.35 N m / 4 mm = 87.5 N."""
    text = default_config_path().read_text()
    assert "spool_radius: 0.008" in text
    path = tmp_path / "wrist_4mm.yaml"
    path.write_text(text.replace("spool_radius: 0.008", "spool_radius: 0.004"))
    return path


def test_model_refuses_a_tension_bound_its_motors_cannot_give_and_takes_one_with_its_description(
    launch_node, ros_node, tmp_path
):
    process = launch_node("wrist_model", "model_node")
    ros_node.wait_for_node("wrist_model", timeout=60.0, process=process)
    (result,) = set_each(ros_node, "wrist_model", max_tension=80.0)
    refused(result, "max_tension", "wrist_config", "43.75 N")
    (result,) = set_each(ros_node, "wrist_model", max_tension=1.0)  # below the 2 N pretension
    refused(result, "max_tension", "pretension", "wrist_config")
    assert process.alive
    assert get(ros_node, "wrist_model", "max_tension", "wrist_config") == [0.0, ""]
    statics = ComputeStatics.Request(tensions=[2.0, 15.0, 2.0, 2.0, 15.0], payload_mass=0.2)
    answer = ros_node.call(ComputeStatics, "/wrist_model/compute_statics", statics, timeout=30.0)
    assert answer.success, answer.message
    strong = ComputeDynamics.Request(q=[0.0] * 7, qd=[0.0] * 7, tensions=[2.0, 60.0, 2.0, 2.0, 60.0])
    answer = ros_node.call(ComputeDynamics, "/wrist_model/compute_dynamics", strong, timeout=30.0)
    assert not answer.success and "exceeds 43.75 N" in answer.message

    # 80 N alone is beyond wrist.yaml's 43.75 N stall; with a description of 4 mm spools (87.5 N) it is fine.
    stiffer = str(_stiffer_spools(tmp_path))
    result = set_together(ros_node, "wrist_model", wrist_config=stiffer, max_tension=80.0)
    assert result.successful, result.reason
    assert get(ros_node, "wrist_model", "max_tension", "wrist_config") == [80.0, stiffer]
    answer = ros_node.call(ComputeDynamics, "/wrist_model/compute_dynamics", strong, timeout=30.0)
    assert answer.success, answer.message
    stronger = ComputeDynamics.Request(q=[0.0] * 7, qd=[0.0] * 7, tensions=[2.0, 85.0, 2.0, 2.0, 2.0])
    answer = ros_node.call(ComputeDynamics, "/wrist_model/compute_dynamics", stronger, timeout=30.0)
    assert not answer.success and "exceeds 80 N" in answer.message
    assert process.alive


def test_sim_refuses_a_resend_period_beyond_its_deadline_and_takes_a_batch_that_is_valid_together(
    launch_node, ros_node, tmp_path
):
    process = launch_node("wrist_sim", "sim_node", parameters={"link_path": str(tmp_path / "ttyWRIST")})
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    ros_node.wait_for_node("wrist_sim", timeout=60.0, process=process)
    (result,) = set_each(ros_node, "wrist_sim", resend_period=20.0)
    assert refused(result, "resend_period", "lockstep_timeout") == (
        "resend_period (20.0 s) must be below lockstep_timeout (10.0 s)"
    )
    assert process.alive
    names = ("resend_period", "lockstep_timeout", "real_time_factor")
    assert get(ros_node, "wrist_sim", *names) == [0.5, 10.0, 1.0]
    answer = ros_node.call(SetBool, "/wrist_sim/pause", SetBool.Request(data=False), timeout=30.0)
    assert answer.success and answer.message == "running"

    # 20 s alone is beyond lockstep_timeout 10 s; with lockstep_timeout 30 s in the same change it is fine.
    result = set_together(
        ros_node, "wrist_sim", resend_period=20.0, lockstep_timeout=30.0, real_time_factor=2.0
    )
    assert result.successful, result.reason
    assert get(ros_node, "wrist_sim", *names) == [20.0, 30.0, 2.0]

    def in_force() -> bool:
        values = diagnostic_values(diagnostics, "wrist_sim")
        return values is not None and (
            values["resend_period_s"],
            values["lockstep_timeout_s"],
            values["real_time_factor_target"],
        ) == ("20", "30", "2")

    wait_until(in_force, 30.0, "the new pacing and deadlines on /diagnostics")
    assert process.alive
