"""The tracking pipeline on rendered views with known ground truth."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from aruco_tracker.gates import GateSettings
from aruco_tracker.geometry import exp_so3, transform
from aruco_tracker.image_conversion import ImageFormatError, image_to_gray
from aruco_tracker.layout import parse_layout
from aruco_tracker.pose import choose_candidate
from aruco_tracker.renderer import MarkerRenderer
from aruco_tracker.tracker import WristTracker

from .conftest import LAYOUT_PATH

GRID = np.radians([-50.0, -25.0, 0.0, 25.0, 50.0])


@pytest.fixture(scope="module")
def grid_errors(renderer, layout):
    """Per-frame angle errors (rad) over the ±50° x ±50° grid: single noisy frames, no filtering."""
    rng = np.random.default_rng(7)
    errors = {}
    for flexion in GRID:
        for deviation in GRID:
            result = WristTracker(layout).process(
                renderer.render(flexion, deviation, rng=rng), 0.0, renderer.camera
            )
            errors[(flexion, deviation)] = (
                None
                if result.angles is None
                else (result.angles.flexion - flexion, result.angles.deviation - deviation)
            )
    return errors


def test_every_pose_of_the_range_is_tracked(grid_errors):
    lost = [np.degrees(pose).round().tolist() for pose, error in grid_errors.items() if error is None]
    assert lost == []


def test_angle_rms_error_over_the_range_is_within_a_tenth_of_a_degree(grid_errors):
    errors = np.array([error for error in grid_errors.values() if error is not None])
    assert np.degrees(np.sqrt(np.mean(errors**2, axis=0))) == pytest.approx([0.0, 0.0], abs=0.1)


def test_no_single_frame_of_the_range_is_off_by_more_than_a_quarter_degree(grid_errors):
    errors = np.array([error for error in grid_errors.values() if error is not None])
    assert np.degrees(np.abs(errors).max()) < 0.25


def test_filtered_rates_follow_a_moving_wrist(renderer, layout):
    tracker = WristTracker(layout)
    rate = math.radians(20.0)  # rad/s in flexion
    rng = np.random.default_rng(2)
    for frame in range(45):
        time = frame / 30.0
        result = tracker.process(renderer.render(rate * time, 0.1, rng=rng), time, renderer.camera)
    assert result.rates[0] == pytest.approx(rate, abs=math.radians(2.0))
    assert result.rates[1] == pytest.approx(0.0, abs=math.radians(2.0))
    assert result.covariance.shape == (2, 2, 2)


def test_hand_markers_out_of_view_give_no_angles(renderer, layout):
    """The hand's markers are replaced by ids the layout does not know: the hand is lost, no angles."""
    with open(LAYOUT_PATH, encoding="utf-8") as stream:
        data = yaml.safe_load(stream)
    for marker in data["bodies"]["hand"]["markers"]:
        marker["id"] += 30
    foreign_hand = MarkerRenderer(parse_layout(data))
    result = WristTracker(layout).process(foreign_hand.render(0.2, 0.2), 0.0, foreign_hand.camera)
    assert result.angles is None and result.filtered is None
    assert result.lost_bodies == ["hand"]
    assert sorted(result.unknown_ids) == [40, 41, 42, 43, 44]


def test_empty_view_gives_no_angles(renderer, layout):
    blank = np.full((renderer.height, renderer.width), 80, np.uint8)
    result = WristTracker(layout).process(blank, 0.0, renderer.camera)
    assert result.angles is None and result.lost_bodies == ["base", "hand"]


def test_malformed_image_is_refused_before_tracking():
    class Truncated:
        encoding, height, width, step, is_bigendian, data = "mono8", 480, 640, 640, 0, b"\x00" * 100

    with pytest.raises(ImageFormatError, match="expected step\\*height"):
        image_to_gray(Truncated())


def test_ambiguous_candidates_are_resolved_by_the_previous_pose():
    previous = transform(exp_so3([0.0, 0.3, 0.0]), [0, 0, 0.3])
    flipped = (transform(exp_so3([0.0, -0.3, 0.0]), [0, 0, 0.3]), 0.10)
    consistent = (transform(exp_so3([0.0, 0.31, 0.0]), [0, 0, 0.3]), 0.12)
    chosen, _ = choose_candidate([flipped, consistent], previous)
    assert chosen is consistent[0]


def test_clearly_better_candidate_wins_over_the_previous_pose():
    previous = transform(exp_so3([0.0, 0.3, 0.0]), [0, 0, 0.3])
    good = (transform(exp_so3([0.0, -0.3, 0.0]), [0, 0, 0.3]), 0.05)
    poor = (transform(exp_so3([0.0, 0.3, 0.0]), [0, 0, 0.3]), 2.0)
    chosen, _ = choose_candidate([good, poor], previous)
    assert chosen is good[0]


def test_a_jump_between_frames_is_reacquired_not_tracked_astray(renderer, layout):
    """The previous pose seeds the fit; after a 90° jump that seed is wrong and acquisition takes over (the
    jump gate opened wide: no wrist turns 120° in 33 ms, see the next test)."""
    tracker = WristTracker(layout, gates=GateSettings(max_wrist_rate=100.0))
    tracker.process(renderer.render(math.radians(-45), math.radians(-45)), 0.0, renderer.camera)
    result = tracker.process(renderer.render(math.radians(45), math.radians(40)), 0.033, renderer.camera)
    assert result.angles.flexion == pytest.approx(math.radians(45), abs=math.radians(0.2))
    assert result.angles.deviation == pytest.approx(math.radians(40), abs=math.radians(0.2))


def test_a_jump_faster_than_the_wrist_is_rejected_until_it_could_have_happened(renderer, layout):
    tracker = WristTracker(layout)  # max_wrist_rate 5 rad/s
    tracker.process(renderer.render(math.radians(-45), math.radians(-45)), 0.0, renderer.camera)
    image = renderer.render(math.radians(45), math.radians(40))
    result = tracker.process(image, 0.033, renderer.camera)
    assert result.angles is None and result.filtered is None
    assert result.rejection.reason == "jump"
    assert result.rejected_angles.flexion == pytest.approx(math.radians(45), abs=math.radians(0.2))
    result = tracker.process(image, 0.5, renderer.camera)  # 2.1 rad in 0.5 s: possible at 5 rad/s
    assert result.rejection is None
    assert result.angles.flexion == pytest.approx(math.radians(45), abs=math.radians(0.2))


def test_marker_poses_are_reported_for_every_detected_layout_marker(renderer, layout):
    result = WristTracker(layout).process(renderer.render(0.0, 0.0), 0.0, renderer.camera)
    assert sorted(marker.id for marker in result.markers) == sorted(layout.markers)
    assert all(marker.reprojection_error < 0.5 for marker in result.markers)


def test_a_flip_no_wrist_makes_between_frames_loses_to_a_plausible_fit():
    """The flipped solution fits 3x better (noise on a small marker), but it is 100° from the last pose."""
    previous = transform(exp_so3([0.0, 0.3, 0.0]), [0, 0, 0.3])
    flipped = (transform(exp_so3([0.0, 0.3 - 1.75, 0.0]), [0, 0, 0.3]), 0.05)
    plausible = (transform(exp_so3([0.0, 0.33, 0.0]), [0, 0, 0.3]), 0.15)
    chosen, _ = choose_candidate([flipped, plausible], previous)
    assert chosen is plausible[0]
