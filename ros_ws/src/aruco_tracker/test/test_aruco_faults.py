"""Faults the tracker must never turn into a wrong pose reported as tracked (issue 10, item 4): an opaque plate
over the most face-on marker of each body, a 5 px horizontal motion blur, a camera model of another image size.

Before the gates and the damaged-marker checks, on the grid below, the plates gave poses up to 116° off (a
16.5–29° RMS) with both bodies reported as tracked, the blur 0.54° RMS and 1.75° worst, and 1280x720
intrinsics on 640x480 images 6.5° RMS and 13° worst, silently.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
import yaml

from aruco_tracker.angles import angles_from_transform
from aruco_tracker.camera_info import CameraMismatchError
from aruco_tracker.detection import DetectorSettings, MarkerDetector
from aruco_tracker.edge_refinement import BLURRED_EDGE_WIDTH, _refine_pass, refine_corners_checked
from aruco_tracker.gates import GateSettings, check_range
from aruco_tracker.geometry import exp_so3, transform
from aruco_tracker.kinematics import tip_pose
from aruco_tracker.layout import CameraModel, parse_layout
from aruco_tracker.marker_check import MAX_MISFIT
from aruco_tracker.tracker import WristTracker

from .conftest import LAYOUT_PATH
from .image_faults import cover, cover_most_face_on, most_face_on_marker, motion_blur

GRID = np.radians([-50.0, -25.0, 0.0, 25.0, 50.0])
POSES = [(flexion, deviation) for flexion in GRID for deviation in GRID]
#: 1280x720 intrinsics (principal point at that image's centre)
K_1280 = np.array([[1200.0, 0.0, 639.5], [0.0, 1200.0, 359.5], [0.0, 0.0, 1.0]])


def track(layout, images, camera, frames: int = 1, **tracker_options):
    """Per pose: a fresh tracker (acquisition, no temporal hint), ``frames`` frames of the same image."""
    results = []
    for (flexion, deviation), image in zip(POSES, images, strict=True):
        tracker = WristTracker(layout, **tracker_options)
        for frame in range(frames):
            result = tracker.process(image, frame / 30.0, camera)
            results.append(((flexion, deviation), result))
    return results


def errors_deg(results) -> np.ndarray:
    """(N, 2) angle errors (deg) of the frames with angles."""
    return np.array(
        [
            np.degrees([result.angles.flexion - truth[0], result.angles.deviation - truth[1]])
            for truth, result in results
            if result.angles is not None
        ]
    )


@pytest.fixture(scope="module")
def occluded(renderer, layout):
    """Frames with the most face-on marker of each body under a black, a grey and a white plate."""
    rng = np.random.default_rng(5)
    results = {}
    for grey in (0, 110, 255):
        images = [
            cover_most_face_on(
                renderer, renderer.render(f, d, rng=rng), tip_pose(f, d, layout.wrist.length), grey=grey
            )[0]
            for f, d in POSES
        ]
        results[grey] = track(layout, images, renderer.camera, frames=2)
    return results


def test_the_plate_hides_the_most_face_on_marker_of_each_body(renderer, layout):
    f, d = math.radians(25.0), math.radians(-25.0)
    T_base_tip = tip_pose(f, d, layout.wrist.length)
    image, hidden = cover_most_face_on(renderer, renderer.render(f, d), T_base_tip)
    assert hidden == [most_face_on_marker(renderer, T_base_tip, body) for body in ("base", "hand")]
    ids, _ = MarkerDetector(DetectorSettings(dictionary=layout.dictionary)).detect(image)
    assert not set(hidden) & set(ids.tolist())


@pytest.mark.parametrize("grey", [0, 110, 255])
def test_a_plate_over_a_marker_never_gives_a_wrong_pose_as_tracked(occluded, grey):
    results = occluded[grey]
    errors = errors_deg(results)
    tracked = len(errors) / len(results)
    assert tracked >= 0.9  # the other markers carry the bodies: few frames are lost or rejected
    # the remaining markers keep the pose within a degree or two (116° off before), or the frame has no angles
    assert np.abs(errors).max() < 2.5
    assert np.sqrt(np.mean(errors**2)) < 0.5
    assert np.mean(np.abs(errors).max(axis=1) <= 1.0) >= 0.95
    for _, result in results:
        if result.angles is None:  # lost or rejected, never both bodies quietly "tracked"
            assert result.missing_bodies or result.rejection is not None


def test_a_partly_covered_marker_is_left_out_of_the_fit(renderer, layout):
    """A black plate over the hand's most face-on marker (12, at 25° of ulnar deviation) reaches into the
    centre marker's border: 10 still decodes but is flagged and not fitted; the hand comes from 11 and 13."""
    f, d = 0.0, math.radians(-25.0)
    T_base_tip = tip_pose(f, d, layout.wrist.length)
    image, hidden = cover_most_face_on(renderer, renderer.render(f, d), T_base_tip, grey=0)
    assert hidden == [0, 12]
    result = WristTracker(layout).process(image, 0.0, renderer.camera)
    assert result.damaged_ids == [10]
    assert 10 in [marker.id for marker in result.markers]  # still reported on /aruco/markers
    assert set(result.bodies["hand"].marker_ids) == {11, 13}
    assert result.angles.flexion == pytest.approx(f, abs=math.radians(0.2))
    assert result.angles.deviation == pytest.approx(d, abs=math.radians(0.2))


def test_a_white_plate_along_a_border_shortening_it_evenly_is_flagged(renderer, layout):
    """White over the outer 0.1 cell of one side of a face-on base marker (and its quiet zone): straight,
    sharp edges, the marker still decodes, its right corners 1.5 px off. The edge fits see nothing; the inner
    cell edges (marker_check) are not where those corners put them."""
    _, marker = layout.markers[0]
    T_camera_marker = renderer.body_poses(0.0, 0.0)["base"] @ marker.T_body_marker
    cell, half = marker.size / 6, marker.size / 2
    x0, x1, y = half - 0.1 * cell, half + cell, half + cell
    strip = np.array([[x0, -y, 0.0], [x1, -y, 0.0], [x1, y, 0.0], [x0, y, 0.0]])
    outline = renderer.project(strip @ T_camera_marker[:3, :3].T + T_camera_marker[:3, 3])
    image = cover(renderer.render(0.0, 0.0), outline, grey=235)
    detector = MarkerDetector(DetectorSettings(dictionary=layout.dictionary))
    ids, corners, damaged = detector.detect_checked(image)
    index = ids.tolist().index(0)
    assert damaged[index]
    assert detector.checker.misfits(image, ids, corners)[index] > MAX_MISFIT
    raw = MarkerDetector(DetectorSettings(dictionary=layout.dictionary, corner_refinement="none"))
    raw_ids, raw_corners = raw.detect(image)
    assert not refine_corners_checked(image, raw_corners, 6)[1][raw_ids.tolist().index(0)]
    _, _, clean_damaged = detector.detect_checked(renderer.render(0.0, 0.0))
    assert not clean_damaged.any()


def test_a_5px_horizontal_motion_blur_costs_less_than_a_degree(renderer, layout):
    rng = np.random.default_rng(6)
    images = [motion_blur(renderer.render(f, d, rng=rng), 5) for f, d in POSES]
    results = track(layout, images, renderer.camera, frames=2)
    errors = errors_deg(results)
    assert len(errors) == len(results)  # nothing lost or rejected
    assert np.abs(errors).max() < 1.0  # 1.75° before the second edge pass
    assert np.sqrt(np.mean(errors**2)) < 0.3  # 0.54° before


def test_only_blurred_images_get_the_second_edge_pass(renderer, layout):
    detector = MarkerDetector(DetectorSettings(dictionary=layout.dictionary, corner_refinement="none"))
    for image, blurred in (
        (renderer.render(0.3, -0.2), False),
        (renderer.with_options(blur_sigma=1.0).render(0.3, -0.2), False),
        (motion_blur(renderer.render(0.3, -0.2), 5), True),
    ):
        _, corners = detector.detect(image)
        widths = _refine_pass(image, corners, 6)[2]
        assert (float(np.median(widths)) > BLURRED_EDGE_WIDTH) == blurred


@pytest.mark.parametrize(
    ("camera", "words"),
    [
        (CameraModel(K_1280, np.zeros(5), 1280, 720), "1280x720 but the image is 640x480"),
        (CameraModel(K_1280, np.zeros(5), 640, 480), "principal point"),
    ],
)
def test_intrinsics_of_another_image_size_are_never_tracked_with(renderer, layout, camera, words):
    with pytest.raises(CameraMismatchError, match=words):
        WristTracker(layout).process(renderer.render(0.3, 0.2), 0.0, camera)


def test_a_camera_model_that_does_not_fit_is_rejected_by_the_reprojection_gate(renderer, layout):
    """The principal-point check opened: the fits' reprojection errors still refuse 1280x720 intrinsics."""
    camera = CameraModel(K_1280, renderer.D, 640, 480)
    images = [renderer.render(f, d) for f, d in POSES[::4]]
    for image in images:
        result = WristTracker(layout, max_principal_point_offset=1.0).process(image, 0.0, camera)
        assert result.angles is None and result.filtered is None
        assert result.rejection.reason == "reprojection"
        assert "max_reprojection_error" in str(result.rejection)


def test_the_range_gate_refuses_bends_and_torsions_the_wrist_cannot_make():
    settings = GateSettings()

    def angles(omega):
        return angles_from_transform(transform(exp_so3(omega), [0.0, 0.0, 0.08]))

    assert check_range(angles([0.0, math.radians(70.0), 0.0]), settings) is None  # within 50° + 25°
    assert check_range(angles([math.radians(106.0), 0.0, 0.0]), settings).reason == "range"
    rejection = check_range(angles([0.0, 0.3, math.radians(25.0)]), settings)
    assert rejection.reason == "range" and "torsion" in rejection.detail


def test_a_hand_seen_twisted_is_rejected_counted_and_not_filtered(renderer):
    """A layout whose hand is mounted 30° about the wrist axis from where the renderer put it: the torsion
    gate rejects every frame; nothing reaches the filter."""
    with open(LAYOUT_PATH, encoding="utf-8") as stream:
        data = yaml.safe_load(stream)
    data["bodies"]["hand"]["pose_in_disc"]["rpy"] = [0.0, 0.0, math.radians(30.0)]
    twisted = parse_layout(data)
    tracker = WristTracker(twisted)
    for frame in range(3):
        result = tracker.process(renderer.render(0.2, 0.1), frame / 30.0, renderer.camera)
        assert result.rejection is not None and result.rejection.reason == "range"
        assert result.angles is None and result.filtered is None
        assert "torsion" in result.rejection.detail
        assert sorted(result.bodies) == ["base", "hand"]  # the fits themselves were fine
    assert not tracker.filter.initialised


def test_a_rejected_jump_leaves_the_filter_where_it_was(renderer, layout):
    tracker = WristTracker(layout)
    tracker.process(renderer.render(-0.6, -0.6), 0.0, renderer.camera)
    state = tracker.filter.state.copy()
    result = tracker.process(renderer.render(0.6, 0.6), 1 / 30.0, renderer.camera)
    assert result.rejection.reason == "jump"
    np.testing.assert_array_equal(tracker.filter.state, state)
    assert tracker.filter.time == 0.0


def test_the_fault_helpers_draw_what_they_say(renderer):
    image = renderer.render(0.0, 0.0)
    smeared = motion_blur(image, 5)
    assert smeared.shape == image.shape and smeared.dtype == np.uint8
    # a horizontal box: rows are unchanged in their mean, columns are smoothed
    assert abs(float(smeared.mean()) - float(image.mean())) < 0.5
    assert (
        np.abs(np.diff(smeared.astype(float), axis=1)).mean()
        < np.abs(np.diff(image.astype(float), axis=1)).mean()
    )
    plate = cover(image, np.array([[10.0, 10.0], [60.0, 10.0], [60.0, 40.0], [10.0, 40.0]]), grey=123)
    assert (plate[15:35, 15:55] == 123).all() and cv2.countNonZero((plate != image).astype(np.uint8)) > 1000
