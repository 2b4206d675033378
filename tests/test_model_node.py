"""The model node over ROS: both services answer, bad requests are refused with a reason and counted,
markers and diagnostics are published, and the node survives all of it."""

from __future__ import annotations

import math
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from visualization_msgs.msg import MarkerArray

from wrist_interfaces.srv import ComputeDynamics, ComputeStatics

N_DOF = 7  # the default wrist (config/wrist.yaml): kx, ky of order 2 and nz of order 0


@pytest.fixture
def model_node(launch_node, ros_node):
    process = launch_node("wrist_model", "model_node", parameters={"markers_period": 0.1})
    ros_node.wait_for_node("wrist_model", timeout=30.0, process=process)
    return process


def _dynamics_request(q=None, qd=None, tensions=None):
    request = ComputeDynamics.Request()
    request.q = [0.0] * N_DOF if q is None else q
    request.qd = [0.0] * N_DOF if qd is None else qd
    request.tensions = [1.0] * 5 if tensions is None else tensions
    return request


def test_compute_dynamics_returns_row_major_matrices(model_node, ros_node):
    response = ros_node.call(
        ComputeDynamics, "/wrist_model/compute_dynamics", _dynamics_request(), timeout=20.0
    )
    assert response.success, response.message
    assert response.n_dof == N_DOF
    assert (response.mass.rows, response.mass.cols) == (N_DOF, N_DOF)
    assert len(response.mass.data) == N_DOF * N_DOF
    assert (response.actuation.rows, response.actuation.cols) == (N_DOF, 5)
    assert len(response.tendon_lengths) == 5
    assert response.tip_pose.position.z == pytest.approx(0.1, rel=0.1)


def test_compute_statics_flexes_the_wrist_with_the_flexor_pair(model_node, ros_node):
    request = ComputeStatics.Request(tensions=[2.0, 15.0, 2.0, 2.0, 15.0], payload_mass=0.2)
    response = ros_node.call(ComputeStatics, "/wrist_model/compute_statics", request, timeout=20.0)
    assert response.success, response.message
    assert response.wrist_flexion > math.radians(5)
    assert abs(response.wrist_deviation) < 1e-9
    assert len(response.q) == N_DOF


@pytest.mark.parametrize(
    ("request_kwargs", "reason"),
    [
        ({"q": [0.0] * 3}, "q must have 7 values"),
        ({"tensions": [1.0, float("nan"), 1.0, 1.0, 1.0]}, "finite"),
        ({"tensions": [1.0, -2.0, 1.0, 1.0, 1.0]}, "tendons only pull"),
    ],
)
def test_bad_dynamics_request_gets_success_false_and_the_node_lives(
    model_node, ros_node, request_kwargs, reason
):
    response = ros_node.call(
        ComputeDynamics, "/wrist_model/compute_dynamics", _dynamics_request(**request_kwargs), timeout=20.0
    )
    assert not response.success
    assert reason in response.message
    good = ros_node.call(ComputeDynamics, "/wrist_model/compute_dynamics", _dynamics_request(), timeout=20.0)
    assert good.success and model_node.alive


def test_refusals_are_counted_in_diagnostics(model_node, ros_node):
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    request = ComputeStatics.Request(tensions=[1.0] * 5, payload_mass=-1.0)
    response = ros_node.call(ComputeStatics, "/wrist_model/compute_statics", request, timeout=20.0)
    assert not response.success and "payload_mass" in response.message

    def counted(message):
        return any(
            kv.key == "statics_refused" and kv.value == "1"
            for status in message.status
            if status.name.startswith("wrist_model")
            for kv in status.values
        )

    diagnostics.wait_for(1, timeout=10.0, predicate=counted)


def test_markers_show_five_discs_backbone_and_five_tendons(model_node, ros_node):
    markers = ros_node.collect(MarkerArray, "/wrist_model/markers")
    message = markers.wait_for(1, timeout=10.0)[0]
    namespaces = [m.ns for m in message.markers]
    assert namespaces.count("discs") == 5
    assert namespaces.count("backbone") == 1
    assert namespaces.count("tendons") == 5
    assert all(m.header.frame_id == "wrist_base" for m in message.markers)


def test_unloadable_wrist_config_stops_the_node_with_a_reason(launch_node, tmp_path):
    broken = tmp_path / "wrist.yaml"
    broken.write_text("geometry: {n_discs: 5}\n")
    process = launch_node("wrist_model", "model_node", parameters={"wrist_config": str(broken)})
    assert process.popen.wait(timeout=30) == 1
    assert "missing key" in process.log() and "Traceback" not in process.log()


def test_run_time_wrist_config_change_to_a_bad_file_is_refused(model_node, ros_node, tmp_path):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    value = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=str(tmp_path / "missing.yaml"))
    request = SetParameters.Request(parameters=[Parameter(name="wrist_config", value=value)])
    response = ros_node.call(SetParameters, "/wrist_model/set_parameters", request, timeout=20.0)
    assert not response.results[0].successful
    assert "wrist_config" in response.results[0].reason
    assert model_node.alive


def _ready_client(ros_node, srv_type, name, qos=None, warm_up=None):
    """A client whose service is offered; with ``warm_up`` (a request), one that has had an answer.

    ``service_is_ready`` says the request reaches the service; a reply is lost while the service has not yet
    matched the client's reply reader. A first request answered proves the way back.
    """
    from harness import wait_until

    client = ros_node.node.create_client(srv_type, name, **({"qos_profile": qos} if qos else {}))
    wait_until(client.service_is_ready, 20.0, f"service {name}")
    deadline = time.monotonic() + 30.0
    while warm_up is not None:
        future = client.call_async(warm_up)
        attempt = time.monotonic() + 2.0
        while not future.done() and time.monotonic() < attempt:
            time.sleep(0.01)
        if future.done():
            break
        client.remove_pending_request(future)
        assert time.monotonic() < deadline, f"no answer from {name} within 30 s"
    return client


def _timed_call(ros_node, srv_type, name, request, timeout=20.0):
    """(response, seconds from sending the request to its answer), the service already offered."""
    from harness import wait_until

    client = _ready_client(ros_node, srv_type, name)
    try:
        start = time.monotonic()
        future = client.call_async(request)
        wait_until(future.done, timeout, f"the response of {name}")
        return future.result(), time.monotonic() - start
    finally:
        ros_node.node.destroy_client(client)


def _finite_points(message: MarkerArray) -> bool:
    values = []
    for m in message.markers:
        values += [m.pose.position.x, m.pose.position.y, m.pose.position.z, m.pose.orientation.w]
        values += [v for p in m.points for v in (p.x, p.y, p.z)]
    return all(math.isfinite(v) for v in values)


@pytest.mark.parametrize("field", ["q", "qd", "tensions", "all"])
def test_1e300_inputs_get_success_false_with_a_reason_and_the_markers_stay_finite(
    model_node, ros_node, field
):
    markers = ros_node.collect(MarkerArray, "/wrist_model/markers")
    huge = {"q": [1e300] * N_DOF, "qd": [1e300] * N_DOF, "tensions": [1e300] * 5}
    kwargs = huge if field == "all" else {field: huge[field]}
    response, _ = _timed_call(
        ros_node, ComputeDynamics, "/wrist_model/compute_dynamics", _dynamics_request(**kwargs)
    )
    assert not response.success
    expected = {"q": "q is outside the wrist's domain", "qd": "qd is outside", "tensions": "stall tension"}
    assert expected["q" if field == "all" else field] in response.message
    assert len(response.mass.data) == 0 and len(response.tendon_lengths) == 0  # no numbers to misread
    seen = len(markers.snapshot())
    later = markers.wait_for(seen + 3, timeout=10.0)  # markers published after the refusal
    assert all(_finite_points(m) for m in later)
    good = ros_node.call(ComputeDynamics, "/wrist_model/compute_dynamics", _dynamics_request(), timeout=20.0)
    assert good.success and model_node.alive


def test_a_huge_payload_is_refused_quickly_and_the_node_keeps_answering(model_node, ros_node):
    request = ComputeStatics.Request(tensions=[2.0] * 5, payload_mass=1e6)
    response, seconds = _timed_call(ros_node, ComputeStatics, "/wrist_model/compute_statics", request)
    assert not response.success
    assert "payload_mass" in response.message and "exceeds" in response.message
    assert seconds < 1.0, f"the refusal took {seconds:.2f} s"  # it computed nothing (6.4 s before)
    good, seconds = _timed_call(
        ros_node, ComputeDynamics, "/wrist_model/compute_dynamics", _dynamics_request()
    )
    assert good.success and seconds < 1.0


def test_200_concurrent_calls_are_all_answered(model_node, ros_node):
    """20 clients send 10 requests each at once, 200 in flight at the node: dynamics and statics, good and
    refused. Every one gets its answer (a result or a reason) in time. The clients keep 100 samples (rclpy's
    default 10 is exactly the burst: on a loaded machine a reply beyond it was lost in the client)."""
    from harness import wait_until
    from rclpy.qos import QoSProfile

    deep = QoSProfile(depth=100)

    good_dynamics = _dynamics_request()
    bad_dynamics = _dynamics_request(q=[1e300] * N_DOF)
    good_statics = ComputeStatics.Request(tensions=[2.0, 15.0, 2.0, 2.0, 15.0], payload_mass=0.2)
    bad_statics = ComputeStatics.Request(tensions=[2.0] * 5, payload_mass=1e6)
    plan = []  # (client, request, expected success)
    for k in range(20):
        if k % 4 == 3:
            client = _ready_client(
                ros_node, ComputeStatics, "/wrist_model/compute_statics", deep, warm_up=bad_statics
            )
            plan += [(client, good_statics if i % 2 else bad_statics, bool(i % 2)) for i in range(10)]
        else:
            client = _ready_client(
                ros_node, ComputeDynamics, "/wrist_model/compute_dynamics", deep, warm_up=bad_dynamics
            )
            plan += [(client, good_dynamics if i % 3 else bad_dynamics, bool(i % 3)) for i in range(10)]
    start = time.monotonic()
    futures = [client.call_async(request) for client, request, _ in plan]
    deadline = 30.0
    try:
        wait_until(lambda: all(f.done() for f in futures), deadline, "200 answers")
    except AssertionError:
        answered = sum(f.done() for f in futures)
        raise AssertionError(f"only {answered} of 200 concurrent calls answered in {deadline} s") from None
    elapsed = time.monotonic() - start
    print(f"200 concurrent calls answered in {elapsed:.2f} s")
    for future, (_, _, expected) in zip(futures, plan, strict=True):
        response = future.result()
        assert response.success == expected, response.message
        assert response.success or response.message
    assert model_node.alive


def test_the_payload_bound_is_a_parameter(model_node, ros_node):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    request = ComputeStatics.Request(tensions=[2.0] * 5, payload_mass=1.5)
    refused = ros_node.call(ComputeStatics, "/wrist_model/compute_statics", request, timeout=20.0)
    assert not refused.success and "exceeds 1 kg" in refused.message
    value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=2.0)
    change = SetParameters.Request(parameters=[Parameter(name="max_payload_mass", value=value)])
    result = ros_node.call(SetParameters, "/wrist_model/set_parameters", change, timeout=20.0)
    assert result.results[0].successful, result.results[0].reason
    answered = ros_node.call(ComputeStatics, "/wrist_model/compute_statics", request, timeout=20.0)
    assert answered.success, answered.message  # upright, symmetric tensions: it just sinks a little
