"""The tracking pipeline for one camera image: detect -> marker poses -> body poses -> gates -> wrist angles
-> filter.

``WristTracker.process(gray, stamp, camera)`` returns a ``TrackResult``. If either body is not seen there are
no angles (``angles is None``): the tracker never extrapolates a made-up measurement, and the filter is
restarted when the bodies have been lost for longer than ``FilterSettings.max_gap``. Markers whose edges look
partly hidden (``detection.MarkerDetector.detect_checked``) are left out of the body fits. Every fit then
passes the gates of ``aruco_tracker.gates`` (reprojection, range, jump) or the frame is rejected: no angles,
``rejection`` says why, the filter is not fed and the rejected poses seed nothing. A camera model that does
not fit the image raises ``CameraMismatchError`` before anything is tracked.

Markers are found in one of two ways (``TrackResult.full_search`` says which). A full search runs the ArUco
detector over the whole image. Between full searches, while both bodies were fitted in the frame before,
the markers are tracked instead, which costs about a third of the detector: the markers the body fits can
use are projected from their bodies' predicted poses (the last frame's screw motion once more), their
corners are refined on the new image by the same edge fits and checked by the same damage checks, and each
must read as its own id (every cell, ``marker_check``) with no edge profile of low contrast. A marker seen in
the frame before or by the last full search that is not found so (out of view, hidden, newly damaged,
covered at an edge, or moved further than its prediction) makes the frame a full search at once, on the
same image; so does every ``FULL_SEARCH_EVERY``-th frame, where markers of other ids, duplicate ids and
markers no prediction showed come in. The body fits, gates and filter are the same either way.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from aruco_tracker.angles import WristAngles, angles_from_transform, base_to_tip_with
from aruco_tracker.camera_info import MAX_PRINCIPAL_POINT_OFFSET, check_camera_fits
from aruco_tracker.detection import DetectorSettings, MarkerDetector
from aruco_tracker.gates import GateSettings, Rejection, check_body, check_jump, check_range, validate_gates
from aruco_tracker.geometry import invert
from aruco_tracker.kalman import ConstantVelocityKalman
from aruco_tracker.layout import CameraModel, Layout, Marker
from aruco_tracker.pose import (
    MAX_VIEWING_ANGLE,
    PREFERRED_VIEWING_ANGLE,
    BodyPose,
    MarkerPose,
    solve_body,
    solve_marker,
    viewing_angles,
)


@dataclass(frozen=True)
class FilterSettings:
    acceleration_density: float = 2.0  # q of the constant-velocity model (rad²/s³)
    measurement_std: float = 0.0015  # σ of one frame's angle measurement (rad)
    max_gap: float = 0.5  # s without a measurement after which the filter restarts


#: markers are tracked from frame to frame, with a full-image search at least every FULL_SEARCH_EVERY frames
#: (and in any frame where a marker of the frame before is not found again)
FULL_SEARCH_EVERY = 10
#: between full searches, the markers looked for are those the body fits can use, as the bodies' predicted
#: poses show them (within pose.PREFERRED_VIEWING_ANGLE if the body has any there, else pose.MAX_VIEWING_ANGLE),
#: with this margin for the prediction's error (rad)
TRACK_ANGLE_MARGIN = float(np.radians(2.0))
#: ... whose predicted corners all lie this far inside the image (px): its edge profiles reach past them
TRACK_IMAGE_MARGIN = 6.0
#: a tracked marker's weakest edge profile must have this much of its median profile's contrast (0.82–0.99
#: on the benchmark's clean views; 0.6–0.7 where the hand starts to cover a base marker, which the detector
#: then misses while its corners are 0.25–0.35 px off, too little for the damage checks)
TRACK_MIN_CONTRAST = 0.75


def _rigid_inverse(T: np.ndarray) -> np.ndarray:
    """T⁻¹ = [Rᵀ, −Rᵀ t; 0 1] (geometry.invert, without its general-purpose set-up)."""
    inverse = np.empty((4, 4))
    inverse[:3, :3] = T[:3, :3].T
    inverse[:3, 3] = -(T[:3, :3].T @ T[:3, 3])
    inverse[3] = (0.0, 0.0, 0.0, 1.0)
    return inverse


def _screw_power(T: np.ndarray, scale: float) -> np.ndarray:
    """T^scale: the rigid motion along the same screw as T (rotation vector and translation through SE(3)'s
    exponential coordinates), ``scale`` times as far."""
    omega = cv2.Rodrigues(T[:3, :3])[0].reshape(3)

    def left_jacobian(w: np.ndarray) -> np.ndarray:  # V(ω): t = V u for the twist (ω, u)
        theta = float(np.sqrt(w @ w))
        K = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
        if theta < 1e-9:
            return np.eye(3) + 0.5 * K
        return np.eye(3) + (1.0 - np.cos(theta)) / theta**2 * K + (theta - np.sin(theta)) / theta**3 * (K @ K)

    u = np.linalg.solve(left_jacobian(omega), T[:3, 3])
    scaled = np.eye(4)
    scaled[:3, :3] = cv2.Rodrigues(scale * omega)[0]
    scaled[:3, 3] = left_jacobian(scale * omega) @ (scale * u)
    return scaled


def _reprojection_errors(
    markers: list[Marker], corners: dict[int, np.ndarray], T_cam_body: np.ndarray, camera: CameraModel
) -> dict[int, float]:
    """Per marker, the RMS distance (px) of its corners from their projection with the body at
    ``T_cam_body``."""
    object_points = np.concatenate([marker.corners_in_body for marker in markers]).reshape(-1, 1, 3)
    rvec = cv2.Rodrigues(T_cam_body[:3, :3])[0]
    projected = cv2.projectPoints(object_points, rvec, T_cam_body[:3, 3], camera.K, camera.D)[0]
    residual = projected.reshape(-1) - np.concatenate([corners[marker.id] for marker in markers]).reshape(-1)
    squares = (residual * residual).reshape(-1, 8).sum(axis=1)
    return {marker.id: float(np.sqrt(square / 4.0)) for marker, square in zip(markers, squares, strict=True)}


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
    full_search: bool = True  # the detector searched the whole image (else the markers were tracked)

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
        self._markers = layout.markers
        self._body_to_disc = (
            invert(layout.bodies["base"].T_disc_body),
            invert(layout.bodies["hand"].T_disc_body),
        )
        # per body, its seeds in the last two frames when both had one: (stamp, T_cam_body) pairs
        self._motion: dict[str, tuple[tuple[float, np.ndarray] | None, tuple[float, np.ndarray]]] = {}
        self._observed_ids: set[int] = set()  # layout markers of the frame before
        self._damaged_ids: set[int] = set()  # ... and those of them that looked partly hidden
        self._fitted_ids: set[int] = set()  # ... and those the bodies it seeded were fitted through
        self._full_search_ids: set[int] = set()  # the markers the last full search found
        self._frames_since_full_search = 0

    def process(self, gray: np.ndarray, stamp: float, camera: CameraModel) -> TrackResult:
        """Track one image (uint8, 2-D) taken at ``stamp`` (s) with ``camera``'s intrinsics.

        Raises ``CameraMismatchError`` (a ValueError) if ``camera`` is not a model of this image's size.
        """
        check_camera_fits(camera, gray.shape[1], gray.shape[0], self.max_principal_point_offset)
        result = TrackResult(stamp=stamp)
        # where the bodies fitted in the frame before are now, at constant (screw) velocity
        predicted = {name: self._predicted_pose(name, stamp) for name in self._motion}
        tracked = self._track(gray, predicted, camera)
        if tracked is None:
            ids, corners, damaged = self.detector.detect_checked(gray)
            self._frames_since_full_search = 0
            self._full_search_ids = set(ids.tolist())
        else:
            ids, corners, damaged = tracked
            result.full_search = False
            self._frames_since_full_search += 1
        layout_markers = self._markers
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
            elif name in predicted:
                previous = predicted[name]  # nearer than the last pose: a better seed and hint
            body_pose = solve_body(body, fitted, camera, previous, solve_markers, track=seen_last_frame)
            if body_pose is not None:
                rejection = check_body(body_pose, self.gates)
                if rejection is None:
                    result.bodies[name] = body_pose
                else:
                    result.rejected_bodies[name] = body_pose
                    result.rejection = result.rejection or rejection
        if not result.missing_bodies:
            angles = angles_from_transform(
                base_to_tip_with(
                    result.bodies["base"].T_cam_body, result.bodies["hand"].T_cam_body, *self._body_to_disc
                )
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
                seeded_before = self._previous_body.get(name, (None, 0.0, False))[2]
                last = self._motion[name][1] if seeded_before and name in self._motion else None
                self._motion[name] = (last, (stamp, body_pose.T_cam_body))
                self._previous_body[name] = (body_pose.T_cam_body, stamp, True)
                # the body's markers in view take their pose from its fit, those left out of it too (seen
                # obliquely or partly hidden, their own corners would give a poorer one): their error is how
                # far their corners are from where the fit puts them
                in_view = [marker for marker in self.layout.bodies[name].markers if marker.id in observed]
                errors = dict(body_pose.marker_errors)
                left_out = [marker for marker in in_view if marker.id not in errors]
                if left_out:
                    errors.update(_reprojection_errors(left_out, observed, body_pose.T_cam_body, camera))
                for marker in in_view:
                    T_cam_marker = body_pose.T_cam_body @ marker.T_body_marker
                    solved[marker.id] = MarkerPose(
                        marker.id, observed[marker.id], T_cam_marker, errors[marker.id]
                    )
            else:
                self._motion.pop(name, None)
                if name in self._previous_body:  # kept as a hint for re-acquisition, not as a tracking seed
                    self._previous_body[name] = (*self._previous_body[name][:2], False)
        unfitted = [marker_id for marker_id in observed if marker_id not in solved]  # their bodies not fitted
        solve_markers(unfitted)
        result.markers = [solved[marker_id] for marker_id in observed]
        self._previous_marker = {marker_id: pose.T_cam_marker for marker_id, pose in solved.items()}
        self._observed_ids, self._damaged_ids = set(observed), set(result.damaged_ids)
        self._fitted_ids = {
            marker_id for body_pose in seeds.values() for marker_id in body_pose.marker_errors
        }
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

    def _predicted_pose(self, name: str, stamp: float) -> np.ndarray:
        """The body's pose at ``stamp`` from its last two seeds, moving on by the same screw motion (the
        camera-frame increment between them, scaled to the time elapsed): exact for a steady turn about a
        fixed axis, which the hand's swing about the wrist nearly is (extrapolating its rotation and
        translation apart misses the arc of its translation: 0.18 px more at the hand's corners here); or
        its last seed alone."""
        before, (last_stamp, T_last) = self._motion[name]
        if before is None or last_stamp <= before[0]:
            return T_last
        before_stamp, T_before = before
        scale = (stamp - last_stamp) / (last_stamp - before_stamp)
        increment = T_last @ _rigid_inverse(T_before)
        if abs(scale - 1.0) > 1e-6:  # frames not evenly spaced: the increment's screw, scaled
            increment = _screw_power(increment, scale)
        return increment @ T_last

    def _track(
        self, gray: np.ndarray, predicted: dict[str, np.ndarray], camera: CameraModel
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The markers found where the bodies' predicted poses put them (those the fits can use), as
        ``detect_checked`` gives them (ids, corners, damaged), or None when this frame needs a full search: the
        last one was FULL_SEARCH_EVERY frames ago, a body was not fitted in the frame before, or a marker of
        the frame before that is looked for is not found again (out of view, not read as its id, newly
        damaged or weakened, or too far from its prediction)."""
        if (
            not self.detector.can_track
            or self._frames_since_full_search >= FULL_SEARCH_EVERY - 1
            or any(name not in predicted for name in self.layout.bodies)
        ):
            return None
        ids, points = [], []
        for name, body in self.layout.bodies.items():
            T_cam_body = predicted[name]
            angles = viewing_angles(body.markers, T_cam_body)
            # the markers the body's fit can use: those within the preferred viewing angle when it has any
            # (undamaged in the frame before), else those within the limit (solve_body), and those its last fit
            # used; others are neither looked for nor reported until the next full search
            fittable = [
                angle
                for marker, angle in zip(body.markers, angles.tolist(), strict=True)
                if marker.id not in self._damaged_ids
            ]
            preferred = bool(fittable) and min(fittable) <= PREFERRED_VIEWING_ANGLE
            limit = PREFERRED_VIEWING_ANGLE if preferred else MAX_VIEWING_ANGLE
            looked_for = [
                marker
                for marker, angle in zip(body.markers, angles.tolist(), strict=True)
                if angle <= limit + TRACK_ANGLE_MARGIN or marker.id in self._fitted_ids
            ]
            if not looked_for:
                continue
            ids.extend(marker.id for marker in looked_for)
            corners_in_body = np.concatenate([marker.corners_in_body for marker in looked_for])
            points.append(corners_in_body @ T_cam_body[:3, :3].T + T_cam_body[:3, 3])
        if not ids:
            return None
        points = np.concatenate(points)
        in_front = points[:, 2] > 1e-3
        pixels = cv2.projectPoints(points.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), camera.K, camera.D)[
            0
        ].reshape(-1, 4, 2)
        margin = TRACK_IMAGE_MARGIN
        inside = (
            in_front.reshape(-1, 4)
            & (pixels[..., 0] >= margin)
            & (pixels[..., 1] >= margin)
            & (pixels[..., 0] <= gray.shape[1] - 1 - margin)
            & (pixels[..., 1] <= gray.shape[0] - 1 - margin)
        ).all(axis=1)
        # required: seen in the frame before or by the last full search (a marker the detector saw is not
        # let go of between full searches); others are taken if found
        seen = self._observed_ids | self._full_search_ids
        required = np.array([marker_id in seen for marker_id in ids])
        if not inside[required].all():
            return None
        ids, pixels, required = np.array(ids)[inside], pixels[inside], required[inside]
        corners, damaged, decodes, weakest = self.detector.track_checked(gray, ids, pixels)
        # found: read as its id, and either clean (no damage, no edge profile weaker than TRACK_MIN_CONTRAST) or
        # damaged as it was in the frame before (a damage the last full search saw, still there: left out of
        # the fits anyway). A new damage may as well be a poor prediction, and a weak profile something
        # covering part of the marker, which the detector (its contours broken) may not see it through, or
        # whose corners a pass from elsewhere puts elsewhere: those the full search settles
        damaged_before = np.array([marker_id in self._damaged_ids for marker_id in ids.tolist()])
        found = decodes & np.where(damaged, damaged_before, weakest >= TRACK_MIN_CONTRAST)
        if not found[required].all():
            return None
        return ids[found], corners[found], damaged[found]
