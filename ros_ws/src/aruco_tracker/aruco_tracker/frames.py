"""The tracker node's handling of its inputs, without ROS: the camera model in force, the checks an image
passes before it is tracked, and what the node has seen (for /diagnostics).

A camera_info whose intrinsics do not fit its own size is refused and the model in force dropped (no tracking
with an older one until a valid one comes). An image is tracked only with a camera model of its size
(``camera_mismatch`` otherwise, ERROR on /diagnostics) and only once per stamp (a publisher re-sending what
it thinks was lost: ``duplicate_frames``), so the filter sees each image once. OpenCV or the solver failing
on an odd frame is counted (``tracking_errors``), never raised: no node dies on input. A fit the gates
reject is counted by reason (``rejected_<reason>``).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from aruco_tracker.camera_info import CameraInfoError, CameraMismatchError, camera_model_from_info
from aruco_tracker.layout import CameraModel
from aruco_tracker.report import ImageWatch, Report, TrackingStats, tracker_report
from aruco_tracker.tracker import TrackResult, WristTracker


@dataclass(frozen=True)
class Frame:
    """What one image gives the node to publish and log."""

    result: TrackResult | None = None  # None: not tracked (refused, a duplicate, or tracking failed)
    warning: str | None = None  # a refusal, already counted, to log
    acknowledge: bool = False  # aruco/markers goes out for the frame (result's markers, or none)

    @property
    def tracked(self) -> bool:
        """Both bodies fitted and passed: the frame has wrist angles (a joint state)."""
        return self.result is not None and self.result.angles is not None


class FrameHandler:
    """The camera model and tracker in force, and the checks and counts around ``tracker.process``.

    Times are on the steady clock (s); topic names are those the node resolved, for the messages.
    """

    def __init__(self, tracker: WristTracker, image_topic: str, camera_info_topic: str) -> None:
        self.tracker = tracker  # swapped whole by a parameter change
        self.image_topic = image_topic
        self.camera_info_topic = camera_info_topic
        self.camera: CameraModel | None = None
        self.stats = TrackingStats()
        self.watch = ImageWatch(image_topic)
        self._last_stamp_ns: int | None = None  # stamp of the last image tracked

    def camera_info(self, info, rectified: bool, max_principal_point_offset: float) -> str | None:
        """Take a sensor_msgs/CameraInfo (duck-typed) as the camera model; the refusal (counted) if it
        cannot be used, which drops the model in force."""
        try:
            self.camera = camera_model_from_info(
                info, rectified=rectified, max_principal_point_offset=max_principal_point_offset
            )
        except CameraInfoError as error:
            self.camera = None
            return self.stats.refuse("refused_camera_info", f"{self.camera_info_topic} refused: {error}")
        return None

    def arrived(self, now: float) -> None:
        """An image came (before it is decoded: a refused one counts as a frame too)."""
        self.watch.image(now)
        self.stats.counts["frames"] += 1

    def refuse_image(self, error: Exception) -> str:
        """An image that could not be decoded: counted; returns the warning."""
        return self.stats.refuse("refused_images", f"{self.image_topic} refused: {error}")

    def track(self, gray: np.ndarray, stamp_ns: int, now: float) -> Frame:
        """Track one decoded image (uint8, 2-D) stamped ``stamp_ns`` (ns), arrived at ``now``."""
        stats = self.stats
        if self.camera is None:
            return Frame(
                warning=stats.refuse(
                    "no_camera_info",
                    f"{self.image_topic} dropped: no valid {self.camera_info_topic} received yet",
                )
            )
        if (gray.shape[1], gray.shape[0]) != (self.camera.width, self.camera.height):
            stats.camera_mismatch = (
                f"{self.image_topic} is {gray.shape[1]}x{gray.shape[0]} but {self.camera_info_topic} is "
                f"{self.camera.width}x{self.camera.height}: not tracking with intrinsics of another image size"
            )
            return Frame(warning=stats.refuse("camera_mismatch", stats.camera_mismatch))
        stats.camera_mismatch = None
        if stamp_ns == self._last_stamp_ns:
            stats.counts["duplicate_frames"] += 1
            return Frame()
        self._last_stamp_ns = stamp_ns
        try:
            result = self.tracker.process(gray, stamp_ns * 1e-9, self.camera)
        except CameraMismatchError as error:  # checked above; the core checks again (principal point)
            stats.camera_mismatch = f"{self.image_topic} not tracked: {error}"
            return Frame(warning=stats.refuse("camera_mismatch", stats.camera_mismatch))
        except (cv2.error, ValueError, np.linalg.LinAlgError) as error:
            # the frame was handled: acknowledged with no markers from it
            warning = stats.refuse("tracking_errors", f"tracking failed on an image: {error}")
            return Frame(warning=warning, acknowledge=True)
        frame = Frame(result=result, acknowledge=True)
        stats.detections.append(1 if frame.tracked else 0)
        if frame.tracked:
            stats.counts["tracked"] += 1
            stats.last_tracked = now
            stats.reprojection.append(max(body.reprojection_error for body in result.bodies.values()))
        elif result.rejection is not None:  # a fit the gates refused: no joint state, counted by reason
            reason = result.rejection.reason
            stats.rejections[reason] = stats.rejections.get(reason, 0) + 1
            frame = Frame(
                result=result,
                warning=stats.refuse(
                    f"rejected_{reason}", f"fit rejected ({result.rejection}): no joint state for the frame"
                ),
                acknowledge=True,
            )
        stats.last_result = result
        return frame

    def published(self, latency: float, debug_image: bool) -> None:
        """A tracked frame's outputs are out, ``latency`` s after its callback began (decoding included)."""
        self.stats.latencies.append(latency)
        if debug_image:
            self.stats.counts["debug_images"] += 1

    def report(self, now: float, image_timeout: float, lost_warn_after: float) -> Report:
        """The /diagnostics report now; the rejections it names are not named again."""
        return tracker_report(
            self.stats,
            now,
            image_topic=self.image_topic,
            camera_info_topic=self.camera_info_topic,
            camera_known=self.camera is not None,
            silent_for=self.watch.silent_for(now, image_timeout),
            lost_warn_after=lost_warn_after,
            rejections=self.stats.take_rejections(),
        )
