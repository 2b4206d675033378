"""Marker detection with OpenCV's ArUco module.

OpenCV 4.7+ and 5.x have the ``ArucoDetector`` class; older 4.x releases only the free ``detectMarkers``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from aruco_tracker.edge_refinement import refine_corners_checked, refine_corners_contrast
from aruco_tracker.marker_check import MAX_MISFIT, MarkerChecker

CORNER_REFINEMENT = {
    "none": cv2.aruco.CORNER_REFINE_NONE,
    "subpix": cv2.aruco.CORNER_REFINE_SUBPIX,
    "contour": cv2.aruco.CORNER_REFINE_CONTOUR,
    "apriltag": cv2.aruco.CORNER_REFINE_APRILTAG,
    "edges": cv2.aruco.CORNER_REFINE_NONE,  # then aruco_tracker.edge_refinement (line fits to the four edges)
}


def detector_parameters():
    """A fresh cv2.aruco.DetectorParameters (OpenCV < 4.7 builds it with DetectorParameters_create)."""
    if hasattr(cv2.aruco, "ArucoDetector") or not hasattr(cv2.aruco, "DetectorParameters_create"):
        return cv2.aruco.DetectorParameters()
    return cv2.aruco.DetectorParameters_create()  # pragma: no cover - OpenCV < 4.7


def marker_image(dictionary, marker_id: int, side_pixels: int, border_bits: int = 1) -> np.ndarray:
    """The marker's image, black border included (OpenCV < 4.7 calls it drawMarker)."""
    if hasattr(cv2.aruco, "generateImageMarker"):
        return cv2.aruco.generateImageMarker(dictionary, marker_id, side_pixels, borderBits=border_bits)
    return cv2.aruco.drawMarker(
        dictionary, marker_id, side_pixels, borderBits=border_bits
    )  # pragma: no cover


@dataclass(frozen=True)
class DetectorSettings:
    """The detector parameters exposed as node parameters (names as in cv2.aruco.DetectorParameters)."""

    dictionary: str = "DICT_4X4_50"
    corner_refinement: str = "edges"  # one of CORNER_REFINEMENT
    corner_refinement_window: int = 4  # half window of the sub-pixel refinement (px)
    corner_refinement_max_iterations: int = 50
    corner_refinement_min_accuracy: float = 0.01  # px
    # one adaptive-threshold window of 7 px: enough for markers of 25..200 px a side and 1.7x faster than
    # OpenCV's default three (3, 13, 23)
    adaptive_threshold_window_min: int = 7
    adaptive_threshold_window_max: int = 7
    adaptive_threshold_window_step: int = 10
    use_aruco3_detection: bool = (
        False  # OpenCV's faster pyramid search; here it misses the most oblique markers
    )
    min_marker_perimeter_rate: float = 0.03  # of the larger image side
    max_marker_perimeter_rate: float = 4.0
    polygonal_approx_accuracy_rate: float = 0.03


def validate_settings(settings: DetectorSettings) -> None:
    """Raise ValueError naming the first setting out of its range."""
    if not hasattr(cv2.aruco, settings.dictionary) or not settings.dictionary.startswith("DICT_"):
        raise ValueError(
            f"dictionary '{settings.dictionary}' is not an OpenCV predefined dictionary (DICT_*)"
        )
    if settings.corner_refinement not in CORNER_REFINEMENT:
        raise ValueError(
            f"corner_refinement '{settings.corner_refinement}' is unknown; "
            f"expected one of {sorted(CORNER_REFINEMENT)}"
        )
    if not 1 <= settings.corner_refinement_window <= 20:
        raise ValueError(f"corner_refinement_window {settings.corner_refinement_window} px: expected 1..20")
    if not 3 <= settings.adaptive_threshold_window_min <= settings.adaptive_threshold_window_max:
        raise ValueError("adaptive_threshold_window_min/max: expected 3 <= min <= max")
    if not 0.0 < settings.min_marker_perimeter_rate < settings.max_marker_perimeter_rate:
        raise ValueError("min/max_marker_perimeter_rate: expected 0 < min < max")


class MarkerDetector:
    """Finds markers of one dictionary: ``detect(gray) -> (ids (N,), corners (N, 4, 2) px)``."""

    def __init__(self, settings: DetectorSettings | None = None):
        self.settings = settings or DetectorSettings()
        validate_settings(self.settings)
        s = self.settings
        self.dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, s.dictionary))
        parameters = detector_parameters()
        parameters.cornerRefinementMethod = CORNER_REFINEMENT[s.corner_refinement]
        parameters.cornerRefinementWinSize = s.corner_refinement_window
        parameters.cornerRefinementMaxIterations = s.corner_refinement_max_iterations
        parameters.cornerRefinementMinAccuracy = s.corner_refinement_min_accuracy
        parameters.adaptiveThreshWinSizeMin = s.adaptive_threshold_window_min
        parameters.adaptiveThreshWinSizeMax = s.adaptive_threshold_window_max
        parameters.adaptiveThreshWinSizeStep = s.adaptive_threshold_window_step
        parameters.minMarkerPerimeterRate = s.min_marker_perimeter_rate
        parameters.maxMarkerPerimeterRate = s.max_marker_perimeter_rate
        parameters.polygonalApproxAccuracyRate = s.polygonal_approx_accuracy_rate
        if hasattr(parameters, "useAruco3Detection"):  # OpenCV >= 4.6
            parameters.useAruco3Detection = s.use_aruco3_detection
        self.parameters = parameters
        self.checker = MarkerChecker(self.dictionary, self.dictionary.markerSize + 2)
        # OpenCV >= 4.7 (and 5.x) has the ArucoDetector class; before that only the free function existed
        if hasattr(cv2.aruco, "ArucoDetector"):
            self._detector = cv2.aruco.ArucoDetector(self.dictionary, parameters)
        else:  # pragma: no cover - exercised only with OpenCV < 4.7
            self._detector = None

    def detect(
        self, gray: np.ndarray, roi: tuple[int, int, int, int] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Ids (N,) int and corners (N, 4, 2) float64 in ArUco order (TL, TR, BR, BL), pixel centres at
        integers.

        ``roi`` = (x0, y0, x1, y1) limits the search to that window (corners are still in full-image pixels).
        """
        ids, corners, _ = self.detect_checked(gray, roi)
        return ids, corners

    def detect_checked(
        self, gray: np.ndarray, roi: tuple[int, int, int, int] | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``detect`` and, per marker, whether it looks partly hidden (N,) bool: with the "edges" refinement,
        ``edge_refinement.refine_corners_checked``'s verdict or inner cell edges off their corners' prediction
        (``marker_check``); with the others, never (their corners are too rough to judge by)."""
        if gray.ndim != 2 or gray.dtype != np.uint8:
            raise ValueError(
                f"detector input must be a 2-D uint8 image, got shape {gray.shape} dtype {gray.dtype}"
            )
        x0, y0 = 0, 0
        search = gray
        if roi is not None:
            x0, y0, x1, y1 = roi
            search = gray[y0:y1, x0:x1]
        if self._detector is not None:
            corners, ids, _ = self._detector.detectMarkers(search)
        else:  # pragma: no cover
            corners, ids, _ = cv2.aruco.detectMarkers(search, self.dictionary, parameters=self.parameters)
        # OpenCV 5 returns an empty array (or None) when nothing is found, 4.x returns None
        if ids is None or len(ids) == 0:
            return np.zeros(0, dtype=int), np.zeros((0, 4, 2)), np.zeros(0, dtype=bool)
        corners = np.asarray(corners, dtype=np.float64).reshape(-1, 4, 2) + np.array([x0, y0])
        ids = np.asarray(ids, dtype=int).reshape(-1)
        damaged = np.zeros(len(corners), dtype=bool)
        if self.settings.corner_refinement == "apriltag":
            # the AprilTag refiner puts pixel centres at +0.5 (AprilRobotics/apriltag#121); OpenCV's at
            # integers
            corners = corners - 0.5
        elif self.settings.corner_refinement == "edges":
            corners, damaged = refine_corners_checked(gray, corners, self.dictionary.markerSize + 2)
            damaged |= self.checker.damaged(gray, ids, corners)
        return ids, corners, damaged

    @property
    def can_track(self) -> bool:
        """Whether ``track_checked`` can place markers from predicted corners (the "edges" refinement: the
        others need the detector's corners)."""
        return self.settings.corner_refinement == "edges"

    def track_checked(
        self, gray: np.ndarray, ids: np.ndarray, predicted: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Markers of known ``ids`` (N,) near ``predicted`` corners (N, 4, 2) px, without the detector: the
        corners refined from those by the edge fits (within 2 px of them), whether each marker looks partly
        hidden (as in ``detect_checked``), whether each reads as its id (``MarkerChecker.inspect``), and its
        weakest edge profile's relative contrast (``edge_refinement.refine_corners_contrast``)."""
        if not self.can_track:
            raise ValueError(
                f"markers cannot be tracked with corner_refinement '{self.settings.corner_refinement}'"
            )
        # one pass, the levels read at the crossings: from corners this near, a second changes nothing
        corners, damaged, weakest = refine_corners_contrast(
            gray, np.asarray(predicted, dtype=np.float64), self.dictionary.markerSize + 2, passes=1, near=True
        )
        misfits, decodes = self.checker.inspect(gray, ids, corners)
        return corners, damaged | (misfits > MAX_MISFIT), decodes, weakest
