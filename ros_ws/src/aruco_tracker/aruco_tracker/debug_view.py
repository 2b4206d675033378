"""The tracker's debug image, drawn without ROS: the markers found, each fitted body's axes and the angles.

``debug_view(pixels, encoding, result, camera)`` returns a new bgr8 image (the input is not drawn on): the
detected markers' outlines and ids, the axes of every body that passed the gates (``AXIS_LENGTH`` m, x red,
y green, z blue, as OpenCV draws them), and a line of text: the filtered flexion and deviation in degrees
(green) or the reason the frame's fit was rejected (red).
"""

from __future__ import annotations

import cv2
import numpy as np

from aruco_tracker.geometry import log_so3
from aruco_tracker.layout import CameraModel
from aruco_tracker.tracker import TrackResult

AXIS_LENGTH = 0.02  # m: each body's drawn axes
_TO_BGR = {"rgb8": cv2.COLOR_RGB2BGR, "bgra8": cv2.COLOR_BGRA2BGR, "rgba8": cv2.COLOR_RGBA2BGR}
_TEXT_ORIGIN = (10, 25)  # px, the text's baseline start
GREEN, RED = (0, 255, 0), (0, 0, 255)  # BGR


def to_bgr(pixels: np.ndarray, encoding: str) -> np.ndarray:
    """A bgr8 copy of a decoded image: mono (2-D), rgb8, bgra8, rgba8 converted; bgr8 copied."""
    if pixels.ndim == 2:
        return cv2.cvtColor(pixels, cv2.COLOR_GRAY2BGR)
    if encoding in _TO_BGR:
        return cv2.cvtColor(pixels, _TO_BGR[encoding])
    return pixels.copy()


def debug_view(pixels: np.ndarray, encoding: str, result: TrackResult, camera: CameraModel) -> np.ndarray:
    """The debug image (H, W, 3) uint8 bgr8 of one tracked frame; ``camera`` is the model it was tracked
    with (the axes are projected through its K and D)."""
    canvas = to_bgr(pixels, encoding)
    if result.markers:
        corners = [marker.corners.reshape(1, 4, 2).astype(np.float32) for marker in result.markers]
        ids = np.array([[marker.id] for marker in result.markers], dtype=np.int32)
        cv2.aruco.drawDetectedMarkers(canvas, corners, ids)
    for body in result.bodies.values():
        rvec = log_so3(body.T_cam_body[:3, :3])
        cv2.drawFrameAxes(canvas, camera.K, camera.D, rvec, body.T_cam_body[:3, 3], AXIS_LENGTH)
    if result.filtered is not None:
        flexion, deviation = np.degrees(result.filtered[0]), np.degrees(result.filtered[1])
        text, colour = f"flex {flexion:+.2f} dev {deviation:+.2f} deg", GREEN
    elif result.rejection is not None:
        text, colour = f"rejected: {result.rejection.reason}", RED
    else:
        return canvas
    cv2.putText(canvas, text, _TEXT_ORIGIN, cv2.FONT_HERSHEY_SIMPLEX, 0.7, colour, 2)
    return canvas
