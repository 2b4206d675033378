"""Does a decoded marker look like itself? Its inner cell edges where its corners put them (ROS-free).

A marker partly hidden may still decode, with corners that no longer are its own: an opaque plate along a
side of its black border shortens (white plate) or lengthens (black plate) it evenly, so the edges stay
straight and sharp and ``edge_refinement``'s checks see nothing, yet the corners are 1–3 px off and a body
seen through that marker alone is tilted by degrees. The cells inside tell: through the homography of the
four corners, every edge between two cells of different colour (from the dictionary's bit pattern, the black
border included) is predicted at an integer cell coordinate; the image's profile across it (two places on
each edge, ±0.45 cell) crosses the mid level between the marker's black and white cells somewhere, and the
RMS of those offsets (px) is the marker's misfit. Lens distortion within a marker is neglected (as in the
edge fits).

On clean renders (the benchmark's configurations, a 5 px motion blur) the misfit of markers within 75° of
face-on whose corners are right (< 0.3 px) is at most 0.38 px (median 0.04–0.08 px); of the markers a plate
left with corners more than 1.5 px off and that ``edge_refinement`` did not flag, 29 of 30 exceed
``MAX_MISFIT``. (A check that the white quiet zone is white was tried and dropped: a plate over the quiet zone
alone leaves the corners right, and leaving such a marker out made the body rest on worse ones.)
"""

from __future__ import annotations

import cv2
import numpy as np

#: a marker whose inner edges are off by more than this RMS (px) is taken for damaged
MAX_MISFIT = 0.4
#: samples a profile, over ±PROFILE_HALF_WIDTH cell across the predicted edge
PROFILE_SAMPLES = 10
PROFILE_HALF_WIDTH = 0.45
#: the marker's black and white cells must differ by this many grey levels to be judged at all
MIN_CONTRAST = 20.0


class MarkerChecker:
    """``misfits(gray, ids, corners) -> (N,)`` px (NaN where a marker cannot be judged: too little contrast)
    and ``damaged(...)`` from them, for markers of ``dictionary`` with ``cells`` cells a side, black border
    included."""

    def __init__(self, dictionary, cells: int):
        self.dictionary = dictionary
        self.cells = cells
        self._patterns: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._offsets = np.linspace(-PROFILE_HALF_WIDTH, PROFILE_HALF_WIDTH, PROFILE_SAMPLES)
        n = cells
        self._canonical = np.float32([[0, 0], [n, 0], [n, n], [0, n]])  # TL, TR, BR, BL in cells (x, y)
        centres = np.stack(np.meshgrid(np.arange(n) + 0.5, np.arange(n) + 0.5), axis=-1)
        self._centres = centres.reshape(-1, 1, 2)  # row-major (x, y) of every cell's centre

    def _pattern(self, marker_id: int) -> tuple[np.ndarray, np.ndarray]:
        """Profile points (E, S, 2) in cells across each inner edge, dark side first; whether each cell is
        white (row-major)."""
        if marker_id not in self._patterns:
            from aruco_tracker.detection import marker_image  # here: detection imports this module

            n, texels = self.cells, 10
            image = marker_image(self.dictionary, marker_id, n * texels)
            white = image[texels // 2 :: texels, texels // 2 :: texels] > 127  # (rows, columns)
            t = self._offsets
            profiles = []
            for row in range(n):
                for column in range(n):
                    for d_row, d_column in ((0, 1), (1, 0)):  # the edge to the right, the edge below
                        r, c = row + d_row, column + d_column
                        if r >= n or c >= n or white[row, column] == white[r, c]:
                            continue
                        sign = 1.0 if not white[row, column] else -1.0  # profile runs dark -> bright
                        for along in (0.3, 0.7):
                            if d_column:  # vertical edge at x = column + 1
                                x, y = column + 1 + sign * t, np.full_like(t, row + along)
                            else:  # horizontal edge at y = row + 1
                                x, y = np.full_like(t, column + along), row + 1 + sign * t
                            profiles.append(np.stack([x, y], axis=1))
            self._patterns[marker_id] = (
                np.array(profiles).reshape(-1, PROFILE_SAMPLES, 2),
                white.reshape(-1),
            )
        return self._patterns[marker_id]

    def damaged(self, gray: np.ndarray, ids: np.ndarray, corners: np.ndarray) -> np.ndarray:
        """(N,) bool: the inner edges off by more than ``MAX_MISFIT``."""
        return self.misfits(gray, ids, corners) > MAX_MISFIT  # NaN (not judged): False

    def misfits(self, gray: np.ndarray, ids: np.ndarray, corners: np.ndarray) -> np.ndarray:
        """Per marker, the RMS offset (px) of its inner edges from where its corners put them."""
        if len(ids) == 0:
            return np.zeros(0)
        patterns = [self._pattern(int(marker_id)) for marker_id in ids]
        markers = len(ids)
        # every marker's profile points, then every marker's cell centres, through its corners' homography
        counts = np.array([len(profiles) for profiles, _ in patterns])
        owner = np.repeat(np.arange(markers), counts)  # marker of each profile
        mapped_profiles, mapped_centres = [], []
        for (profiles, _), marker_corners in zip(patterns, corners, strict=True):
            H = cv2.getPerspectiveTransform(self._canonical, np.float32(marker_corners))
            mapped_profiles.append(cv2.perspectiveTransform(profiles.reshape(-1, 1, 2), H).reshape(-1, 2))
            mapped_centres.append(cv2.perspectiveTransform(self._centres, H).reshape(-1, 2))
        points = np.concatenate(mapped_profiles + mapped_centres).astype(np.float32)
        values = cv2.remap(gray, points[None, :, 0], points[None, :, 1], cv2.INTER_LINEAR).reshape(-1)
        values = values.astype(np.float64)
        samples = int(counts.sum()) * PROFILE_SAMPLES
        profiles, centre_values = (
            values[:samples].reshape(-1, PROFILE_SAMPLES),
            values[samples:].reshape(markers, -1),
        )
        white = np.array([cell_is_white for _, cell_is_white in patterns])
        black_level, white_level = _masked_median(centre_values, ~white), _masked_median(centre_values, white)
        contrast = white_level - black_level
        level = (profiles - black_level[owner, None]) / np.maximum(contrast, 1e-9)[owner, None]
        above = level >= 0.5
        first = np.argmax(above, axis=1).clip(1, PROFILE_SAMPLES - 1)
        rows = np.arange(len(level))
        before, after = level[rows, first - 1], level[rows, first]
        t = self._offsets
        crossing = t[first - 1] + np.clip((0.5 - before) / np.maximum(after - before, 1e-9), 0.0, 1.0) * (
            t[1] - t[0]
        )
        # no crossing inside the profile: the edge is beyond it, at least half a profile off
        crossing = np.where(~above.any(axis=1), t[-1], np.where(above[:, 0], t[0], crossing))
        ends = points[:samples].reshape(-1, PROFILE_SAMPLES, 2)
        px_per_cell = np.linalg.norm(ends[:, -1] - ends[:, 0], axis=1) / (t[-1] - t[0])
        squares = np.bincount(owner, weights=(crossing * px_per_cell) ** 2, minlength=markers)
        misfit = np.sqrt(squares / np.maximum(counts, 1))
        return np.where((contrast >= MIN_CONTRAST) & (counts > 0), misfit, np.nan)


def _masked_median(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Per row of ``values`` (N, M), the median of the entries where ``mask``; NaN for a row without any."""
    ordered = np.sort(np.where(mask, values, np.inf), axis=1)
    count = mask.sum(axis=1)
    rows = np.arange(len(values))
    low = ordered[rows, np.maximum(count - 1, 0) // 2]
    high = ordered[rows, np.minimum(count // 2, values.shape[1] - 1)]
    return np.where(count > 0, 0.5 * (low + high), np.nan)
