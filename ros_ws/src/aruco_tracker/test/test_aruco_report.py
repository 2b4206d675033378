"""The tracker's /diagnostics report as plain data: each level's case, the key/values and their order, and
the camera-silence watch (no ROS)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aruco_tracker.angles import WristAngles
from aruco_tracker.gates import REASONS, Rejection
from aruco_tracker.report import COUNTERS, ImageWatch, Level, TrackingStats, tracker_report
from aruco_tracker.tracker import TrackResult

IMAGE, INFO = "/left/camera/image_raw", "/left/camera/camera_info"


def report(stats: TrackingStats, now: float = 10.0, **changes):
    arguments = {
        "image_topic": IMAGE,
        "camera_info_topic": INFO,
        "camera_known": True,
        "silent_for": None,
        "lost_warn_after": 0.5,
        "rejections": {},
        **changes,
    }
    return tracker_report(stats, now, **arguments)


def tracking(now: float = 10.0) -> TrackingStats:
    """Stats of a node that tracked both bodies at ``now``."""
    stats = TrackingStats()
    stats.counts["frames"] = stats.counts["tracked"] = 1
    stats.last_tracked = now
    stats.last_result = TrackResult(stamp=1.0, angles=WristAngles(0.1, -0.2, 0.00123, np.eye(4)))
    return stats


def test_levels_are_diagnostic_msgs_numbers():
    assert [int(level) for level in (Level.OK, Level.WARN, Level.ERROR)] == [0, 1, 2]


def test_tracking_both_bodies_is_ok():
    result = report(tracking(), now=10.2)
    assert (result.level, result.message) == (Level.OK, "tracking base and hand")


def test_silent_images_are_an_error_before_everything_else():
    stats = tracking()
    stats.camera_mismatch = "of another size"
    result = report(stats, camera_known=False, silent_for=1.234)
    assert result.level == Level.ERROR
    assert result.message == (
        f"no image on {IMAGE} for 1.23 s: is the camera (or the simulator) running? No wrist angles published"
    )


def test_without_a_camera_model_it_waits_and_names_the_last_refusal():
    stats = TrackingStats()
    assert (report(stats, camera_known=False).level, report(stats, camera_known=False).message) == (
        Level.WARN,
        f"waiting for a valid {INFO}",
    )
    stats.refuse("refused_camera_info", f"{INFO} refused: k is zero")
    assert report(stats, camera_known=False).message == (
        f"waiting for a valid {INFO} (last {INFO} refused: k is zero)"
    )


def test_an_image_of_another_size_is_an_error_with_its_reason():
    stats = tracking()
    stats.camera_mismatch = f"{IMAGE} is 1280x720 but {INFO} is 640x480"
    result = report(stats)
    assert (result.level, result.message) == (Level.ERROR, stats.camera_mismatch)


def test_no_image_yet_is_a_warning():
    result = report(TrackingStats())
    assert (result.level, result.message) == (Level.WARN, f"no images on {IMAGE} yet")


def test_bodies_never_tracked_or_lost_for_longer_than_the_limit_are_named():
    stats = TrackingStats()
    stats.counts["frames"] = 3
    assert report(stats).message == "body lost (base, hand): no wrist angles published"
    stats = tracking(now=10.0)
    stats.last_result = TrackResult(stamp=2.0)  # nothing found
    assert report(stats, now=10.4).level == Level.OK  # within lost_warn_after
    lost = report(stats, now=10.6)
    assert (lost.level, lost.message) == (Level.WARN, "body lost (base, hand): no wrist angles published")


def test_a_last_frame_rejected_says_why():
    stats = tracking(now=0.0)
    stats.last_result = TrackResult(stamp=2.0, rejection=Rejection("jump", "0.5 rad in 0.01 s"))
    result = report(stats, now=5.0)
    assert (result.level, result.message) == (
        Level.WARN,
        "fit rejected (jump: 0.5 rad in 0.01 s): no wrist angles published",
    )


def test_rejections_since_the_last_report_warn_while_tracking():
    result = report(tracking(), rejections={"jump": 2, "range": 1})
    assert result.level == Level.WARN
    assert result.message == (
        "tracking, but fits rejected since the last report (jump 2, range 1): no joint state for those frames"
    )


def test_the_rejections_are_taken_once():
    stats = TrackingStats()
    stats.rejections["jump"] = 3
    assert stats.take_rejections() == {"jump": 3}
    assert stats.take_rejections() == {}


def test_every_counter_and_last_refusal_is_reported_in_order():
    stats = tracking()
    stats.refuse("tracking_errors", "tracking failed on an image: boom")
    stats.refuse("refused_images", "first")
    stats.refuse("refused_images", "second")
    stats.latencies.extend([0.010, 0.030])
    stats.reprojection.extend([0.2, 0.4])
    stats.detections.extend([1, 1, 0, 1])
    values = report(stats).values
    keys = [key for key, _ in values]
    assert keys == [
        "image_topic",
        "torsion_rad",
        "detection_rate",
        "reprojection_error_px",
        "latency_mean_ms",
        "latency_max_ms",
        *COUNTERS,
        "last_tracking_errors",
        "last_refused_images",
    ]
    assert {f"rejected_{reason}" for reason in REASONS} <= set(COUNTERS)
    shown = dict(values)
    assert shown["image_topic"] == IMAGE
    assert shown["torsion_rad"] == "0.00123"
    assert shown["detection_rate"] == "0.750"
    assert shown["reprojection_error_px"] == "0.300"
    assert (shown["latency_mean_ms"], shown["latency_max_ms"]) == ("20.00", "30.00")
    assert (shown["refused_images"], shown["last_refused_images"]) == ("2", "second")
    assert shown["tracking_errors"] == "1"


def test_empty_windows_are_reported_as_such():
    shown = dict(report(TrackingStats()).values)
    assert shown["torsion_rad"] == "unknown"
    assert shown["detection_rate"] == "0.000"
    assert math.isnan(float(shown["reprojection_error_px"]))
    assert (shown["latency_mean_ms"], shown["latency_max_ms"]) == ("0.00", "0.00")
    assert all(shown[counter] == "0" for counter in COUNTERS)


def test_the_windows_keep_the_last_hundred_frames():
    stats = TrackingStats()
    stats.detections.extend([0] * 100 + [1] * 100)
    assert np.mean(stats.detections) == 1.0


def test_the_image_watch_reports_the_silence_once_when_it_starts_and_once_when_it_ends():
    watch = ImageWatch(IMAGE)
    assert watch.check(100.0, timeout=0.5) is None  # no image yet: nothing stopped
    watch.image(100.0)
    assert watch.check(100.4, timeout=0.5) is None
    assert watch.silent_for(100.75, timeout=0.5) == pytest.approx(0.75)
    assert watch.check(100.75, timeout=0.5) == (
        Level.ERROR,
        f"no image on {IMAGE} for 0.75 s: is the camera (or the simulator) running?",
    )
    assert watch.check(101.0, timeout=0.5) is None  # said once
    watch.image(101.1)
    assert watch.silent_for(101.2, timeout=0.5) is None
    assert watch.check(101.2, timeout=0.5) == (Level.OK, f"images on {IMAGE} again")
    assert watch.check(101.3, timeout=0.5) is None
