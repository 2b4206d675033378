"""What the model node publishes, computed without ROS: the markers' geometry (``markers``), the diagnostics
report (``diagnostics``) and the max_tension rule (``service.tension_problem``)."""

import numpy as np
import pytest

from wrist_model import WristModel, se3
from wrist_model.diagnostics import Level, service_report
from wrist_model.markers import CYLINDER, LINE_STRIP, quaternion, wrist_geometry, wrist_shapes
from wrist_model.service import ModelService, tension_problem


@pytest.fixture(scope="module")
def wrist():
    return WristModel.from_yaml()


def test_the_markers_are_the_discs_the_backbone_and_the_tendons_of_the_configuration(wrist):
    q = wrist.statics(wrist.motor_tensions([2.0, 15.0, 2.0, 15.0], 2.0))
    geometry = wrist_geometry(wrist, q)
    shapes = wrist_shapes(geometry, 0.05, 0.005)
    by_kind = {ns: [s for s in shapes if s.namespace == ns] for ns in ("discs", "backbone", "tendons")}
    assert [len(v) for v in by_kind.values()] == [5, 1, 5] and len(shapes) == 11
    discs = by_kind["discs"]
    assert [d.id for d in discs] == [0, 1, 2, 3, 4] and {d.kind for d in discs} == {CYLINDER}
    assert all(d.scale == (0.1, 0.1, 0.005) for d in discs)  # diameter 2 r, height the disc thickness
    np.testing.assert_array_equal(np.stack([d.pose for d in discs]), wrist.disc_poses(q))
    (backbone,) = by_kind["backbone"]
    assert backbone.kind == LINE_STRIP and backbone.scale[0] > 0.0
    np.testing.assert_allclose(backbone.points[-1], wrist.pose(q, 1.0)[:3, 3], atol=1e-15)
    np.testing.assert_array_equal(backbone.pose, np.eye(4))  # a line strip's points carry its pose
    # each tendon ends at its hole in disc 5: at the spring radius off the axis (tendon 3 on it)
    tip = wrist.pose(q, 1.0)
    radius = wrist.config["springs"]["peripheral_radius"]
    ends = [np.linalg.norm(tip[:3, :3].T @ (t.points[-1] - tip[:3, 3])) for t in by_kind["tendons"]]
    np.testing.assert_allclose(ends, [radius, radius, 0.0, radius, radius], atol=1e-12)
    assert all(t.kind == LINE_STRIP and t.points.shape == backbone.points.shape for t in by_kind["tendons"])


def test_no_geometry_for_a_configuration_that_is_not_finite(wrist):
    assert wrist_geometry(wrist, np.full(wrist.n_dof, np.nan)) is None
    with np.errstate(all="ignore"):
        assert wrist_geometry(wrist, np.full(wrist.n_dof, 1e300)) is None  # the poses overflow


@pytest.mark.parametrize("omega", [(0.0, 0.0, 0.0), (0.0, 0.0, 0.7), (0.3, -1.2, 0.4), (0.0, 3.0, 0.0)])
def test_the_quaternion_is_the_rotation(omega):
    omega = np.array(omega)
    w, x, y, z = quaternion(se3.exp_se3(np.concatenate([omega, np.zeros(3)]))[:3, :3])
    angle = np.linalg.norm(omega)
    assert np.hypot(w, np.linalg.norm([x, y, z])) == pytest.approx(1.0)
    assert w == pytest.approx(np.cos(angle / 2))
    np.testing.assert_allclose([x, y, z], omega / max(angle, 1e-300) * np.sin(angle / 2), atol=1e-15)


def test_the_report_is_ok_until_a_request_is_refused_then_warns_with_the_reason(wrist):
    service = ModelService(wrist)
    report = service_report(service.stats_snapshot(), service.limits, wrist.n_dof)
    assert (report.level, report.message) == (Level.OK, "ready")
    values = dict(report.values)
    assert values["n_dof"] == "7" and values["statics_refused"] == "0" and values["last_statics_ms"] == "nan"
    assert float(values["max_tension_N"]) == pytest.approx(43.75) and values["max_payload_kg"] == "1.0"
    assert service.compute_dynamics([0.0] * 7, [0.0] * 7, [1.0] * 5).success
    assert not service.compute_statics([1.0] * 5, -1.0).success
    report = service_report(service.stats_snapshot(), service.limits, wrist.n_dof)
    assert report.level == Level.WARN
    assert report.message.startswith("ready; 1 request(s) refused, last: compute_statics: payload_mass")
    values = dict(report.values)
    assert (values["dynamics_calls"], values["statics_calls"], values["statics_refused"]) == ("1", "1", "1")
    assert float(values["last_dynamics_ms"]) > 0.0


@pytest.mark.parametrize(
    ("limit", "fits"), [(0.0, True), (20.0, True), (43.7, True), (2.0, False), (50.0, False)]
)
def test_max_tension_must_lie_between_the_pretension_and_the_stall_tension(wrist, limit, fits):
    found = tension_problem(wrist, {"max_tension": limit, "wrist_config": ""})
    if fits:
        assert found is None
    else:
        assert found.startswith(
            f"max_tension ({limit} N) must be above the pretension (2 N, motors.pretension)"
        )
        assert "at most the stall tension (43.75 N, motors.max_torque / motors.spool_radius)" in found
