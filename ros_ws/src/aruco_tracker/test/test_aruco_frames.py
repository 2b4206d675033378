"""The node's handling of camera_info and images without ROS: what is refused, counted, tracked and
acknowledged, and what /diagnostics then says."""

from __future__ import annotations

from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from aruco_tracker.camera_info import CameraMismatchError, camera_info_fields
from aruco_tracker.frames import Frame, FrameHandler
from aruco_tracker.gates import GateSettings
from aruco_tracker.image_conversion import ImageFormatError
from aruco_tracker.report import Level
from aruco_tracker.tracker import WristTracker

IMAGE, INFO = "/camera/image_raw", "/camera/camera_info"
FLEXION, DEVIATION = np.radians(20.0), np.radians(-10.0)
SECOND = 1_000_000_000  # ns


class RaisingTrackerDouble:
    """Test double of WristTracker whose process raises ``error`` (OpenCV or the solver failing)."""

    def __init__(self, error: Exception) -> None:
        self.error = error
        self.calls = 0

    def process(self, gray, stamp, camera):
        self.calls += 1
        raise self.error


def info_message(camera, **changes) -> SimpleNamespace:
    return SimpleNamespace(
        **{**camera_info_fields(camera), "header": SimpleNamespace(frame_id="cam"), **changes}
    )


def handler_with_camera(tracker, renderer) -> FrameHandler:
    handler = FrameHandler(tracker, IMAGE, INFO)
    assert handler.camera_info(info_message(renderer.camera), False, 0.2) is None
    return handler


def report(handler: FrameHandler, now: float = 1.0):
    return handler.report(now, image_timeout=0.5, lost_warn_after=0.5)


@pytest.fixture(scope="module")
def image(renderer):
    return renderer.render(FLEXION, DEVIATION)


def test_a_tracked_image_gives_angles_counted_and_acknowledged(renderer, layout, image):
    handler = handler_with_camera(WristTracker(layout), renderer)
    handler.arrived(now=1.0)
    frame = handler.track(image, 5 * SECOND, now=1.0)
    assert frame.tracked and frame.acknowledge and frame.warning is None
    assert frame.result.filtered[0] == pytest.approx(FLEXION, abs=np.radians(0.5))
    assert frame.result.stamp == 5.0
    stats = handler.stats
    assert (stats.counts["frames"], stats.counts["tracked"], list(stats.detections)) == (1, 1, [1])
    assert stats.last_tracked == 1.0 and stats.last_result is frame.result
    assert stats.reprojection[-1] == max(body.reprojection_error for body in frame.result.bodies.values())
    handler.published(0.004, debug_image=True)
    shown = dict(report(handler, now=1.1).values)
    assert (shown["latency_max_ms"], shown["debug_images"]) == ("4.00", "1")
    assert report(handler, now=1.1).level == Level.OK


def test_an_image_before_any_camera_info_is_refused_and_not_acknowledged(layout, image):
    handler = FrameHandler(WristTracker(layout), IMAGE, INFO)
    frame = handler.track(image, SECOND, now=1.0)
    assert frame == Frame(warning=f"{IMAGE} dropped: no valid {INFO} received yet")
    assert handler.stats.counts["no_camera_info"] == 1
    assert handler.stats.last_errors["no_camera_info"] == frame.warning


def test_a_refused_camera_info_drops_the_model_in_force(renderer, layout, image):
    handler = handler_with_camera(WristTracker(layout), renderer)
    warning = handler.camera_info(info_message(renderer.camera, k=[0.0] * 9), False, 0.2)
    assert warning.startswith(f"{INFO} refused: ") and "intrinsics" in warning
    assert handler.camera is None and handler.stats.counts["refused_camera_info"] == 1
    assert handler.track(image, SECOND, now=1.0).warning.endswith("received yet")
    waiting = report(handler)
    assert (waiting.level, waiting.message) == (Level.WARN, f"waiting for a valid {INFO} (last {warning})")


def test_an_image_of_another_size_is_not_tracked_until_one_of_the_right_size_comes(renderer, layout, image):
    tracker = WristTracker(layout)
    handler = handler_with_camera(tracker, renderer)
    handler.arrived(now=1.0)
    frame = handler.track(cv2.resize(image, (320, 240)), SECOND, now=1.0)
    assert not frame.acknowledge and frame.result is None
    assert frame.warning == (
        f"{IMAGE} is 320x240 but {INFO} is {renderer.width}x{renderer.height}: "
        "not tracking with intrinsics of another image size"
    )
    mismatch = report(handler)
    assert (mismatch.level, mismatch.message) == (Level.ERROR, frame.warning)
    assert handler.track(image, 2 * SECOND, now=1.1).tracked
    assert handler.stats.camera_mismatch is None and report(handler, now=1.1).level == Level.OK


def test_the_same_stamp_again_is_tracked_once(renderer, layout, image):
    handler = handler_with_camera(WristTracker(layout), renderer)
    assert handler.track(image, SECOND, now=1.0).tracked
    assert handler.track(image, SECOND, now=1.1) == Frame()  # nothing to publish, nothing to log
    assert handler.stats.counts["duplicate_frames"] == 1
    assert handler.stats.counts["tracked"] == 1 and len(handler.stats.detections) == 1


@pytest.mark.parametrize(
    "error", [cv2.error("odd frame"), ValueError("bad fit"), np.linalg.LinAlgError("singular")]
)
def test_tracking_that_fails_is_counted_and_the_frame_acknowledged_without_markers(renderer, image, error):
    tracker = RaisingTrackerDouble(error)
    handler = handler_with_camera(tracker, renderer)
    frame = handler.track(image, SECOND, now=1.0)
    assert frame.acknowledge and frame.result is None and not frame.tracked
    assert frame.warning == f"tracking failed on an image: {error}"
    assert handler.stats.counts["tracking_errors"] == 1 and tracker.calls == 1


def test_a_model_that_fits_the_size_but_not_the_principal_point_is_a_mismatch(renderer, image):
    handler = handler_with_camera(RaisingTrackerDouble(CameraMismatchError("principal point off")), renderer)
    frame = handler.track(image, SECOND, now=1.0)
    assert frame == Frame(warning=f"{IMAGE} not tracked: principal point off")
    assert report(handler).level == Level.ERROR and handler.stats.counts["camera_mismatch"] == 1


def test_a_fit_the_gates_reject_is_counted_by_reason_and_still_acknowledged(renderer, layout, image):
    narrow = GateSettings(wrist_limit=np.radians(5.0), range_margin=0.0)
    handler = handler_with_camera(WristTracker(layout, gates=narrow), renderer)
    handler.arrived(now=1.0)
    frame = handler.track(image, SECOND, now=1.0)
    assert frame.acknowledge and frame.result is not None and not frame.tracked
    assert frame.result.rejection.reason == "range"
    assert frame.warning == f"fit rejected ({frame.result.rejection}): no joint state for the frame"
    assert handler.stats.counts["rejected_range"] == 1 and list(handler.stats.detections) == [0]
    rejected = report(handler)
    assert rejected.level == Level.WARN and rejected.message.startswith("fit rejected (range: ")
    assert handler.stats.rejections == {}  # named once, by that report


def test_rejections_while_tracking_are_named_in_the_next_report_only(renderer, layout, image):
    handler = handler_with_camera(WristTracker(layout), renderer)
    handler.arrived(now=1.0)
    assert handler.track(image, SECOND, now=1.0).tracked
    handler.stats.rejections["jump"] = 2  # as track() counts a rejected frame
    assert "(jump 2)" in report(handler, now=1.1).message
    assert report(handler, now=1.2).level == Level.OK


def test_an_undecodable_image_counts_as_a_frame_and_is_refused_by_name(layout):
    handler = FrameHandler(WristTracker(layout), IMAGE, INFO)
    handler.arrived(now=3.0)
    warning = handler.refuse_image(ImageFormatError("data is 10 bytes, expected 307200"))
    assert warning == f"{IMAGE} refused: data is 10 bytes, expected 307200"
    assert (handler.stats.counts["frames"], handler.stats.counts["refused_images"]) == (1, 1)
    assert dict(report(handler).values)["last_refused_images"] == warning
    assert handler.watch.last_image == 3.0
    assert "no image on" in report(handler, now=3.6).message  # silent for longer than image_timeout
