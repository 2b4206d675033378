"""The tracking pipeline for one camera image: detect -> marker poses -> body poses -> gates -> wrist angles
-> filter.

``WristTracker.process(gray, stamp, camera)`` returns a ``TrackResult``. If either body is not seen there are
no angles (``angles is None``): the tracker never extrapolates a made-up measurement, and the filter is
restarted when the bodies have been lost for longer than ``FilterSettings.max_gap``. Markers whose edges look
partly hidden (``detection.MarkerDetector.detect_checked``) are left out of the body fits. Every fit then
passes the gates of ``aruco_tracker.gates`` (reprojection, range, jump) or the frame is rejected: no angles,
``rejection`` says why, the filter is not fed and the rejected poses seed nothing. A camera model that does
not fit the image raises ``CameraMismatchError`` before anything is tracked.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from aruco_tracker.angles import WristAngles, wrist_angles
from aruco_tracker.camera_info import MAX_PRINCIPAL_POINT_OFFSET, check_camera_fits
from aruco_tracker.detection import DetectorSettings, MarkerDetector
from aruco_tracker.gates import GateSettings, Rejection, check_body, check_jump, check_range, validate_gates
from aruco_tracker.kalman import ConstantVelocityKalman
from aruco_tracker.layout import CameraModel, Layout
from aruco_tracker.pose import BodyPose, MarkerPose, solve_body, solve_marker


@dataclass(frozen=True)
class FilterSettings:
    acceleration_density: float = 2.0  # q of the constant-velocity model (rad²/s³)
    measurement_std: float = 0.0015  # σ of one frame's angle measurement (rad)
    max_gap: float = 0.5  # s without a measurement after which the filter restarts


#: search only around the last frame's markers (margin: this fraction of the window plus 24 px a side), with a
#: full-image search every FULL_SEARCH_EVERY frames and whenever a body or marker was missed
ROI_MARGIN = 0.25
FULL_SEARCH_EVERY = 10


@dataclass
class TrackResult:
    stamp: float
    markers: list[MarkerPose] = field(default_factory=list)
    bodies: dict[str, BodyPose] = field(default_factory=dict)  # fits that passed the reprojection gate
    unknown_ids: list[int] = field(default_factory=list)  # detected ids not in the layout
    damaged_ids: list[int] = field(default_factory=list)  # layout markers that look partly hidden: not fitted
    angles: WristAngles | None = None  # the raw measurement of this frame (None if lost or rejected)
    filtered: np.ndarray | None = None  # (2,) flexion, deviation (rad), Kalman
    rates: np.ndarray | None = None  # (2,) rad/s, Kalman
    covariance: np.ndarray | None = None  # (2, 2, 2) per-joint [angle, rate] covariance
    rejection: Rejection | None = None  # why this frame's fit was rejected (then no angles)
    rejected_bodies: dict[str, BodyPose] = field(default_factory=dict)  # fits the reprojection gate refused
    rejected_angles: WristAngles | None = None  # the measurement the range or jump gate refused

    @property
    def lost_bodies(self) -> list[str]:
        """Bodies not found at all (a body whose fit was rejected is in ``rejected_bodies``)."""
        return [
            name for name in ("base", "hand") if name not in self.bodies and name not in self.rejected_bodies
        ]

    @property
    def missing_bodies(self) -> list[str]:
        """Bodies without an accepted fit: lost or rejected."""
        return [name for name in ("base", "hand") if name not in self.bodies]


class WristTracker:
    def __init__(
        self,
        layout: Layout,
        detector: DetectorSettings | None = None,
        filtering: FilterSettings | None = None,
        gates: GateSettings | None = None,
        max_principal_point_offset: float = MAX_PRINCIPAL_POINT_OFFSET,
    ):
        self.layout = layout
        detector = detector or DetectorSettings(dictionary=layout.dictionary)
        self.detector = MarkerDetector(detector)
        self.filter_settings = filtering or FilterSettings()
        self.gates = gates or GateSettings()
        validate_gates(self.gates)
        self.max_principal_point_offset = max_principal_point_offset
        settings = self.filter_settings
        self.filter = ConstantVelocityKalman(2, settings.acceleration_density, settings.measurement_std**2)
        self._previous_marker: dict[int, np.ndarray] = {}
        self._previous_body: dict[str, tuple[np.ndarray, float, bool]] = {}  # pose, stamp, seen last frame
        self._last_measurement_time: float | None = None
        self._last_accepted: WristAngles | None = None  # the jump gate's reference
        self._roi: tuple[int, int, int, int] | None = None
        self._seen_on_full_search: set[int] = set()
        self._frames_since_full_search = 0

    def process(self, gray: np.ndarray, stamp: float, camera: CameraModel) -> TrackResult:
        """Track one image (uint8, 2-D) taken at ``stamp`` (s) with ``camera``'s intrinsics.

        Raises ``CameraMismatchError`` (a ValueError) if ``camera`` is not a model of this image's size.
        """
        check_camera_fits(camera, gray.shape[1], gray.shape[0], self.max_principal_point_offset)
        result = TrackResult(stamp=stamp)
        roi = self._roi if self._frames_since_full_search < FULL_SEARCH_EVERY else None
        ids, corners, damaged = self.detector.detect_checked(gray, roi)
        self._frames_since_full_search = 0 if roi is None else self._frames_since_full_search + 1
        layout_markers = self.layout.markers
        observed: dict[int, np.ndarray] = {}  # id -> corners (4, 2) px
        for marker_id, marker_corners, hidden in zip(ids.tolist(), corners, damaged.tolist(), strict=True):
            if marker_id not in layout_markers or marker_id in observed:
                result.unknown_ids.append(marker_id)  # foreign marker, or a duplicate id in view: not trusted
                continue
            observed[marker_id] = marker_corners
            if hidden:
                result.damaged_ids.append(marker_id)
        fitted = {marker_id: c for marker_id, c in observed.items() if marker_id not in result.damaged_ids}
        solved: dict[int, MarkerPose] = {}  # IPPE solutions, computed only where needed

        def solve_markers(marker_ids) -> dict[int, MarkerPose]:
            for marker_id in marker_ids:
                if marker_id not in solved:
                    size = layout_markers[marker_id][1].size
                    hint = self._previous_marker.get(marker_id)
                    solved[marker_id] = solve_marker(marker_id, observed[marker_id], size, camera, hint)
            return {marker_id: solved[marker_id] for marker_id in marker_ids}

        for name, body in self.layout.bodies.items():
            previous, seen_at, seen_last_frame = self._previous_body.get(name, (None, -np.inf, False))
            if stamp - seen_at > self.filter_settings.max_gap:
                previous = None  # too old to hint at anything
            body_pose = solve_body(body, fitted, camera, previous, solve_markers, track=seen_last_frame)
            if body_pose is not None:
                rejection = check_body(body_pose, self.gates)
                if rejection is None:
                    result.bodies[name] = body_pose
                else:
                    result.rejected_bodies[name] = body_pose
                    result.rejection = result.rejection or rejection
        if not result.missing_bodies:
            angles = wrist_angles(
                result.bodies["base"].T_cam_body, result.bodies["hand"].T_cam_body, self.layout
            )
            previous_stamp = self._last_measurement_time if self._last_measurement_time is not None else stamp
            result.rejection = check_range(angles, self.gates) or check_jump(
                angles, stamp, self._last_accepted, previous_stamp, self.gates
            )
            if result.rejection is None:
                result.angles = angles
            else:
                result.rejected_angles = angles
        # what seeds the next frame: the bodies of an accepted measurement, or a body fit that passed its gate
        # when the other body is missing; nothing from a frame whose measurement the range or jump gate refused
        seeds = {} if result.rejected_angles is not None else result.bodies
        for name in self.layout.bodies:
            if name in seeds:
                body_pose = seeds[name]
                self._previous_body[name] = (body_pose.T_cam_body, stamp, True)
                for marker in self.layout.bodies[name].markers:  # markers of the fit take their pose from it
                    if marker.id in body_pose.marker_errors:
                        T_cam_marker = body_pose.T_cam_body @ marker.T_body_marker
                        error = body_pose.marker_errors[marker.id]
                        solved[marker.id] = MarkerPose(marker.id, observed[marker.id], T_cam_marker, error)
            elif name in self._previous_body:  # kept as a hint for re-acquisition, not as a tracking seed
                self._previous_body[name] = (*self._previous_body[name][:2], False)
        solve_markers([marker_id for marker_id in observed if marker_id not in solved])  # left out of fits
        result.markers = [solved[marker_id] for marker_id in observed]
        self._previous_marker = {marker_id: pose.T_cam_marker for marker_id, pose in solved.items()}
        self._roi = self._next_roi(gray.shape, result, roi)
        if result.angles is None:
            if (
                self._last_measurement_time is not None
                and stamp - self._last_measurement_time > self.filter_settings.max_gap
            ):
                self.filter.reset()
            return result
        if (
            self._last_measurement_time is not None
            and stamp - self._last_measurement_time > self.filter_settings.max_gap
        ):
            self.filter.reset()
        state, covariance = self.filter.update(
            stamp, np.array([result.angles.flexion, result.angles.deviation])
        )
        self._last_measurement_time = stamp
        self._last_accepted = result.angles
        result.filtered, result.rates, result.covariance = state[:, 0], state[:, 1], covariance
        return result

    def _next_roi(self, shape, result: TrackResult, roi) -> tuple[int, int, int, int] | None:
        """Search window for the next frame: around this frame's markers, or None (full image) after a
        miss."""
        seen = {marker.id for marker in result.markers}
        if roi is None:
            self._seen_on_full_search = seen
        elif not self._seen_on_full_search <= seen:
            return (
                None  # a marker of the last full search is missing in the window: look everywhere next time
            )
        if result.missing_bodies:
            return None
        corners = np.concatenate([marker.corners for marker in result.markers])
        low, high = corners.min(axis=0), corners.max(axis=0)
        margin = ROI_MARGIN * (high - low) + 24.0
        x0, y0 = np.maximum(np.floor(low - margin), 0).astype(int)
        x1, y1 = np.minimum(np.ceil(high + margin), [shape[1], shape[0]]).astype(int)
        return int(x0), int(y0), int(x1), int(y1)
