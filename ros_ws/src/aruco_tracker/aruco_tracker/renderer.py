"""Synthetic camera views of the wrist's markers at a known pose (ROS-free; the simulated rig reuses it).

Rendering: each marker (black square plus a white quiet zone) is warped by its exact plane-to-image homography
into a supersampled ideal pinhole image, drawn far to near so that nearer markers occlude (each at
``MARKER_SAMPLES_PER_PIXEL`` samples a side per output pixel, composited by its coverage); the discs are drawn
as grey polygons. The ideal image is box-filtered down (``cv2.INTER_AREA``: every output pixel is the area
average of its supersamples, i.e. anti-aliased edges) and then remapped through the lens distortion (for every
distorted pixel, its undistorted position; the map is computed once). Blur, lighting (gain and a linear
gradient) and Gaussian noise follow. Pixel coordinates use OpenCV's convention: pixel centres at integers, so
the projected corners are what a perfect detector returns.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np

from aruco_tracker.detection import marker_image
from aruco_tracker.geometry import invert
from aruco_tracker.kinematics import disc_poses, tip_pose
from aruco_tracker.layout import CameraModel, Layout, default_layout_path, load_layout

#: texture resolution: pixels per marker cell, and the white quiet zone around the black square in cells
TEXEL_PER_CELL = 12
QUIET_ZONE_CELLS = 1.0
#: each marker is warped at (at least) this many samples per output pixel a side, then area-averaged into
#: the canvas with its coverage: a pixel must hold the area average of the scene over it (what a sensor
#: pixel integrates). At 2 samples a side the warp's point samples of the texture's black-white step (one
#: texel of bilinear ramp, 0.3-0.6 px on the 20 mm markers) put an edge up to 0.06 px off its area position
#: with its sub-pixel phase (0.12 px peak to peak at 0.32 px a texel, the 58°-oblique hand marker's
#: foreshortened side; 0.05 px face-on), which on pure flexion or deviation poses, whose edges run along the
#: pixel grid, does not average out along an edge; at 8 samples a side it is below 0.005 px. 4, not 8: the
#: tracked hand's static error on eight pure flexion/deviation poses at 30-50°, noise-free, is 0.073° worst /
#: 0.030° RMS at 2, 0.054 / 0.018° at 4, 0.024 / 0.008° at 8, but a frame costs 5.3, 6.4 and 10.6 ms to
#: render, and at 8 the simulated graph ran at 0.63 of real time instead of 0.75 (make demo past 10 minutes)
MARKER_SAMPLES_PER_PIXEL = 4


@dataclass(frozen=True)
class RenderOptions:
    """Image formation settings. Intensities in grey levels (0..255), lengths in pixels."""

    supersample: int = 2  # ideal image rendered at this factor, then area-averaged (anti-aliasing)
    background: float = 70.0  # grey level of the scene behind the markers
    white: float = 235.0  # grey level of the markers' white cells under unit gain
    black: float = 20.0  # grey level of the black cells
    disc_grey: float = 150.0  # grey level of the wrist's discs
    gain: float = 1.0  # overall lighting gain
    gradient: float = 0.15  # relative brightness change across the image width (uneven lighting)
    blur_sigma: float = 0.5  # Gaussian blur of the optics (px); 0 for none
    noise_sigma: float = 2.0  # Gaussian sensor noise (grey levels); 0 for none
    draw_discs: bool = True
    encoding: str = "mono8"  # "mono8" or "bgr8"


class MarkerRenderer:
    """Renders the layout's markers on the base and hand bodies for a given wrist pose.

    ``render(flexion, deviation, torsion=0.0, rng=None)`` returns a uint8 image (height, width) for mono8 or
    (height, width, 3) for bgr8; ``camera`` holds the intrinsics (K, D, width, height) to publish as the
    CameraInfo; ``body_poses(...)`` gives the ground truth T_camera_body of each body.
    """

    def __init__(
        self,
        layout: Layout,
        camera: CameraModel | None = None,
        T_base_camera: np.ndarray | None = None,
        options: RenderOptions | None = None,
        seed: int = 0,
    ):
        self.layout = layout
        self.camera = camera or layout.camera
        self.T_base_camera = (
            layout.T_base_camera if T_base_camera is None else np.asarray(T_base_camera, float)
        )
        self.options = options or RenderOptions()
        if self.options.encoding not in ("mono8", "bgr8"):
            raise ValueError(
                f"render encoding '{self.options.encoding}' is not supported; expected mono8 or bgr8"
            )
        if int(self.options.supersample) < 1:
            raise ValueError(f"supersample {self.options.supersample} must be an integer >= 1")
        self._rng = np.random.default_rng(seed)
        self._dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, layout.dictionary))
        self._textures = {marker_id: self._texture(marker_id) for marker_id in layout.markers}
        self._build_distortion_map()

    # -- public API -------------------------------------------------------------------------------------
    @property
    def K(self) -> np.ndarray:
        return self.camera.K

    @property
    def D(self) -> np.ndarray:
        return self.camera.D

    @property
    def width(self) -> int:
        return self.camera.width

    @property
    def height(self) -> int:
        return self.camera.height

    def with_options(self, **changes) -> MarkerRenderer:
        """A renderer with some options changed (same layout and camera)."""
        return MarkerRenderer(self.layout, self.camera, self.T_base_camera, replace(self.options, **changes))

    @classmethod
    def from_yaml(cls, path=None, seed: int = 0, **options) -> MarkerRenderer:
        """Renderer of a layout file (default: the package's marker_layout.yaml) with RenderOptions fields."""
        return cls(load_layout(path or default_layout_path()), options=RenderOptions(**options), seed=seed)

    def body_poses(self, flexion: float, deviation: float, torsion: float = 0.0) -> dict[str, np.ndarray]:
        """Ground-truth T_camera_body of each body at the given wrist angles (rad)."""
        return self.body_poses_at(tip_pose(flexion, deviation, self.layout.wrist.length, torsion))

    def body_poses_at(self, T_base_tip: np.ndarray) -> dict[str, np.ndarray]:
        """Ground-truth T_camera_body of each body for a given disc-5 pose T_base_tip (4x4, m)."""
        T_camera_base = invert(self.T_base_camera)
        poses = {}
        for name, body in self.layout.bodies.items():
            T_base_disc = np.eye(4) if body.disc == 1 else T_base_tip
            poses[name] = T_camera_base @ T_base_disc @ body.T_disc_body
        return poses

    def render(
        self,
        wrist_flexion: float,
        wrist_deviation: float,
        torsion: float = 0.0,
        rng: np.random.Generator | None = None,
    ) -> np.ndarray:
        """The camera image (uint8) of the wrist at the given angles (rad); ``rng`` draws the noise.

        The wrist's shape is the constant-curvature bend of ``aruco_tracker.kinematics``.
        """
        length = self.layout.wrist.length
        T_base_tip = tip_pose(wrist_flexion, wrist_deviation, length, torsion)
        discs = disc_poses(wrist_flexion, wrist_deviation, self.layout.wrist.disc_stations, length)
        return self.render_pose(T_base_tip, discs, rng)

    def render_pose(
        self,
        T_base_tip: np.ndarray,
        T_base_discs: list[np.ndarray] | None = None,
        rng: np.random.Generator | None = None,
    ) -> np.ndarray:
        """The camera image (uint8) for any wrist shape: disc 5 at T_base_tip, the discs (drawn if given) at
        T_base_discs (4x4 each, m). This is the entry point for a model's pose (e.g. the GVS rod's)."""
        options = self.options
        scale = int(options.supersample)
        canvas = np.full(
            (self._ideal_height * scale, self._ideal_width * scale), options.background, np.float32
        )
        T_camera_base = invert(self.T_base_camera)
        items = []  # (depth, draw function)
        for name, T_camera_body in self.body_poses_at(np.asarray(T_base_tip, float)).items():
            for marker in self.layout.bodies[name].markers:
                T_camera_marker = T_camera_body @ marker.T_body_marker
                depth = float(T_camera_marker[2, 3])
                items.append((depth, lambda T=T_camera_marker, m=marker: self._draw_marker(canvas, T, m)))
        if options.draw_discs and T_base_discs is not None:
            for T_base_disc in T_base_discs:
                T_camera_disc = T_camera_base @ np.asarray(T_base_disc, float)
                items.append((float(T_camera_disc[2, 3]), lambda T=T_camera_disc: self._draw_disc(canvas, T)))
        for _, draw in sorted(items, key=lambda item: -item[0]):
            draw()
        ideal = (
            canvas
            if scale == 1
            else cv2.resize(canvas, (self._ideal_width, self._ideal_height), interpolation=cv2.INTER_AREA)
        )
        image = cv2.remap(ideal, self._map_x, self._map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        if options.blur_sigma > 0.0:
            image = cv2.GaussianBlur(image, (0, 0), options.blur_sigma)
        image *= self._lighting
        if options.noise_sigma > 0.0:
            generator = rng if rng is not None else self._rng
            image += options.noise_sigma * generator.standard_normal(image.shape, dtype=np.float32)
        image = np.clip(image + 0.5, 0, 255).astype(np.uint8)
        if options.encoding == "bgr8":
            image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        return image

    def project(self, points_camera: np.ndarray) -> np.ndarray:
        """Distorted pixel coordinates of points given in the camera frame (N, 3) -> (N, 2)."""
        points = np.asarray(points_camera, dtype=np.float64).reshape(-1, 1, 3)
        pixels, _ = cv2.projectPoints(points, np.zeros(3), np.zeros(3), self.camera.K, self.camera.D)
        return pixels.reshape(-1, 2)

    # -- internals --------------------------------------------------------------------------------------
    def _texture(self, marker_id: int) -> np.ndarray:
        """Marker image with its quiet zone, as reflectance 0 (black) .. 1 (white)."""
        cells = self._dictionary.markerSize + 2  # data bits plus the one-cell black border
        side = cells * TEXEL_PER_CELL
        marker = marker_image(self._dictionary, marker_id, side)
        pad = round(QUIET_ZONE_CELLS * TEXEL_PER_CELL)
        marker = cv2.copyMakeBorder(marker, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=255)
        return marker.astype(np.float32) / 255.0

    def _build_distortion_map(self) -> None:
        """For each distorted output pixel, its position in the ideal (undistorted, pinhole) image."""
        K = self.camera.K
        u, v = np.meshgrid(
            np.arange(self.camera.width, dtype=np.float64), np.arange(self.camera.height, dtype=np.float64)
        )
        pixels = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
        if self.camera.D.size and np.any(self.camera.D != 0.0):
            criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-10)
            # OpenCV 4.x spells the iterative variant separately; 5.x takes the criteria in undistortPoints
            undistort = getattr(cv2, "undistortPointsIter", cv2.undistortPoints)
            ideal = undistort(pixels, K, self.camera.D, np.eye(3), K, criteria=criteria).reshape(-1, 2)
        else:
            ideal = pixels.reshape(-1, 2)
        margin = 4  # px of ideal image beyond the extreme mapped positions (interpolation support)
        self._ideal_origin = (
            np.floor(ideal.min(axis=0)) - margin
        )  # ideal-image pixel (0, 0) in ideal pixel coords
        extent = np.ceil(ideal.max(axis=0)) + margin - self._ideal_origin + 1
        self._ideal_width, self._ideal_height = int(extent[0]), int(extent[1])
        shifted = (ideal - self._ideal_origin).astype(np.float32)
        self._map_x = shifted[:, 0].reshape(self.camera.height, self.camera.width)
        self._map_y = shifted[:, 1].reshape(self.camera.height, self.camera.width)
        options = self.options
        columns = np.linspace(-0.5, 0.5, self.camera.width, dtype=np.float32)
        self._lighting = np.tile(options.gain * (1.0 + options.gradient * columns), (self.camera.height, 1))

    def _to_canvas(self, points_camera: np.ndarray) -> np.ndarray | None:
        """Canvas (supersampled ideal image) coordinates of camera-frame points, or None if any is behind."""
        if np.any(points_camera[:, 2] < 0.01):
            return None
        K = self.camera.K
        ideal = (
            (points_camera[:, :2] / points_camera[:, 2:3]) * np.diag(K)[:2] + K[:2, 2] - self._ideal_origin
        )
        scale = int(self.options.supersample)
        # pixel centre i of the ideal image is at scale*i + (scale-1)/2 in the supersampled canvas
        return ideal * scale + (scale - 1) / 2.0

    def _draw_marker(self, canvas: np.ndarray, T_camera_marker: np.ndarray, marker) -> None:
        normal = T_camera_marker[:3, 2]
        if normal @ T_camera_marker[:3, 3] >= 0.0:
            return  # seen from behind
        texture = self._textures[marker.id]
        side = texture.shape[0]
        pad = QUIET_ZONE_CELLS * TEXEL_PER_CELL
        half = marker.size / 2.0 * side / (side - 2 * pad)  # half side of the quiet zone's outer edge (m)
        outline = np.array([[-half, half, 0.0], [half, half, 0.0], [half, -half, 0.0], [-half, -half, 0.0]])
        corners = self._to_canvas(outline @ T_camera_marker[:3, :3].T + T_camera_marker[:3, 3])
        if corners is None:
            return
        # texel centres at integers: the texture's outer edges are at -0.5 and side - 0.5
        source = np.array(
            [[-0.5, -0.5], [side - 0.5, -0.5], [side - 0.5, side - 0.5], [-0.5, side - 0.5]], np.float32
        )
        low = np.maximum(np.floor(corners.min(axis=0)).astype(int) - 1, 0)
        high = np.minimum(np.ceil(corners.max(axis=0)).astype(int) + 2, [canvas.shape[1], canvas.shape[0]])
        if np.any(high <= low):
            return
        region = canvas[low[1] : high[1], low[0] : high[0]]
        # warped `fine` times finer than the canvas (canvas pixel centre i at fine * i + (fine - 1) / 2), then
        # each canvas pixel gets the area average of its fine samples: I = (1 - α) I_behind + α I_marker, α the
        # marker's coverage of the pixel (MARKER_SAMPLES_PER_PIXEL)
        fine = max(1, -(-MARKER_SAMPLES_PER_PIXEL // int(self.options.supersample)))  # ceil
        target = (corners - low) * fine + (fine - 1) / 2.0
        homography = cv2.getPerspectiveTransform(source, target.astype(np.float32))
        size = (region.shape[1] * fine, region.shape[0] * fine)
        reflectance = np.full((size[1], size[0]), -1.0, np.float32)
        cv2.warpPerspective(
            texture,
            homography,
            size,
            dst=reflectance,
            flags=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_TRANSPARENT,
        )
        inside = (reflectance >= 0.0).astype(np.float32)
        options = self.options
        grey = inside * (options.black + (options.white - options.black) * reflectance)
        if fine > 1:
            area = (region.shape[1], region.shape[0])
            inside = cv2.resize(inside, area, interpolation=cv2.INTER_AREA)
            grey = cv2.resize(grey, area, interpolation=cv2.INTER_AREA)
        region *= 1.0 - inside
        region += grey

    def _draw_disc(self, canvas: np.ndarray, T_camera_disc: np.ndarray) -> None:
        angles = np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)
        radius = self.layout.wrist.disc_radius
        rim = np.stack([radius * np.cos(angles), radius * np.sin(angles), np.zeros_like(angles)], axis=1)
        points = self._to_canvas(rim @ T_camera_disc[:3, :3].T + T_camera_disc[:3, 3])
        if points is None:
            return
        shade = self.options.disc_grey * (0.6 + 0.4 * abs(float(T_camera_disc[2, 2])))  # darker when edge-on
        cv2.fillPoly(canvas, [np.round(points * 16).astype(np.int32)], float(shade), cv2.LINE_AA, shift=4)
