"""The debug image drawn without ROS: markers, fitted axes and the angles or the rejection, on a copy."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aruco_tracker.debug_view import GREEN, RED, debug_view, to_bgr
from aruco_tracker.gates import GateSettings
from aruco_tracker.tracker import WristTracker

FLEXION, DEVIATION = np.radians(20.0), np.radians(-10.0)
TEXT = (slice(5, 32), slice(5, 330))  # rows, columns of the text line
BLUE = (255, 0, 0)  # BGR: OpenCV's z axis


def pixels_of(canvas: np.ndarray, colour) -> int:
    return int(np.all(canvas == colour, axis=-1).sum())


@pytest.fixture(scope="module")
def image(renderer):
    return renderer.render(FLEXION, DEVIATION)


@pytest.fixture(scope="module")
def tracked(layout, renderer, image):
    result = WristTracker(layout).process(image, 0.0, renderer.camera)
    assert result.filtered is not None and len(result.bodies) == 2
    return result


def test_a_tracked_frame_shows_its_markers_axes_and_angles_in_green(renderer, image, tracked):
    before = image.copy()
    canvas = debug_view(image, "mono8", tracked, renderer.camera)
    assert canvas.shape == (renderer.height, renderer.width, 3) and canvas.dtype == np.uint8
    np.testing.assert_array_equal(image, before)  # drawn on a copy
    assert pixels_of(canvas[TEXT], GREEN) > 100 and pixels_of(canvas[TEXT], RED) == 0
    assert pixels_of(canvas, RED) > 0 and pixels_of(canvas, BLUE) > 0  # the bodies' x and z axes
    for marker in tracked.markers:  # each outline passes through its first edge's midpoint
        column, row = np.round(marker.corners[:2].mean(axis=0)).astype(int)
        assert pixels_of(canvas[row - 1 : row + 2, column - 1 : column + 2], GREEN) > 0, marker.id


def test_a_rejected_frame_says_why_in_red(layout, renderer, image):
    narrow = GateSettings(wrist_limit=np.radians(5.0), range_margin=0.0)
    result = WristTracker(layout, gates=narrow).process(image, 0.0, renderer.camera)
    assert result.rejection is not None and result.filtered is None
    canvas = debug_view(image, "mono8", result, renderer.camera)
    assert pixels_of(canvas[TEXT], RED) > 100 and pixels_of(canvas[TEXT], GREEN) == 0


def test_a_frame_without_markers_is_the_image_alone(renderer, image, tracked):
    empty = dataclasses.replace(tracked, markers=[], bodies={}, filtered=None, rejection=None)
    np.testing.assert_array_equal(debug_view(image, "mono8", empty, renderer.camera), to_bgr(image, "mono8"))


def test_every_encoding_becomes_bgr():
    bgr = np.zeros((2, 3, 3), np.uint8)
    bgr[..., 0], bgr[..., 1], bgr[..., 2] = 10, 20, 30
    rgb = bgr[..., ::-1].copy()
    alpha = np.full((2, 3, 1), 255, np.uint8)
    np.testing.assert_array_equal(to_bgr(rgb, "rgb8"), bgr)
    np.testing.assert_array_equal(to_bgr(np.concatenate([bgr, alpha], axis=2), "bgra8"), bgr)
    np.testing.assert_array_equal(to_bgr(np.concatenate([rgb, alpha], axis=2), "rgba8"), bgr)
    copied = to_bgr(bgr, "bgr8")
    np.testing.assert_array_equal(copied, bgr)
    assert not np.shares_memory(copied, bgr)
    grey = np.arange(6, dtype=np.uint8).reshape(2, 3)
    np.testing.assert_array_equal(to_bgr(grey, "mono8"), np.dstack([grey] * 3))
