"""Marker and body poses from detected corners (perspective-n-point).

Single marker: ``cv2.solvePnPGeneric`` with ``SOLVEPNP_IPPE_SQUARE`` returns the two poses a square admits
(the planar ambiguity: the tilt can flip about the line of sight), with their reprojection errors.

Body, acquisition: the least ambiguous visible marker's two IPPE solutions give starting body poses
T_cam_body = T_cam_marker · T_body_marker⁻¹, and so does the previous frame's pose if there is one; each is
refined by Levenberg–Marquardt over all the body's visible corners at once (one PnP over the whole, generally
non-planar, body). The fit with the lowest RMS reprojection error wins (the other markers settle the ambiguity
of any one); when two fit alike (a body seen through one small marker) the one nearer the previous pose wins
(temporal consistency).

Body, tracking (a pose from the previous frame or predicted from the frames before, two or more usable
markers): that pose seeds the fit directly (Gauss–Newton on the weighted error: ``refine_body``'s ``near``);
the result is kept only if it reprojects within ``TRACKING_MAX_RMS`` with no outlier marker and the same
markers usable from the new pose, else the frame goes through acquisition.

In both, markers seen obliquely are left out, those nearly so weigh less (``corner_weights``), and partly
hidden markers are dropped by their reprojection error (see ``solve_body``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np

from aruco_tracker.geometry import invert, transform
from aruco_tracker.layout import Body, CameraModel, Marker

#: two candidates whose reprojection errors are within this ratio are treated as ambiguous
AMBIGUITY_RATIO = 2.0
#: a rotation (rad) between consecutive frames beyond which a candidate is taken for an ambiguity flip
MAX_ROTATION_JUMP = np.radians(45.0)
#: ... and loses to a plausible candidate that reprojects at most this many times worse
PLAUSIBLE_RATIO = 5.0
#: a fit seeded by the previous pose is trusted up to this RMS reprojection error (px)
TRACKING_MAX_RMS = 1.0
#: a body is fitted through its markers seen within PREFERRED_VIEWING_ANGLE of face-on, or, if it has none,
#: within MAX_VIEWING_ANGLE (``solve_body``'s defaults, rad)
PREFERRED_VIEWING_ANGLE = float(np.radians(60.0))
MAX_VIEWING_ANGLE = float(np.radians(75.0))


@dataclass(frozen=True)
class MarkerPose:
    """One detected marker: corners (4, 2) px, pose T_cam_marker and its RMS reprojection error (px).

    ``candidates`` holds both IPPE solutions (T_cam_marker, RMS px), best first, when the marker was solved on
    its own; a marker used in a body fit takes its pose from the body and has no candidates.
    """

    id: int
    corners: np.ndarray
    T_cam_marker: np.ndarray
    reprojection_error: float
    candidates: tuple[tuple[np.ndarray, float], ...] = ()


@dataclass(frozen=True)
class BodyPose:
    """A body's pose T_cam_body, the RMS reprojection error over the corners used (px), each used marker's
    own RMS error (px) and its weight in the fit (``corner_weights``: 1 face-on, less when oblique)."""

    name: str
    T_cam_body: np.ndarray
    reprojection_error: float
    marker_errors: dict[int, float] = field(default_factory=dict)
    marker_weights: dict[int, float] = field(default_factory=dict)

    @property
    def marker_ids(self) -> tuple[int, ...]:
        return tuple(self.marker_errors)

    @property
    def fit_error(self) -> float:
        """The fit's residual as an estimate of the corners' noise (px): the RMS over the markers weighted as
        in the fit, scaled by √(2n / (2n − 6)) for the six pose parameters fitted to the n corners (x2 for
        one marker, whose 8 coordinates leave only 2 to show a bad corner)."""
        if not self.marker_errors:
            return float("inf")
        # a handful of markers: plain floats (numpy's per-call cost is ten times the arithmetic)
        weights = [self.marker_weights.get(i, 1.0) for i in self.marker_errors]
        squares = sum(w * (e * e) for w, e in zip(weights, self.marker_errors.values(), strict=True))
        weighted = math.sqrt(squares / sum(weights))
        coordinates = 8 * len(weights)
        return weighted * math.sqrt(coordinates / (coordinates - 6))


def _to_transform(rvec: np.ndarray, tvec: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(np.asarray(rvec, float).reshape(3))[0]
    T[:3, 3] = np.asarray(tvec, float).reshape(3)
    return T


def rotation_between(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """The angle (rad, in [0, π]) of the rotation from ``R_a`` to ``R_b``: |log(R_aᵀ R_b)|, from the trace."""
    cosine = 0.5 * (float((R_a * R_b).sum()) - 1.0)  # trace(R_aᵀ R_b) = Σ R_a ∘ R_b
    return math.acos(min(1.0, max(-1.0, cosine)))


def _project(object_points: np.ndarray, T_cam_object: np.ndarray, camera: CameraModel) -> np.ndarray:
    rvec = cv2.Rodrigues(T_cam_object[:3, :3])[0]
    projected, _ = cv2.projectPoints(
        object_points.reshape(-1, 1, 3), rvec, T_cam_object[:3, 3], camera.K, camera.D
    )
    return projected.reshape(-1, 2)


def reprojection_rms(
    object_points: np.ndarray, image_points: np.ndarray, T_cam_object: np.ndarray, camera: CameraModel
) -> float:
    """RMS distance (px) between ``image_points`` and the projection of ``object_points``."""
    residual = _project(object_points, T_cam_object, camera) - image_points.reshape(-1, 2)
    return float(np.sqrt(np.mean(np.sum(residual**2, axis=1))))


#: the second IPPE solve of ``marker_pose_candidates``: a virtual camera rotated by this rotation vector (rad),
#: far from the identity and from the half-turns about the optical axis, and the marker's corners expressed in a
#: frame turned 45° in its plane
VIRTUAL_ROTATION = np.array([0.25, -0.35, 0.15])
_VIRTUAL_R = cv2.Rodrigues(VIRTUAL_ROTATION)[0]
_DIAGONAL_R = np.array(
    [[np.sqrt(0.5), -np.sqrt(0.5), 0.0], [np.sqrt(0.5), np.sqrt(0.5), 0.0], [0.0, 0.0, 1.0]]
)
_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-12)


def _ippe(object_points, image_points, K, D, method) -> list[tuple[np.ndarray, float]]:
    """The finite IPPE solutions (T_cam_object, OpenCV's RMS error per coordinate) for ``image_points`` (4, 2)
    with intrinsics K, D, best first."""
    count, rvecs, tvecs, errors = cv2.solvePnPGeneric(
        object_points.reshape(-1, 1, 3), image_points.reshape(-1, 1, 2), K, D, flags=method
    )
    errors = np.asarray(errors, dtype=float).reshape(-1).tolist()
    finite = []
    for index in range(int(count)):
        T = _to_transform(rvecs[index], tvecs[index])
        if math.isfinite(errors[index]) and np.isfinite(T).all():
            finite.append((T, errors[index]))
    return sorted(finite, key=lambda candidate: candidate[1])


def marker_pose_candidates(
    corners: np.ndarray, marker_size: float, camera: CameraModel
) -> list[tuple[np.ndarray, float]]:
    """Both IPPE solutions (T_cam_marker, RMS reprojection error px per coordinate, as OpenCV reports it) for
    one marker, best first.

    OpenCV's IPPE (4.x, 5.0) has two singular cases that symmetric views hit exactly (noise-free renders of a
    symmetric wrist: pure flexion or deviation, the other joint exactly 0), returning a rotation wrong by
    degrees to 180°, or NaN, although the corners are exact:
    - it turns its rotation matrix into a rotation vector by θ = acos((tr R − 1)/2), ω = θ/(2 sin θ)·(R − Rᵀ)ˇ,
      which loses the rotation within ~1e-7 rad of a half-turn; with the camera looking back along the wrist,
      T_cam_marker is a half-turn when the marker's normal lies in a plane of symmetry of the view;
    - it completes the rotation's columns with √(1 − |c|²), NaN by rounding when a marker axis (an edge
      direction) is exactly perpendicular to the line of sight to the marker's centre.
    So the corners are solved twice: by ``SOLVEPNP_IPPE_SQUARE`` as seen, and by ``SOLVEPNP_IPPE`` as a virtual
    camera rotated by ``VIRTUAL_ROTATION`` sees them (undistorted, rotated, normalised) with the square's
    corners in a frame turned 45° in its plane (a half-turn and an edge perpendicular to the line of sight
    there are other poses). The direct pair is kept unless it failed or the virtual one, brought back and
    measured in pixels, reprojects better: both agree to rounding when neither is singular.
    """
    half = marker_size / 2.0
    object_points = np.array([[-half, half, 0.0], [half, half, 0.0], [half, -half, 0.0], [-half, -half, 0.0]])
    corners = np.asarray(corners, dtype=float).reshape(4, 2)
    direct = _ippe(object_points, corners, camera.K, camera.D, cv2.SOLVEPNP_IPPE_SQUARE)
    undistort = getattr(cv2, "undistortPointsIter", None)  # OpenCV 4.x; 5.x takes the criteria directly
    if undistort is None:
        undistort = cv2.undistortPoints
    rotated = undistort(
        corners.reshape(4, 1, 2), camera.K, camera.D, R=_VIRTUAL_R, criteria=_UNDISTORT_CRITERIA
    )
    virtual = _ippe(object_points @ _DIAGONAL_R.T, rotated, np.eye(3), None, cv2.SOLVEPNP_IPPE)
    focal = float(np.sqrt(camera.K[0, 0] * camera.K[1, 1]))
    # errors in the virtual camera are in normalised units: x focal is px to within the virtual rotation's
    # change of scale, so a virtual pair is measured in pixels only when it may beat the direct one
    if direct and (not virtual or direct[0][1] <= 1.5 * focal * virtual[0][1] + 1e-3):
        return direct
    T_cam_virtual = transform(_VIRTUAL_R.T, np.zeros(3))
    T_diagonal_marker = transform(_DIAGONAL_R, np.zeros(3))  # the marker frame in the 45°-turned frame
    brought_back = []
    for T_virtual, _ in virtual:
        T = T_cam_virtual @ T_virtual @ T_diagonal_marker
        brought_back.append((T, reprojection_rms(object_points, corners, T, camera) / np.sqrt(2.0)))
    return min(
        [direct, sorted(brought_back, key=lambda c: c[1])], key=lambda pair: pair[0][1] if pair else np.inf
    )


def choose_candidate(
    candidates: list[tuple[np.ndarray, float]], previous: np.ndarray | None
) -> tuple[np.ndarray, float]:
    """Pick one (pose, RMS px) candidate of ``candidates`` (sorted best first), using ``previous`` if given.

    Among the candidates scoring within ``AMBIGUITY_RATIO`` of the best (the ambiguous ones), the one nearest
    ``previous`` in rotation wins. And a best candidate more than ``MAX_ROTATION_JUMP`` away from ``previous``
    (a flip no wrist makes between two frames) loses to the best plausible one if that scores within
    ``PLAUSIBLE_RATIO`` of it: small, noisy markers can make the flipped solution fit slightly better.
    """
    best = candidates[0]
    if previous is None:
        return best

    distances: dict[int, float] = {}

    def rotation_distance(candidate):
        key = id(candidate)
        if key not in distances:
            distances[key] = rotation_between(previous[:3, :3], candidate[0][:3, :3])
        return distances[key]

    ambiguous = [
        candidate for candidate in candidates if candidate[1] <= AMBIGUITY_RATIO * max(best[1], 1e-3)
    ]
    chosen = min(ambiguous, key=rotation_distance)
    if rotation_distance(chosen) > MAX_ROTATION_JUMP:
        plausible = [
            candidate for candidate in candidates if rotation_distance(candidate) <= MAX_ROTATION_JUMP
        ]
        if plausible and plausible[0][1] <= PLAUSIBLE_RATIO * max(best[1], 1e-3):
            return plausible[0]
    return chosen


def solve_marker(
    marker_id: int, corners: np.ndarray, marker_size: float, camera: CameraModel, previous=None
) -> MarkerPose:
    """The pose of one marker, its ambiguity resolved by reprojection error and then by the previous pose."""
    candidates = marker_pose_candidates(corners, marker_size, camera)
    if not candidates:  # no finite solution: a pose no body fit or viewing-angle test will accept
        return MarkerPose(marker_id, corners, np.full((4, 4), np.nan), float("inf"))
    T, error = choose_candidate(candidates, previous)
    return MarkerPose(marker_id, corners, T, error, tuple(candidates))


def viewing_angle(T_cam_marker: np.ndarray) -> float:
    """Angle (rad) between a marker's normal and its line of sight: 0 face-on, π/2 edge-on."""
    line_of_sight = T_cam_marker[:3, 3] / np.linalg.norm(T_cam_marker[:3, 3])
    return float(np.arccos(np.clip(-T_cam_marker[:3, 2] @ line_of_sight, -1.0, 1.0)))


#: a marker's corners weigh in a body fit by its viewing angle θ: fully up to ``WEIGHT_TAPER_FROM``, then by
#: cos⁴ of the way to ``WEIGHT_TAPER_TO`` (the preferred viewing angle limit of ``solve_body``), never below
#: ``MIN_WEIGHT`` (so markers all beyond the taper, the fallback of ``solve_body``, weigh alike). The edge-fit
#: corners of oblique markers are off by 0.1–0.3 px at 55–59° and up to 0.6 px at 65° (at their far corners;
#: ~0.02 px face-on), not because of neighbouring faces or discs (hiding those changes nothing): with the
#: hard 60° cut alone, a marker just inside it weighed like a face-on one and tilted the hand by up to 0.34° at
#: 47–51° of bend (GVS rod poses), jumping back when it crossed 60°
WEIGHT_TAPER_FROM = np.radians(40.0)
WEIGHT_TAPER_TO = np.radians(60.0)
MIN_WEIGHT = 0.01


def corner_weights(angles: np.ndarray) -> np.ndarray:
    """Weights of markers' corners in a body fit, given their viewing angles (rad): 1 face-on, smoothly less
    beyond ``WEIGHT_TAPER_FROM`` (cos⁴ of the way to ``WEIGHT_TAPER_TO``), ``MIN_WEIGHT`` from there on."""
    progress = (np.asarray(angles, float) - WEIGHT_TAPER_FROM) / (WEIGHT_TAPER_TO - WEIGHT_TAPER_FROM)
    return np.maximum(np.cos(0.5 * np.pi * np.minimum(np.maximum(progress, 0.0), 1.0)) ** 4, MIN_WEIGHT)


def viewing_angles(visible: Sequence[Marker], T_cam_body: np.ndarray) -> np.ndarray:
    """``viewing_angle`` of each of ``visible`` with the body at ``T_cam_body`` (vectorised)."""
    rotated = np.array([marker.normal_and_centre for marker in visible]) @ T_cam_body[:3, :3].T  # (M, 2, 3)
    normals, centres = rotated[:, 0], rotated[:, 1] + T_cam_body[:3, 3]
    cosines = -(normals * centres).sum(axis=1) / np.sqrt((centres * centres).sum(axis=1))
    return np.arccos(np.minimum(np.maximum(cosines, -1.0), 1.0))


def _gauss_newton(
    object_points: np.ndarray,
    image_points: np.ndarray,
    camera: CameraModel,
    weights: np.ndarray | None,
    rvec: np.ndarray,
    tvec: np.ndarray,
    iterations: int = 6,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Gauss–Newton on the (``weights``: one per point, or none) squared reprojection error from a pose near
    the optimum; a step that does not lower the cost ends it, a step below 1e-6 (rad and m: what is left
    after it is ~1e-12, and the noise ~1e-4) is the last.

    Returns the pose (rvec, tvec), its residual (2N,) px (projected (x, y) minus ``image_points``) and
    whether it converged (a step below 1e-6 within ``iterations``)."""
    points = object_points.reshape(-1, 1, 3)
    target = image_points.reshape(-1)
    w = None if weights is None else np.repeat(weights, 2)
    params = np.concatenate([np.ravel(rvec), np.ravel(tvec)]).astype(float)
    best_params, best_cost, best_residual = params, np.inf, None
    for _ in range(iterations):
        projected, jacobian = cv2.projectPoints(points, params[:3], params[3:], camera.K, camera.D)
        residual = projected.reshape(-1) - target
        weighted = residual if w is None else w * residual
        cost = float(residual @ weighted)
        if cost >= best_cost:
            break
        best_params, best_cost, best_residual = params, cost, residual
        J = jacobian[:, :6]
        # the normal equations by Cholesky (cv2.solve: a third of np.linalg.solve's call overhead)
        solved, step = cv2.solve(
            (J if w is None else J * w[:, None]).T @ J, -(J.T @ weighted)[:, None], flags=cv2.DECOMP_CHOLESKY
        )
        if not solved:
            break
        step = step[:, 0]
        params = params + step
        if float(step @ step) < 1e-12:
            # the residual there to first order (its error is of the order of the step squared)
            return params[:3].reshape(3, 1), params[3:].reshape(3, 1), residual + J @ step, True
    return best_params[:3].reshape(3, 1), best_params[3:].reshape(3, 1), best_residual, False


def refine_body(
    visible: list[Marker],
    corners: dict[int, np.ndarray],
    camera: CameraModel,
    T_initial: np.ndarray,
    near: bool = False,
    initial_angles: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Levenberg–Marquardt PnP over the visible markers' corners from ``T_initial``, then, when the markers'
    viewing angles from that fit give them unequal ``corner_weight``s, Gauss–Newton on the weighted error.

    ``near``: ``T_initial`` is already close to the fit (a prediction from the frames before, ~1e-4 rad
    off): the weights are taken from the viewing angles there and one Gauss–Newton solve from it replaces
    both (twice as fast; the weights differ by ~1e-3 of themselves from the unweighted fit's, which moves the
    pose by ~1e-7 rad). If it does not converge, the above runs. ``initial_angles``: the visible markers'
    viewing angles at ``T_initial`` if they are known already.

    Returns (T_cam_body, per-marker RMS reprojection errors px, in the order of ``visible``).
    """
    object_points = np.concatenate([marker.corners_in_body for marker in visible]).reshape(-1, 1, 3)
    image_points = np.concatenate([corners[marker.id] for marker in visible]).reshape(-1, 1, 2)
    rvec = cv2.Rodrigues(T_initial[:3, :3])[0]
    tvec = T_initial[:3, 3].reshape(3, 1).copy()
    if near:
        if initial_angles is None:
            initial_angles = viewing_angles(visible, T_initial)
        weights = corner_weights(initial_angles) if len(visible) > 1 else np.ones(1)
        rvec_near, tvec_near, residual, converged = _gauss_newton(
            object_points,
            image_points,
            camera,
            np.repeat(weights, 4) if weights.min() < weights.max() else None,
            rvec,
            tvec,
            iterations=4,
        )
        if converged:
            return _to_transform(rvec_near, tvec_near), _marker_rms(residual)
    rvec, tvec = cv2.solvePnPRefineLM(object_points, image_points, camera.K, camera.D, rvec, tvec)
    T_cam_body = _to_transform(rvec, tvec)
    residual = None
    if len(visible) > 1:
        weights = corner_weights(viewing_angles(visible, T_cam_body))
        if weights.min() < weights.max():
            rvec, tvec, residual, _ = _gauss_newton(
                object_points, image_points, camera, np.repeat(weights, 4), rvec, tvec
            )
            T_cam_body = _to_transform(rvec, tvec)
    if residual is None:
        projected = cv2.projectPoints(object_points, rvec, tvec, camera.K, camera.D)[0]
        residual = projected.reshape(-1) - image_points.reshape(-1)
    return T_cam_body, _marker_rms(residual)


def _marker_rms(residual: np.ndarray) -> np.ndarray:
    """Per marker, the RMS corner distance (px) of a residual (projected minus seen; 4 corners, x and y)."""
    return np.sqrt((residual * residual).reshape(-1, 8).sum(axis=1) / 4.0)


def _seeds(visible: list[Marker], markers: dict[int, MarkerPose], previous) -> list[np.ndarray]:
    """Acquisition starting poses: both IPPE solutions of the least ambiguous marker, and the previous pose."""

    def ambiguity(marker):  # small when the second solution reprojects much worse than the first
        candidates = markers[marker.id].candidates
        return candidates[0][1] / max(candidates[-1][1], 1e-9)

    anchor = min(visible, key=ambiguity)
    T_marker_body = invert(anchor.T_body_marker)
    seeds = [T_cam_marker @ T_marker_body for T_cam_marker, _ in markers[anchor.id].candidates]
    return seeds if previous is None else [*seeds, previous]


def _usable(
    markers: list[Marker], angles: np.ndarray, preferred_viewing_angle: float, max_viewing_angle: float
) -> list[Marker]:
    """The markers within ``preferred_viewing_angle`` or, if none, within ``max_viewing_angle`` (``angles``:
    each marker's viewing angle, rad)."""
    visible = [
        marker for marker, angle in zip(markers, angles, strict=True) if angle <= preferred_viewing_angle
    ]
    return visible or [
        marker for marker, angle in zip(markers, angles, strict=True) if angle <= max_viewing_angle
    ]


def _median(values: np.ndarray) -> float:
    """The median of a few values (np.median costs ten times a sort of them)."""
    ordered = np.sort(values)
    return 0.5 * float(ordered[(len(ordered) - 1) // 2] + ordered[len(ordered) // 2])


def _fit_without_outliers(visible, corners, camera, T_initial, outlier_px):
    T_cam_body, errors = refine_body(visible, corners, camera, T_initial)
    while len(visible) > 1:
        worst = int(np.argmax(errors))
        if errors[worst] <= max(outlier_px, 3.0 * _median(errors)):
            break
        visible = visible[:worst] + visible[worst + 1 :]
        T_cam_body, errors = refine_body(visible, corners, camera, T_cam_body)
    return T_cam_body, visible, errors


def solve_body(
    body: Body,
    corners: dict[int, np.ndarray],
    camera: CameraModel,
    previous: np.ndarray | None = None,
    solve_markers=None,
    track: bool = True,
    outlier_px: float = 0.2,
    preferred_viewing_angle: float = PREFERRED_VIEWING_ANGLE,
    max_viewing_angle: float = MAX_VIEWING_ANGLE,
) -> BodyPose | None:
    """One PnP over the usable corners of ``body`` (``corners``: id -> (4, 2) px); None if none is usable.

    Markers within ``preferred_viewing_angle`` of face-on are used or, if there are none, those within
    ``max_viewing_angle`` (corners of oblique markers are poor: foreshortened cells, blur along the slant).
    After the fit the worst marker is dropped and the body refitted while its RMS reprojection error exceeds
    both ``outlier_px`` and 3x the median of the body's markers: a marker partly hidden (by the other body,
    say) is still decoded but its corners are wrong. ``solve_markers(ids) -> {id: MarkerPose}`` gives the
    IPPE poses acquisition needs (default: ``solve_marker`` without temporal hint). ``previous`` is the
    body's last known pose: it seeds a tracking fit when ``track`` (it is from the frame just before) and is
    always the temporal hint that settles ambiguities.
    """
    present = [marker for marker in body.markers if marker.id in corners]
    if not present:
        return None
    if track and previous is not None:
        angles = viewing_angles(present, previous)
        visible = _usable(present, angles, preferred_viewing_angle, max_viewing_angle)
        if len(visible) >= 2:  # one marker alone is ambiguous: that goes through acquisition
            used = {marker.id for marker in visible}
            visible_index = [index for index, marker in enumerate(present) if marker.id in used]
            visible_angles = angles[visible_index]
            T_cam_body, errors = refine_body(
                visible, corners, camera, previous, near=True, initial_angles=visible_angles
            )
            rms = math.sqrt(float((errors * errors).mean()))
            refitted_angles = viewing_angles(present, T_cam_body)
            refitted_view = _usable(present, refitted_angles, preferred_viewing_angle, max_viewing_angle)
            # the fast path is taken only when nothing is unusual: small residual, no outlier, and the same
            # markers usable from the new pose; anything else (a jump, an occlusion) goes through acquisition
            if (
                rms <= TRACKING_MAX_RMS
                and errors.max() <= max(outlier_px, 3.0 * _median(errors))
                and [marker.id for marker in refitted_view] == [marker.id for marker in visible]
            ):
                return _body_pose(body, T_cam_body, rms, visible, errors, refitted_angles[visible_index])
    if solve_markers is None:
        markers = {m.id: solve_marker(m.id, corners[m.id], m.size, camera) for m in present}
    else:
        markers = solve_markers([marker.id for marker in present])
    visible = _usable(
        present,
        [viewing_angle(markers[marker.id].T_cam_marker) for marker in present],
        preferred_viewing_angle,
        max_viewing_angle,
    )
    if not visible:
        return None
    # every seed is refined; the best fit wins, or, when two fit alike, the one nearer the previous pose
    fits = {}
    for seed in _seeds(visible, markers, previous):
        T_cam_body, used, errors = _fit_without_outliers(visible, corners, camera, seed, outlier_px)
        fits[id(T_cam_body)] = (T_cam_body, used, errors)
    scored = sorted(
        ((T, float(np.sqrt(np.mean(errors**2)))) for T, _, errors in fits.values()),
        key=lambda candidate: candidate[1],
    )
    T_cam_body, rms = choose_candidate(scored, previous)
    _, used, errors = fits[id(T_cam_body)]
    return _body_pose(body, T_cam_body, rms, used, errors)


def _body_pose(
    body: Body,
    T_cam_body: np.ndarray,
    rms: float,
    used: list[Marker],
    errors,
    angles: np.ndarray | None = None,
) -> BodyPose:
    """``angles``: the viewing angles of ``used`` at ``T_cam_body`` if they are known already."""
    if len(used) > 1:
        weights = corner_weights(viewing_angles(used, T_cam_body) if angles is None else angles)
    else:
        weights = np.ones(1)
    return BodyPose(
        body.name,
        T_cam_body,
        rms,
        {marker.id: float(e) for marker, e in zip(used, errors, strict=True)},
        {marker.id: float(w) for marker, w in zip(used, weights, strict=True)},
    )
