"""Markers tracked between full searches (issue 10, item 5): found where the bodies' predicted poses put them,
without the detector, and a full search on the same image whenever one of the frame before is not found so.

No timing here: the speed is measured by bench/bench_tracker.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from aruco_tracker import tracker as tracker_module
from aruco_tracker.detection import MarkerDetector
from aruco_tracker.edge_refinement import refine_corners_contrast
from aruco_tracker.geometry import exp_so3, transform
from aruco_tracker.kinematics import tip_pose
from aruco_tracker.layout import parse_layout
from aruco_tracker.marker_check import MarkerChecker
from aruco_tracker.renderer import MarkerRenderer
from aruco_tracker.tracker import FULL_SEARCH_EVERY, WristTracker, _screw_power

from .conftest import LAYOUT_PATH
from .image_faults import cover, most_face_on_marker, plate_outline

FPS = 30.0


def sweep(frames: int) -> list[tuple[float, float]]:
    """A smooth motion over both joints (rad), as the benchmark's sequence."""
    times = np.arange(frames) / FPS
    amplitude = math.radians(40.0)
    return list(
        zip(
            amplitude * np.sin(2 * np.pi * 0.25 * times),
            amplitude * np.sin(2 * np.pi * 0.2 * times + 1.0),
            strict=True,
        )
    )


class CountingDetector:
    """Wraps the OpenCV detector of a ``MarkerDetector`` to count its calls."""

    def __init__(self, detector):
        self.detector, self.calls = detector, 0

    def detectMarkers(self, image):
        self.calls += 1
        return self.detector.detectMarkers(image)


def counted(tracker: WristTracker) -> CountingDetector:
    counter = CountingDetector(tracker.detector._detector)
    tracker.detector._detector = counter
    return counter


@pytest.fixture(scope="module")
def sequence(renderer):
    rng = np.random.default_rng(11)
    return [renderer.render(f, d, rng=rng) for f, d in sweep(45)]


def test_between_full_searches_markers_are_tracked_without_the_detector(renderer, layout, sequence):
    tracker = WristTracker(layout)
    counter = counted(tracker)
    results = []
    for index, image in enumerate(sequence):
        before = counter.calls
        result = tracker.process(image, index / FPS, renderer.camera)
        assert counter.calls - before == (
            1 if result.full_search else 0
        )  # the detector, in full searches only
        results.append(result)
    searched = [index for index, result in enumerate(results) if result.full_search]
    assert searched[0] == 0  # nothing to track from yet
    # at least every FULL_SEARCH_EVERY frames, and tracked in most
    assert max(np.diff([*searched, len(results)])) <= FULL_SEARCH_EVERY
    assert len(searched) <= len(results) // 3
    assert all(result.angles is not None for result in results)


def test_tracked_frames_measure_what_full_searches_measure(renderer, layout, sequence, monkeypatch):
    tracked = WristTracker(layout)
    tracked_angles = [
        tracked.process(image, i / FPS, renderer.camera).angles for i, image in enumerate(sequence)
    ]
    monkeypatch.setattr(tracker_module, "FULL_SEARCH_EVERY", 1)  # a full search in every frame
    searched = WristTracker(layout)
    searched_angles = [
        searched.process(image, i / FPS, renderer.camera).angles for i, image in enumerate(sequence)
    ]
    truth = np.array(sweep(len(sequence)))
    for angles in (tracked_angles, searched_angles):
        error = np.degrees(np.array([[a.flexion, a.deviation] for a in angles]) - truth)
        assert np.sqrt(np.mean(error**2)) < 0.1
    difference = np.degrees(
        [
            [a.flexion - b.flexion, a.deviation - b.deviation]
            for a, b in zip(tracked_angles, searched_angles, strict=True)
        ]
    )
    assert np.abs(difference).max() < 0.2


def test_markers_that_moved_beyond_their_prediction_are_found_by_a_full_search_in_the_same_frame(
    renderer, layout
):
    """The wrist jumps 12° between two frames (within the jump gate at 10 fps): no marker is where the last
    pose predicts it, so the same image is searched in full, and every marker is found at its new place."""
    tracker = WristTracker(layout)
    counter = counted(tracker)
    tracker.process(renderer.render(0.1, -0.2), 0.0, renderer.camera)
    assert tracker.process(renderer.render(0.1, -0.2), 0.1, renderer.camera).full_search is False
    calls = counter.calls
    flexion, deviation = 0.1 + math.radians(12.0), -0.2
    result = tracker.process(renderer.render(flexion, deviation), 0.2, renderer.camera)
    assert result.full_search and counter.calls == calls + 1
    detected, _ = MarkerDetector().detect(renderer.render(flexion, deviation))
    assert sorted(marker.id for marker in result.markers) == sorted(detected.tolist())
    assert result.angles.flexion == pytest.approx(flexion, abs=math.radians(0.2))
    assert result.angles.deviation == pytest.approx(deviation, abs=math.radians(0.2))


def test_a_marker_replaced_by_another_where_it_was_is_not_taken_for_it(renderer, layout):
    """Marker 0's place shows marker 5 (not in the layout) in the next frame: it does not read as 0, so the
    frame is a full search, which reports 5 as unknown and 0 as gone."""
    with open(LAYOUT_PATH, encoding="utf-8") as stream:
        data = yaml.safe_load(stream)
    data["bodies"]["base"]["markers"][0]["id"] = 5
    swapped = MarkerRenderer(parse_layout(data))
    tracker = WristTracker(layout)
    tracker.process(renderer.render(0.2, 0.1), 0.0, renderer.camera)
    result = tracker.process(swapped.render(0.2, 0.1), 1 / FPS, renderer.camera)
    assert result.full_search
    assert 0 not in [marker.id for marker in result.markers] and 5 in result.unknown_ids
    assert result.angles is not None  # the other three base markers carry the base


def test_a_marker_starting_to_be_covered_sends_the_frame_to_a_full_search(renderer, layout):
    """A grey plate over a quarter of a face-on base marker's quiet zone and border: its profiles there lose
    contrast (not yet a damage), which tracking does not accept."""
    f, d = 0.2, 0.1
    tracker = WristTracker(layout)
    image = renderer.render(f, d)
    tracker.process(image, 0.0, renderer.camera)
    outline = plate_outline(renderer, tip_pose(f, d, layout.wrist.length), 0)
    corner = outline.min(axis=0)
    size = outline.max(axis=0) - corner
    plate = np.array(
        [
            corner,
            corner + np.array([0.3 * size[0], 0.0]),
            corner + 0.3 * size,
            corner + np.array([0.0, 0.3 * size[1]]),
        ]
    )
    result = tracker.process(cover(image, plate, grey=110), 1 / FPS, renderer.camera)
    assert result.full_search


def test_a_marker_hidden_since_the_frame_before_is_searched_for_in_the_same_frame(renderer, layout):
    """All markers seen, then a plate hides the most face-on base marker: it is not found where predicted, the
    image is searched in full at once, and the marker is reported gone (the hand still fitted)."""
    f, d = 0.2, 0.1
    T_base_tip = tip_pose(f, d, layout.wrist.length)
    image = renderer.render(f, d)
    tracker = WristTracker(layout)
    tracker.process(image, 0.0, renderer.camera)
    assert tracker.process(image, 1 / FPS, renderer.camera).full_search is False
    hidden = most_face_on_marker(renderer, T_base_tip, "base")
    covered = cover(image, plate_outline(renderer, T_base_tip, hidden, enlarge=1.0), grey=110)
    result = tracker.process(covered, 2 / FPS, renderer.camera)
    assert result.full_search
    assert hidden not in [marker.id for marker in result.markers]
    assert result.angles is not None
    # and when the plate is gone, the marker is found again where its body puts it, without a full search
    result = tracker.process(image, 3 / FPS, renderer.camera)
    assert not result.full_search and hidden in [marker.id for marker in result.markers]


def test_a_marker_read_as_its_own_id_only(renderer, layout):
    image = renderer.render(0.0, 0.0)
    detector = MarkerDetector()
    ids, corners = detector.detect(image)
    checker = MarkerChecker(detector.dictionary, detector.dictionary.markerSize + 2)
    _, decodes = checker.inspect(image, ids, corners)
    assert decodes.all()
    # the same corners taken for the next marker's id, or turned by a quarter: none reads
    _, other = checker.inspect(image, np.roll(ids, 1), corners)
    _, turned = checker.inspect(image, ids, np.roll(corners, 1, axis=1))
    assert not other.any() and not turned.any()


def test_refinement_from_predicted_corners_hardly_depends_on_them(renderer, layout):
    """Corners 0.25 px off either way (a prediction's error): with the levels read at the crossings the refined
    corners agree to 0.02 px."""
    f, d = math.radians(20.0), math.radians(-30.0)
    image = renderer.render(f, d, rng=np.random.default_rng(3))
    T_camera_hand = renderer.body_poses(f, d)["hand"]
    marker = layout.bodies["hand"].markers[0]
    true = renderer.project(marker.corners_in_body @ T_camera_hand[:3, :3].T + T_camera_hand[:3, 3])
    refined = [
        refine_corners_contrast(image, (true + shift)[None], 6, passes=1, near=True)[0][0]
        for shift in ([0.25, 0.0], [-0.25, 0.0], [0.0, 0.25], [0.0, -0.25])
    ]
    spread = np.ptp(np.array(refined), axis=0)
    assert spread.max() < 0.02


def test_the_screw_motion_of_a_pose_scales_with_time():
    T = transform(exp_so3([0.1, -0.2, 0.05]), [0.01, 0.02, -0.03])
    np.testing.assert_allclose(_screw_power(T, 1.0), T, atol=1e-12)
    np.testing.assert_allclose(_screw_power(T, 2.0), T @ T, atol=1e-12)
    np.testing.assert_allclose(_screw_power(_screw_power(T, 0.5), 2.0), T, atol=1e-12)
    np.testing.assert_allclose(_screw_power(T, 0.0), np.eye(4), atol=1e-12)
