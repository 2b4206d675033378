"""The model service core: answers, refusals with reasons, counters (no ROS)."""

import numpy as np
import pytest

from wrist_model import WristModel
from wrist_model.service import ModelService


@pytest.fixture(scope="module")
def service():
    return ModelService(WristModel.from_yaml())


def test_dynamics_answer_has_the_model_shapes(service):
    n = service.model.n_dof
    answer = service.compute_dynamics(np.zeros(n), np.zeros(n), [1.0] * 5)
    assert answer.success, answer.message
    assert answer.M.shape == (n, n) and answer.B.shape == (n, 5) and answer.F.shape == (n,)


@pytest.mark.parametrize(
    ("q", "tensions", "reason"),
    [
        ([0.0] * 3, [1.0] * 5, "q must have 7 values"),
        ([0.0] * 7, [1.0] * 4, "tensions must have 5 values"),
        ([np.nan] + [0.0] * 6, [1.0] * 5, "q must be finite"),
        ([0.0] * 7, [1.0, np.inf, 1.0, 1.0, 1.0], "tensions must be finite"),
        ([0.0] * 7, [1.0, -1.0, 1.0, 1.0, 1.0], "tendons only pull"),
    ],
)
def test_bad_dynamics_request_is_refused_with_a_reason(service, q, tensions, reason):
    refused_before = service.stats.refused["compute_dynamics"]
    answer = service.compute_dynamics(q, [0.0] * 7, tensions)
    assert not answer.success
    assert reason in answer.message
    assert service.stats.refused["compute_dynamics"] == refused_before + 1


def test_statics_answer_reports_the_flexion_of_the_flexor_pair(service):
    answer = service.compute_statics([2.0, 15.0, 2.0, 2.0, 15.0], 0.0)
    assert answer.success, answer.message
    assert answer.angles[0] > 0.1
    np.testing.assert_allclose(answer.tip_pose, service.model.pose(answer.q, 1.0))


def test_negative_payload_is_refused(service):
    answer = service.compute_statics([1.0] * 5, -0.1)
    assert not answer.success and "payload_mass" in answer.message


def test_geometry_gives_discs_backbone_and_tendon_paths(service):
    service.compute_statics([2.0, 15.0, 2.0, 2.0, 15.0], 0.0)
    geometry = service.geometry()
    assert geometry["discs"].shape == (5, 4, 4)
    assert geometry["tendons"].shape[0] == 5
    np.testing.assert_allclose(geometry["backbone"][-1], geometry["discs"][-1][:3, 3])


@pytest.mark.parametrize(
    ("q", "qd", "tensions", "reason"),
    [
        ([1e300] * 7, [1e300] * 7, [1e300] * 5, "q is outside the wrist's domain"),
        ([0.0] * 7, [0.0] * 7, [1e300] + [1.0] * 4, "stall tension"),
        ([0.0] * 7, [1e300] * 7, [1.0] * 5, "qd is outside the wrist's domain"),
        ([0.0] * 3 + [40.0] + [0.0] * 3, [0.0] * 7, [1.0] * 5, "rims would touch"),  # ~230 deg of bend
        ([0.0] * 6 + [-0.9], [0.0] * 7, [1.0] * 5, "rims would touch"),  # the rod squashed to a tenth
        ([0.0] * 6 + [1.0], [0.0] * 7, [1.0] * 5, "a gap more than doubled"),
    ],
)
def test_dynamics_request_outside_the_physical_domain_is_refused_before_computing(
    service, monkeypatch, q, qd, tensions, reason
):
    monkeypatch.setattr(
        service.model, "dynamics", lambda *a: pytest.fail("computed an out-of-domain request")
    )
    answer = service.compute_dynamics(q, qd, tensions)
    assert not answer.success
    assert reason in answer.message


def test_the_limits_come_from_the_wrist_description(service):
    limits = service.limits
    assert limits.max_tension == pytest.approx(0.35 / 0.008)  # motors.max_torque / motors.spool_radius
    assert limits.max_payload_mass == pytest.approx(1.0)  # 2 x hand.max_payload
    assert limits.min_stretch == pytest.approx(0.2)  # disc_thickness / pitch
    assert limits.max_stretch == pytest.approx(1.8)  # 1 + disc_gap / pitch
    assert limits.max_curvature == pytest.approx(16.0)  # (1 - 0.2) / disc_radius


def test_a_non_finite_dynamics_result_is_a_failure_with_the_reason(service, monkeypatch):
    real = service.model.dynamics

    def poisoned(q, qd, tensions):
        dyn = real(q, qd, tensions)
        dyn.M = np.full_like(dyn.M, np.nan)
        return dyn

    monkeypatch.setattr(service.model, "dynamics", poisoned)
    before = service.last_q.copy()
    answer = service.compute_dynamics(np.full(7, 0.1), [0.0] * 7, [1.0] * 5)
    assert not answer.success
    assert "M is not finite" in answer.message
    np.testing.assert_array_equal(service.last_q, before)  # the markers never show it


def test_a_huge_payload_is_refused_before_computing(service, monkeypatch):
    monkeypatch.setattr(service.model, "statics", lambda *a, **k: pytest.fail("solved it"))
    answer = service.compute_statics([1.0] * 5, 1e6)
    assert not answer.success
    assert "payload_mass 1e+06 kg exceeds 1 kg" in answer.message


def test_an_equilibrium_outside_the_domain_is_a_failure(service):
    answer = service.compute_statics([1.0, 43.0, 1.0, 1.0, 43.0], 1.0)  # flexed until the rims meet
    assert not answer.success
    assert "equilibrium is outside the wrist's domain" in answer.message


def test_statics_over_its_time_budget_fail_with_the_reason():
    from dataclasses import replace

    service = ModelService(WristModel.from_yaml())
    service.limits = replace(service.limits, statics_time_budget=1e-9)
    answer = service.compute_statics([2.0, 15.0, 2.0, 2.0, 15.0], 0.2)
    assert not answer.success
    assert "time budget" in answer.message and "of the load" in answer.message


def test_geometry_is_withheld_when_not_finite(service):
    assert service.geometry(np.full(7, np.nan)) is None
