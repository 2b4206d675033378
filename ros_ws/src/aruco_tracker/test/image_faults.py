"""Faults drawn over rendered views (test helper): an opaque plate over a marker, a horizontal motion blur.

The plate is drawn on the final image (after the lens distortion, blur and noise of ``MarkerRenderer``), like
an object between the camera and the wrist: ``cv2.fillPoly`` of the marker's quiet-zone outline, projected
through the camera's K and D and enlarged about its centre, in a flat grey.
"""

from __future__ import annotations

import itertools

import cv2
import numpy as np

from aruco_tracker.pose import viewing_angle
from aruco_tracker.renderer import QUIET_ZONE_CELLS, MarkerRenderer


def most_face_on_marker(renderer: MarkerRenderer, T_base_tip: np.ndarray, body: str) -> int:
    """The id of ``body``'s marker seen nearest face-on with the wrist at ``T_base_tip``."""
    T_camera_body = renderer.body_poses_at(T_base_tip)[body]
    markers = renderer.layout.bodies[body].markers
    return min(markers, key=lambda m: viewing_angle(T_camera_body @ m.T_body_marker)).id


def plate_outline(
    renderer: MarkerRenderer, T_base_tip: np.ndarray, marker_id: int, enlarge: float = 1.15
) -> np.ndarray:
    """(N, 2) pixel polygon of a plate hiding marker ``marker_id`` and its quiet zone (``enlarge`` x its
    outline), the edges sampled so that the lens distortion bends them as it bends the marker's."""
    body, marker = renderer.layout.markers[marker_id]
    T_camera_marker = renderer.body_poses_at(T_base_tip)[body.name] @ marker.T_body_marker
    cells = renderer._dictionary.markerSize + 2  # data bits plus the black border
    half = enlarge * marker.size / 2.0 * (cells + 2 * QUIET_ZONE_CELLS) / cells
    square = np.array([[-half, half], [half, half], [half, -half], [-half, -half], [-half, half]])
    steps = np.linspace(0.0, 1.0, 16, endpoint=False)
    edges = [a + s * (b - a) for a, b in itertools.pairwise(square) for s in steps]
    points = np.column_stack([np.array(edges), np.zeros(len(edges))])
    return renderer.project(points @ T_camera_marker[:3, :3].T + T_camera_marker[:3, 3])


def cover(image: np.ndarray, outline: np.ndarray, grey: int = 110) -> np.ndarray:
    """``image`` with the polygon ``outline`` (px) filled with an opaque ``grey`` (anti-aliased edge)."""
    covered = image.copy()
    points = np.round(outline * 16).astype(np.int32).reshape(1, -1, 2)
    colour = (grey,) * 3 if covered.ndim == 3 else grey
    cv2.fillPoly(covered, points, colour, cv2.LINE_AA, shift=4)
    return covered


def cover_most_face_on(
    renderer: MarkerRenderer,
    image: np.ndarray,
    T_base_tip: np.ndarray,
    bodies=("base", "hand"),
    enlarge: float = 1.15,
    grey: int = 110,
) -> tuple[np.ndarray, list[int]]:
    """``image`` with the most face-on marker of each of ``bodies`` covered; the covered ids."""
    hidden = [most_face_on_marker(renderer, T_base_tip, body) for body in bodies]
    for marker_id in hidden:
        image = cover(image, plate_outline(renderer, T_base_tip, marker_id, enlarge), grey)
    return image, hidden


def motion_blur(image: np.ndarray, length: int = 5) -> np.ndarray:
    """``image`` smeared by a horizontal box kernel ``length`` px long (a motion blur, ``cv2.filter2D``)."""
    kernel = np.full((1, length), 1.0 / length, np.float32)
    return cv2.filter2D(image, -1, kernel, borderType=cv2.BORDER_REPLICATE)
