"""The demo's program and figures without ROS: what is sent, what is measured, when a run counts as degraded."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wrist_bringup.demo_metrics import NS, Recording, health_problems, recording_gaps, segment_metrics
from wrist_bringup.demo_program import build_program
from wrist_control.reference import SampledReference


def test_the_program_is_one_valid_reference_with_each_segment_where_it_says():
    program = build_program(
        [("flexion", "trajectory"), ("ulnar", "step")], math.radians(50), 2.0, 3.0, 1.5, 10.0
    )
    first, second = program.segments
    assert first.start == pytest.approx(10.5) and first.move_end == pytest.approx(12.5)
    assert first.end == pytest.approx(15.5) and second.start == pytest.approx(first.rest_end)
    reference = SampledReference(["wrist_flexion", "wrist_deviation"], program.times, program.positions,
                                 program.velocities, program.accelerations, start_time=program.start)  # fmt: skip
    assert reference.sample(first.start)[0] == pytest.approx([0.0, 0.0])
    assert reference.sample(first.move_end)[0] == pytest.approx([math.radians(50), 0.0])
    assert reference.sample(first.end)[0] == pytest.approx([math.radians(50), 0.0])
    assert reference.sample(first.rest_end)[0] == pytest.approx([0.0, 0.0], abs=1e-12)
    # The step: neutral up to its start, at the target one tick later (ulnar deviation is -y, negative).
    assert reference.sample(second.start - 0.01)[0] == pytest.approx([0.0, 0.0], abs=1e-12)
    assert reference.sample(second.start + 0.01)[0] == pytest.approx([0.0, -math.radians(50)])


def test_a_bad_motion_or_profile_is_refused_naming_it():
    with pytest.raises(ValueError, match="unknown motion 'twist'"):
        build_program([("twist", "trajectory")], 0.5, 2.0, 3.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="unknown profile 'ramp'"):
        build_program([("flexion", "ramp")], 0.5, 2.0, 3.0, 1.0, 0.0)


def _recording_of(segment, error: float, settle_at: float) -> Recording:
    """Ticks every 10 ms: the truth lags the desired by ``error`` rad until ``settle_at``, then sits on it."""
    recording = Recording()
    target = np.asarray(segment.target)
    for k in range(round(segment.start * 100), round(segment.end * 100) + 1):
        t_ns = k * 10_000_000
        t = t_ns / NS
        desired = (
            target
            if t >= segment.move_end
            else target * (t - segment.start) / (segment.move_end - segment.start)
        )
        true = desired - (error * target / np.linalg.norm(target) if t < settle_at else 0.0)
        recording.state[t_ns] = ("computed_torque", tuple(desired), (0.0, 0.0), t_ns - 50_000_000, (5.0,) * 4)
        recording.truth[t_ns] = (tuple(true), (0.0, 0.0))
        recording.tendons[t_ns] = ((5.0, 6.0, 2.0, 5.0, 6.0), (0.001 * t,) * 5)
    return recording


def test_segment_figures_from_a_known_recording():
    segment = build_program([("flexion", "trajectory")], 0.5, 1.0, 2.0, 0.5, 0.0).segments[0]
    recording = _recording_of(segment, error=0.5 * 0.05, settle_at=segment.move_end + 0.4)
    figures = segment_metrics(recording, segment, command_latency=0.005)
    assert figures["settling_s"] == pytest.approx(0.4, abs=0.011)  # 5 % of the amplitude is outside 2 %
    assert figures["sse_deg"] == pytest.approx(0.0, abs=1e-9)
    assert figures["peak_tension_n"] == 6.0
    assert figures["latency_ms_median"] == pytest.approx(55.0)
    assert figures["energy_j"] == pytest.approx(24.0 * 0.001 * (segment.end - segment.start), rel=1e-6)
    assert figures["tracker_rmse_deg"] is None  # no joint states recorded
    never = segment_metrics(_recording_of(segment, 0.5 * 0.05, settle_at=1e9), segment, 0.005)
    assert never["settling_s"] is None  # never settles: no figure, not a made-up one


def test_gaps_and_degradations_are_named():
    recording = Recording()
    for k in range(101):
        if k != 50:
            recording.state[k * 10_000_000] = ("computed_torque", (0, 0), (0, 0), 0, ())
        recording.truth[k * 10_000_000] = ((0, 0), (0, 0))
    assert recording_gaps(recording, 0.0, 1.0, 0.01) == [
        "1 controller ticks missing from /wrist/controller_state"
    ]
    diagnostics = {
        "wrist_sim: rig": {"watchdog_trips": "2", "lockstep_timeouts": "0", "feedback_races": "0"},
        "wrist_driver: stepper serial link": {
            "refused_stale": "3",
            "refused_travel": "0",
            "last_refusal": "old",
        },
    }
    problems = health_problems(diagnostics, {"wrist_sim": 0, "aruco_tracker": -9})
    assert "wrist_sim: 2 firmware watchdog trips" in problems
    assert any("commands refused {'refused_stale': '3'}" in p for p in problems)
    assert "aruco_tracker: exited with code -9" in problems
    assert health_problems({}, {}) == [
        "wrist_sim: no /diagnostics received",
        "wrist_driver: no /diagnostics received",
    ]


def test_adaptation_summary_reports_the_final_estimate_and_when_it_came_within_10_percent():
    from wrist_bringup.demo_metrics import WEIGHT_AT_50_DEG, adaptation_summary

    recording = Recording()
    assert (
        adaptation_summary(recording, (0.8, 0.5), 0.0, 30.0) is None
    )  # no active estimate: nothing to report
    truth = 0.8 - WEIGHT_AT_50_DEG * 0.5
    # The effective stiffness goes 1 → truth over 10 s, then stays: within 10 % from some time on.
    for k in range(200):
        t = 0.1 * k
        effective = truth + (1.0 - truth) * max(0.0, 1.0 - t / 10.0)
        recording.estimates[round(t * NS)] = (effective + WEIGHT_AT_50_DEG * 0.3, 0.3, 0.1, 0.2, k)
    summary = adaptation_summary(recording, (0.8, 0.5), 1.0, 15.0)
    assert summary["payload_kg"] == 0.3 and summary["samples"] == 150  # the estimate at the end (15 s) only
    assert abs(summary["effective_stiffness_at_50deg"] - truth) < 1e-12
    expected = 10.0 * (1.0 - 0.10 * truth / (1.0 - truth)) - 1.0  # first time within 10 %, after start=1 s
    assert abs(summary["converged_after_s"] - expected) <= 0.1 + 1e-9


def test_the_report_sets_the_estimator_on_beside_off_against_the_goals():
    from wrist_bringup.demo import estimator_section

    def run(controller, motion, angle):
        return {"controller": controller, "plant": "nominal", "motion": motion, "profile": "trajectory",
                "rmse_angle_deg": angle, "rmse_rate_deg_s": 0.2, "sse_deg": None}  # fmt: skip

    runs = [run("computed_torque", "flexion", 0.02), run("computed_torque", "radial", 0.04),
            run("computed_torque_camera", "flexion", 0.05), run("kinematic_pid", "flexion", 3.0)]  # fmt: skip
    lines = estimator_section(runs)
    assert "| nominal | trajectory | on | 0.030 | 0.200 | — | 0.027/0.031/0.01 |" in lines
    assert "| nominal | trajectory | off | 0.050 | 0.200 | — | 0.027/0.031/0.01 |" in lines
    assert estimator_section([run("kinematic_pid", "flexion", 3.0)]) == []


def test_the_rate_error_is_split_into_moving_and_holding_and_vibration_and_lag():
    from wrist_bringup.demo_metrics import rate_error_split

    t = np.arange(800) * 0.01
    desired = np.zeros((800, 2))
    desired[:400, 0] = 0.2  # moving for the first 4 s, then holding
    ring = np.zeros((800, 2))
    ring[:, 1] = 0.01 * np.sin(2 * np.pi * 6.0 * t)  # a 6 Hz ring of 0.01 rad/s on deviation
    split = rate_error_split(t, desired, desired - ring)
    assert split["rmse_rate_moving_deg_s"] == pytest.approx(math.degrees(0.01 / math.sqrt(2)), rel=0.02)
    assert split["rmse_rate_holding_deg_s"] == pytest.approx(math.degrees(0.01 / math.sqrt(2)), rel=0.02)
    assert split["rate_error_share_vibration"] > 0.99
    assert split["rate_error_peak_hz"] == pytest.approx(6.0, abs=0.2)
    lag = np.zeros((800, 2))
    lag[:, 0] = 0.01 * np.sin(2 * np.pi * 0.5 * t)  # a slow error: tracking, not vibration
    slow = rate_error_split(t, desired, desired - lag)
    assert slow["rate_error_share_vibration"] < 0.01
    uneven = rate_error_split(np.concatenate([t[:400], t[401:]]), desired[1:], desired[1:] - ring[1:])
    assert uneven["rate_error_share_vibration"] is None and uneven["rate_error_peak_hz"] is None
    assert uneven["rmse_rate_holding_deg_s"] is not None  # the RMSEs need no even spacing
