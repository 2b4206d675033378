"""The marker layout (config/marker_layout.yaml): markers on rigid bodies, body -> disc transforms, camera.

Loading validates every field and raises ``LayoutError`` naming the offending key and what was expected.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import cv2
import numpy as np
import yaml

from aruco_tracker.geometry import rotation_from_rpy, transform
from wrist_model.description import WristDescription

#: the marker's corners in its own frame, in ArUco's order (top-left, top-right, bottom-right, bottom-left),
#: for a unit side; the order SOLVEPNP_IPPE_SQUARE expects
UNIT_CORNERS = np.array([[-0.5, 0.5, 0.0], [0.5, 0.5, 0.0], [0.5, -0.5, 0.0], [-0.5, -0.5, 0.0]])


class LayoutError(ValueError):
    """A marker layout that cannot be used; the message names the key and what was expected."""


@dataclass(frozen=True)
class Marker:
    """One square marker: ``size`` is the side of the black square (m); ``T_body_marker`` its pose in the
    body."""

    id: int
    size: float
    T_body_marker: np.ndarray

    @cached_property
    def corners_in_marker(self) -> np.ndarray:
        """(4, 3) corners in the marker frame (m), ArUco order."""
        return UNIT_CORNERS * self.size

    @cached_property
    def corners_in_body(self) -> np.ndarray:
        """(4, 3) corners in the body frame (m), ArUco order."""
        return self.corners_in_marker @ self.T_body_marker[:3, :3].T + self.T_body_marker[:3, 3]

    @cached_property
    def normal_and_centre(self) -> np.ndarray:
        """(2, 3) the marker's normal (its z axis) and its centre in the body frame (m)."""
        return np.array([self.T_body_marker[:3, 2], self.T_body_marker[:3, 3]])


@dataclass(frozen=True)
class Body:
    """A rigid set of markers attached to disc ``disc``; ``T_disc_body`` is the body frame's pose in that
    disc."""

    name: str
    disc: int
    T_disc_body: np.ndarray
    markers: tuple[Marker, ...]

    @property
    def marker_ids(self) -> tuple[int, ...]:
        return tuple(marker.id for marker in self.markers)


@dataclass(frozen=True)
class CameraModel:
    """Pinhole intrinsics with OpenCV distortion: K (3x3, px), D (k1 k2 p1 p2 [k3 ...]), image size (px)."""

    K: np.ndarray
    D: np.ndarray
    width: int
    height: int
    frame_id: str = "camera_optical_frame"


@dataclass(frozen=True)
class WristGeometry:
    length: float
    disc_stations: np.ndarray
    disc_radius: float


@dataclass(frozen=True)
class Layout:
    dictionary: str
    wrist: WristGeometry
    bodies: dict[str, Body]
    camera: CameraModel
    T_base_camera: np.ndarray = field(default_factory=lambda: np.eye(4))

    @property
    def markers(self) -> dict[int, tuple[Body, Marker]]:
        """Every configured marker by id, with its body."""
        return {marker.id: (body, marker) for body in self.bodies.values() for marker in body.markers}


def _vector(value, length: int, where: str) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as error:
        raise LayoutError(f"{where}: expected a list of {length} numbers, got {value!r}") from error
    if array.size != length or not np.all(np.isfinite(array)):
        raise LayoutError(f"{where}: expected {length} finite numbers, got {value!r}")
    return array


def _pose(value, where: str) -> np.ndarray:
    if not isinstance(value, dict) or set(value) - {"translation", "rpy"}:
        raise LayoutError(
            f"{where}: expected {{translation: [x, y, z], rpy: [roll, pitch, yaw]}}, got {value!r}"
        )
    translation = _vector(value.get("translation", [0.0, 0.0, 0.0]), 3, f"{where}.translation")
    rpy = _vector(value.get("rpy", [0.0, 0.0, 0.0]), 3, f"{where}.rpy")
    return transform(rotation_from_rpy(*rpy), translation)


def _positive(value, where: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError) as error:
        raise LayoutError(f"{where}: expected a positive number, got {value!r}") from error
    if not (np.isfinite(number) and number > 0.0):
        raise LayoutError(f"{where}: expected a positive number, got {value!r}")
    return number


def parse_camera(section, where: str = "camera") -> tuple[CameraModel, np.ndarray]:
    """Camera intrinsics and the renderer's T_base_camera from a ``camera:`` mapping."""
    if not isinstance(section, dict):
        raise LayoutError(f"{where}: expected a mapping with width, height, K, D, pose_in_base")
    width = int(_positive(section.get("width"), f"{where}.width"))
    height = int(_positive(section.get("height"), f"{where}.height"))
    K = _vector(section.get("K"), 9, f"{where}.K").reshape(3, 3)
    if K[0, 0] <= 0 or K[1, 1] <= 0 or not np.allclose(K[2], [0, 0, 1]):
        raise LayoutError(f"{where}.K: expected [fx 0 cx; 0 fy cy; 0 0 1] with fx, fy > 0, got {K.tolist()}")
    D = np.asarray(section.get("D", []), dtype=float).reshape(-1)
    if D.size not in (0, 4, 5, 8, 12, 14) or not np.all(np.isfinite(D)):
        raise LayoutError(f"{where}.D: expected 0, 4, 5, 8, 12 or 14 OpenCV distortion coefficients, got {D}")
    frame_id = str(section.get("frame_id", "camera_optical_frame"))
    T_base_camera = _pose(section.get("pose_in_base", {}), f"{where}.pose_in_base")
    return CameraModel(K=K, D=D, width=width, height=height, frame_id=frame_id), T_base_camera


def wrist_geometry(description: WristDescription | None = None) -> WristGeometry:
    """The discs the markers sit on, from the wrist description (default: wrist_model's wrist.yaml)."""
    description = description or WristDescription.load()
    return WristGeometry(description.length, np.asarray(description.disc_stations), description.disc_radius)


def parse_layout(data, description: WristDescription | None = None) -> Layout:
    """Layout from the parsed YAML mapping (see config/marker_layout.yaml for the format), on the wrist of
    ``description`` (default: wrist_model's config/wrist.yaml)."""
    if not isinstance(data, dict):
        raise LayoutError("layout: expected a mapping with dictionary, wrist, bodies, camera")
    dictionary = str(data.get("dictionary", "DICT_4X4_50"))
    if not hasattr(cv2.aruco, dictionary):
        raise LayoutError(
            f"dictionary: '{dictionary}' is not an OpenCV predefined dictionary (cv2.aruco.DICT_*)"
        )
    if "wrist" in data:
        raise LayoutError(
            "wrist: the wrist's geometry is not the layout's: it comes from the wrist description "
            "(wrist_model config/wrist.yaml, or the wrist_config given); remove the 'wrist' section"
        )
    wrist = wrist_geometry(description)

    bodies_section = data.get("bodies")
    if not isinstance(bodies_section, dict) or set(bodies_section) != {"base", "hand"}:
        raise LayoutError("bodies: expected exactly two bodies, 'base' (on disc 1) and 'hand' (on disc 5)")
    bodies: dict[str, Body] = {}
    seen_ids: set[int] = set()
    for name, section in bodies_section.items():
        where = f"bodies.{name}"
        if not isinstance(section, dict) or not section.get("markers"):
            raise LayoutError(
                f"{where}: expected a mapping with disc, pose_in_disc and a non-empty markers list"
            )
        markers = []
        for index, entry in enumerate(section["markers"]):
            marker_where = f"{where}.markers[{index}]"
            if not isinstance(entry, dict) or "id" not in entry:
                raise LayoutError(f"{marker_where}: expected {{id, size, translation, rpy}}, got {entry!r}")
            marker_id = int(entry["id"])
            if marker_id in seen_ids or marker_id < 0:
                raise LayoutError(
                    f"{marker_where}: id {marker_id} is negative or used twice; ids must be unique"
                )
            seen_ids.add(marker_id)
            pose = {key: entry[key] for key in ("translation", "rpy") if key in entry}
            markers.append(
                Marker(
                    marker_id, _positive(entry.get("size"), f"{marker_where}.size"), _pose(pose, marker_where)
                )
            )
        disc = int(section.get("disc", 1 if name == "base" else 5))
        bodies[name] = Body(
            name, disc, _pose(section.get("pose_in_disc", {}), f"{where}.pose_in_disc"), tuple(markers)
        )
    camera, T_base_camera = parse_camera(data.get("camera"))
    return Layout(dictionary, wrist, bodies, camera, T_base_camera)


def load_layout(path: str | Path, description: WristDescription | None = None) -> Layout:
    """Read and validate a layout YAML file (the wrist's geometry from ``description``, see parse_layout)."""
    try:
        with open(path, encoding="utf-8") as stream:
            data = yaml.safe_load(stream)
    except OSError as error:
        raise LayoutError(f"layout file '{path}' cannot be read: {error}") from error
    except yaml.YAMLError as error:
        raise LayoutError(f"layout file '{path}' is not valid YAML: {error}") from error
    try:
        return parse_layout(data, description)
    except LayoutError as error:
        raise LayoutError(f"{path}: {error}") from error


def default_layout_path() -> Path:
    """The package's layout YAML: the installed share copy when the package is installed, else the source
    one."""
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory("aruco_tracker")) / "config" / "marker_layout.yaml"
    except Exception:  # not installed / no ament index: fall back to the source tree
        return Path(__file__).resolve().parent.parent / "config" / "marker_layout.yaml"
