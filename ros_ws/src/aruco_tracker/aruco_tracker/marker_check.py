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

from dataclasses import dataclass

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
    included; ``inspect(...)`` gives the misfits and whether each marker reads as its own id (``decodes``)."""

    def __init__(self, dictionary, cells: int):
        self.dictionary = dictionary
        self.cells = cells
        self._patterns: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._batches: dict[tuple[int, ...], _Batch] = {}
        self._offsets = np.linspace(-PROFILE_HALF_WIDTH, PROFILE_HALF_WIDTH, PROFILE_SAMPLES)
        n = cells
        centres = np.stack(np.meshgrid(np.arange(n) + 0.5, np.arange(n) + 0.5), axis=-1)
        self._centres = centres.reshape(-1, 2)  # row-major (x, y) of every cell's centre, in cells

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

    def _batch(self, ids: tuple[int, ...]) -> _Batch:
        """The sample layout for this sequence of ids (frames see the same ones again and again, so it is
        kept): every marker's profile points and then its cell centres, in units of the marker side, padded
        to one length, and where each profile, centre and cell level is in the samples."""
        batch = self._batches.get(ids)
        if batch is not None:
            return batch
        patterns = [self._pattern(marker_id) for marker_id in ids]
        cells = self.cells**2
        counts = np.array([len(profiles) for profiles, _ in patterns])
        length = int(counts.max()) * PROFILE_SAMPLES + cells
        points = np.zeros((len(ids), length, 2))
        profile_index, centre_index = [], []
        for index, (profiles, _) in enumerate(patterns):
            own = np.concatenate([profiles.reshape(-1, 2), self._centres]) / self.cells
            points[index, : len(own)] = own
            points[index, len(own) :] = own[-1]  # padding: sampled, never read
            samples = len(profiles) * PROFILE_SAMPLES
            profile_index.append(index * length + np.arange(samples))
            centre_index.append(index * length + samples + np.arange(cells))
        white = np.array([cell_is_white for _, cell_is_white in patterns])
        # the black cells' then the white cells' values, per row padded with a sentinel (+inf, sorted last)
        masks = np.concatenate([~white, white])
        widest = int(masks.sum(axis=1).max())
        level_index = np.full((len(masks), max(widest, 1)), len(ids) * cells)
        for row, mask in enumerate(masks):
            chosen = np.flatnonzero(mask) + (row % len(ids)) * cells
            level_index[row, : len(chosen)] = chosen
        level_counts = masks.sum(axis=1)
        profile_index = np.concatenate(profile_index)
        profile_starts = profile_index[::PROFILE_SAMPLES]
        batch = _Batch(
            u=np.ascontiguousarray(points[..., 0]),
            v=np.ascontiguousarray(points[..., 1]),
            profile_index=profile_index,
            profile_ends=(profile_starts, profile_starts + PROFILE_SAMPLES - 1),
            centre_index=np.stack(centre_index),
            owner=np.repeat(np.arange(len(ids)), counts),
            counts=counts,
            white=white,
            level_index=level_index,
            level_picks=(np.maximum(level_counts - 1, 0) // 2, np.minimum(level_counts // 2, widest - 1)),
            level_counts=level_counts,
        )
        if len(self._batches) > 256:  # bounded: a scene with ever new sets of ids
            self._batches.clear()
        self._batches[ids] = batch
        return batch

    def damaged(self, gray: np.ndarray, ids: np.ndarray, corners: np.ndarray) -> np.ndarray:
        """(N,) bool: the inner edges off by more than ``MAX_MISFIT``."""
        return self.misfits(gray, ids, corners) > MAX_MISFIT  # NaN (not judged): False

    def misfits(self, gray: np.ndarray, ids: np.ndarray, corners: np.ndarray) -> np.ndarray:
        """Per marker, the RMS offset (px) of its inner edges from where its corners put them."""
        return self.inspect(gray, ids, corners)[0]

    def inspect(
        self, gray: np.ndarray, ids: np.ndarray, corners: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Per marker, its misfit (px, as ``misfits``) and whether it decodes as its id: every cell, the
        black border included, on its side of the mid level between the marker's black and white cells (its
        centre sampled through the corners' homography), with at least ``MIN_CONTRAST`` between them.

        All markers at once (their samples through their homographies in one batched product, one remap),
        written for speed: it runs on every marker of every frame."""
        if len(ids) == 0:
            return np.zeros(0), np.zeros(0, dtype=bool)
        markers = len(ids)
        batch = self._batch(tuple(np.asarray(ids).tolist()))
        # every sample through its marker's homography from the unit square (coefficients (N, 1) against
        # the (N, L) unit coordinates: broadcasting along the long axis)
        a, b, c, d, e, f, g, h = _unit_square_homographies(corners)
        u, v = batch.u, batch.v
        w = g * u + h * v + 1.0
        map_x = ((a * u + b * v + c) / w).astype(np.float32).reshape(1, -1)
        map_y = ((d * u + e * v + f) / w).astype(np.float32).reshape(1, -1)
        values = cv2.remap(gray, map_x, map_y, cv2.INTER_LINEAR).reshape(-1).astype(np.float64)
        centre_values = values[batch.centre_index]  # (N, cells²)
        # the black and white cells' medians (rows padded with +inf, sorted last)
        ordered = np.sort(np.append(centre_values, np.inf)[batch.level_index], axis=1)
        rows = np.arange(len(ordered))
        low, high = batch.level_picks
        medians = np.where(batch.level_counts > 0, 0.5 * (ordered[rows, low] + ordered[rows, high]), np.nan)
        black_level, white_level = medians[:markers], medians[markers:]
        contrast = white_level - black_level
        middle = 0.5 * (black_level + white_level)
        decodes = (contrast >= MIN_CONTRAST) & ((centre_values > middle[:, None]) == batch.white).all(axis=1)
        # each inner edge's profile (dark side first) crosses the middle level where, in cells from its centre
        profiles = values[batch.profile_index].reshape(-1, PROFILE_SAMPLES)
        owner = batch.owner
        threshold = middle[owner]
        above = profiles >= threshold[:, None]
        first = np.minimum(np.maximum(above.argmax(axis=1), 1), PROFILE_SAMPLES - 1)
        at = np.arange(len(profiles)) * PROFILE_SAMPLES + first
        flat = profiles.reshape(-1)
        before, after = flat[at - 1], flat[at]
        rise = np.maximum(after - before, 1e-9 * np.maximum(contrast, 1e-9)[owner])
        t = self._offsets
        fraction = np.minimum(np.maximum((threshold - before) / rise, 0.0), 1.0)
        crossing = t[first - 1] + fraction * (t[1] - t[0])
        # no crossing inside the profile: the edge is beyond it, at least half a profile off
        crossing = np.where(~above.any(axis=1), t[-1], np.where(above[:, 0], t[0], crossing))
        start, end = batch.profile_ends
        xs, ys = map_x.reshape(-1), map_y.reshape(-1)
        px_per_cell = np.hypot(xs[end] - xs[start], ys[end] - ys[start]) / (t[-1] - t[0])
        squares = np.bincount(owner, weights=(crossing * px_per_cell) ** 2, minlength=markers)
        misfit = np.sqrt(squares / np.maximum(batch.counts, 1))
        return np.where((contrast >= MIN_CONTRAST) & (batch.counts > 0), misfit, np.nan), decodes


@dataclass(frozen=True)
class _Batch:
    """Where ``MarkerChecker.inspect`` samples a sequence of markers (N of them, L samples each)."""

    u: np.ndarray  # (N, L) x of each sample, in units of the marker side: profiles, centres, padding
    v: np.ndarray  # (N, L) y
    profile_index: np.ndarray  # (E·S,) the profiles' samples in the flattened (N·L) samples
    profile_ends: tuple[np.ndarray, np.ndarray]  # (E,) each profile's first and last sample
    centre_index: np.ndarray  # (N, cells²) each marker's cell centres
    owner: np.ndarray  # (E,) the marker of each profile
    counts: np.ndarray  # (N,) profiles per marker
    white: np.ndarray  # (N, cells²) whether each cell is white
    level_index: np.ndarray  # (2N, C) black cells of each marker, then white ones, in the (N·cells²) centres
    level_picks: tuple[np.ndarray, np.ndarray]  # (2N,) the two middle entries of each sorted row
    level_counts: np.ndarray  # (2N,) cells in each row


def _unit_square_homographies(corners: np.ndarray) -> tuple[np.ndarray, ...]:
    """Per marker, the homography (a, b, c, d, e, f, g, h; each (N, 1)) taking the unit square's corners
    (0, 0), (1, 0), (1, 1), (0, 1) to ``corners`` (N, 4, 2), in closed form (Heckbert):
    x = (a u + b v + c) / (g u + h v + 1), y = (d u + e v + f) / (g u + h v + 1)."""
    x0, x1, x2, x3 = (corners[:, k, 0, None] for k in range(4))
    y0, y1, y2, y3 = (corners[:, k, 1, None] for k in range(4))
    dx1, dx2, dx3 = x1 - x2, x3 - x2, x0 - x1 + x2 - x3
    dy1, dy2, dy3 = y1 - y2, y3 - y2, y0 - y1 + y2 - y3
    denominator = dx1 * dy2 - dx2 * dy1
    denominator = np.where(np.abs(denominator) > 1e-12, denominator, 1e-12)  # a degenerate quad: no marker
    g = (dx3 * dy2 - dx2 * dy3) / denominator
    h = (dx1 * dy3 - dx3 * dy1) / denominator
    return x1 - x0 + g * x1, x3 - x0 + h * x3, x0, y1 - y0 + g * y1, y3 - y0 + h * y3, y0, g, h
