"""Sub-pixel marker corners from the four edges of the black square (line fits to edge crossings).

OpenCV's CORNER_REFINE_SUBPIX (cornerSubPix) is biased toward the marker's inside by ~0.1–0.3 px on sharp
synthetic views and more on oblique ones, which is several tenths of a degree of tilt for a 40 px marker. Here
each edge is sampled at points along its middle part; at each point the intensity profile across the edge (21
bilinear samples over ±h, h below one marker cell so only the black border and the white quiet zone are seen)
is cut at the mid level between its two ends, which locates the edge to a fraction of a pixel, and the edge's
position is then taken from the profile's area over ±AREA_WINDOW·h around that crossing: normalised to 0 at
the dark end and 1 at the bright one, a step at u in a window [c − w, c + w] has the area c + w − u, whatever
a symmetric blur (its tails cut by the window cancel on the two sides). The mid-level crossing alone moves with
the edge's sub-pixel phase (a sharp edge is under-sampled and its bilinear interpolation is no erf): up to
~0.15 px on an edge near a pixel row or column, where the samples along it all have the same phase, which
tilted a lone 40 px hand marker by up to ±0.6° (with or without noise); the area is what the pixels conserve,
so it does not. A total-least-squares line goes through each edge's crossings and the corners are the
intersections of consecutive lines. Lens distortion bends an edge by far less than the noise over a marker's
extent, so straight lines are used.

``refine_corners_checked`` also says which markers look partly hidden (``DAMAGE_LINE_RMS``: the tracker leaves
them out of its body fits) and refines a blurred image's corners twice (``BLURRED_EDGE_WIDTH``).
"""

from __future__ import annotations

import cv2
import numpy as np

EDGE_SPAN = (0.15, 0.85)  # part of each edge used (the ends are spoilt by the corner)
AREA_WINDOW = 0.5  # half width of the area window around the mid-level crossing, in units of h

#: a marker is taken for damaged (partly hidden: a plate, a finger, the other body) when its edge fit shows it:
#: - an edge's crossings scatter about their line by more than DAMAGE_LINE_RMS px (RMS);
#: - at least DAMAGE_DIPS samples of one edge have a contrast across the edge below DAMAGE_CONTRAST of the
#:   marker's median (part of the white quiet zone or of the black border covered), counted only on edges
#:   whose cell, across the edge, is at least twice the profile's half width (on smaller or more oblique
#:   cells the profile reaches the data cells and its contrast varies anyway);
#: - a corner's line fit fails or lands more than 2 px from the detector's corner.
#: On clean renders (the benchmark's configurations: noise σ up to 10, blur σ 1 px, 10 to 40 mm markers,
#: 320x240 to 1280x960, 0.25 to 0.5 m) no marker within 60° of face-on whose corners are right (< 0.3 px) is
#: flagged; of the markers within 75° whose corners an opaque plate put more than 0.6 px off (grey, black or
#: white plates of 1 to 1.5x a neighbouring marker), 70 % are (89 % of those more than 1.5 px off). Those it
#: misses are mostly markers whose black border the plate shortened evenly (straight edges, full contrast).
DAMAGE_LINE_RMS = 0.25
DAMAGE_CONTRAST = 0.45
DAMAGE_DIPS = 2


def refine_corners(gray: np.ndarray, corners: np.ndarray, cells: int) -> np.ndarray:
    """Refined (N, 4, 2) corners; ``cells`` = marker cells a side including the black border (e.g. 6 for
    4x4)."""
    return refine_corners_checked(gray, corners, cells)[0]


def refine_corners_checked(
    gray: np.ndarray, corners: np.ndarray, cells: int
) -> tuple[np.ndarray, np.ndarray]:
    """Refined (N, 4, 2) corners and, per marker, whether its edges look damaged (N,) bool: see
    ``DAMAGE_LINE_RMS``."""
    if len(corners) == 0:
        return corners, np.zeros(0, dtype=bool)
    refined, damaged, widths = _refine_pass(gray, np.asarray(corners, dtype=np.float64), cells)
    if float(np.median(widths)) > BLURRED_EDGE_WIDTH:
        refined, damaged_again, _ = _refine_pass(gray, refined, cells)
        damaged |= damaged_again
    return refined, damaged


#: the image's edges are taken for blurred when the median over its markers of the edge width (25–75 % rise,
#: px; a marker's second widest edge, so that a motion blur, which widens two of its edges, counts) exceeds
#: this. Then the corners are refined a second time with the profiles centred on the first pass's lines:
#: from the detector's corners (~1 px off) a ramp wider than the profile's ±h runs into one of its ends and
#: biases the levels, hence the crossing (a 5 px horizontal motion blur: 0.1–0.4 px, up to 1.5° of hand
#: tilt; after the second pass 0.03–0.13 px). Per frame, that median is 0.9–1.25 px on the benchmark's clean
#: configurations, 1.5–1.65 px at a Gaussian blur of σ 1 px or a 3 px motion blur, 2.2–2.5 px at a 5 px motion
#: blur. The second pass costs ~1 ms a frame; on sharp images it would also move the default sequence's
#: figures (0.041 -> 0.039° raw RMS), which is why it is kept for blurred ones.
BLURRED_EDGE_WIDTH = 2.0


def _refine_pass(
    gray: np.ndarray, corners: np.ndarray, cells: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One refinement of ``corners`` (N, 4, 2) from profiles across the edges they define: the refined
    corners, whether each marker looks damaged (``DAMAGE_LINE_RMS``), and each marker's edge width (px, see
    ``BLURRED_EDGE_WIDTH``)."""
    starts = corners  # (N, 4, 2): edge k runs from corner k to corner k+1
    ends = np.roll(corners, -1, axis=1)
    vectors = ends - starts
    lengths = np.linalg.norm(vectors, axis=2, keepdims=True)
    directions = vectors / np.maximum(lengths, 1e-9)
    normals = np.stack([-directions[..., 1], directions[..., 0]], axis=-1)
    cell_px = lengths.mean(axis=1, keepdims=True) / cells  # (N, 1, 1)
    half_width = np.clip(0.45 * cell_px, 1.0, 4.0)
    n_points = 12
    fractions = np.linspace(*EDGE_SPAN, n_points)
    n_offsets = 21  # samples across the edge over ±h (h <= 4 px, so <= 0.4 px apart)
    unit_offsets = np.linspace(-1.0, 1.0, n_offsets)  # scaled by each marker's half width
    offsets = unit_offsets[None, None, None, :] * half_width[..., None]  # (N, 1, 1, S)
    along = starts[:, :, None, :] + fractions[None, None, :, None] * vectors[:, :, None, :]  # (N, 4, P, 2)
    samples = along[..., None, :] + offsets[..., None] * normals[:, :, None, None, :]  # (N, 4, P, S, 2)
    shape = samples.shape[:-1]
    map_x = samples[..., 0].reshape(-1, n_offsets).astype(np.float32)
    map_y = samples[..., 1].reshape(-1, n_offsets).astype(np.float32)
    profiles = cv2.remap(gray, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE).astype(
        np.float64
    )
    # orient every profile dark -> bright so the crossing is an upward one
    ends_low = profiles[:, :2].mean(axis=1)
    ends_high = profiles[:, -2:].mean(axis=1)
    flip = ends_low > ends_high
    profiles[flip] = profiles[flip, ::-1]
    sign = np.where(flip, -1.0, 1.0)
    dark, bright = np.minimum(ends_low, ends_high), np.maximum(ends_low, ends_high)
    level = (dark + bright) / 2.0
    above = profiles >= level[:, None]
    first = np.argmax(above, axis=1).clip(1, n_offsets - 1)
    rows = np.arange(len(profiles))
    before, after = profiles[rows, first - 1], profiles[rows, first]
    fraction = np.clip((level - before) / np.maximum(after - before, 1e-9), 0.0, 1.0)
    step = unit_offsets[1] - unit_offsets[0]
    crossing_unit = unit_offsets[first - 1] + fraction * step  # mid-level crossing: phase-biased
    # the area of the normalised profile over a window of ±AREA_WINDOW (at most: it stays inside the profile)
    # centred on that crossing, by the trapezoid rule on a uniform grid: phase-free
    normalised = (profiles - dark[:, None]) / np.maximum(bright - dark, 1e-9)[:, None]
    window = np.minimum(1.0 - np.abs(crossing_unit), AREA_WINDOW)
    grid = crossing_unit[:, None] + window[:, None] * np.linspace(-1.0, 1.0, 2 * n_offsets - 1)[None, :]
    position = (grid - unit_offsets[0]) / step
    low = np.clip(np.floor(position).astype(int), 0, n_offsets - 2)
    weight = position - low
    resampled = (1.0 - weight) * np.take_along_axis(normalised, low, axis=1) + weight * np.take_along_axis(
        normalised, low + 1, axis=1
    )
    spacing = window / (n_offsets - 1)  # grid step (2 w over 2 n_offsets - 2 intervals)
    area = spacing * (resampled.sum(axis=1) - 0.5 * (resampled[:, 0] + resampled[:, -1]))
    crossing_unit = np.where(window > 2.0 * step, crossing_unit + window - area, crossing_unit)
    contrast_ok = np.abs(ends_high - ends_low) > 10.0  # grey levels: otherwise the profile is not an edge
    crossing = (sign * crossing_unit).reshape(shape[:3]) * half_width  # px along the normal, (N, 4, P)
    valid = contrast_ok.reshape(shape[:3])
    points = along + crossing[..., None] * normals[:, :, None, :]  # (N, 4, P, 2)
    # total-least-squares line per edge from the valid points' weighted mean and scatter (batched 2x2 eigh)
    weights = valid.astype(np.float64)
    count = weights.sum(axis=2)  # (N, 4)
    centre = (points * weights[..., None]).sum(axis=2) / np.maximum(count, 1.0)[..., None]
    deviation = (points - centre[:, :, None, :]) * np.sqrt(weights)[..., None]
    scatter = np.einsum("nepi,nepj->neij", deviation, deviation)
    eigenvalues, eigenvectors = np.linalg.eigh(scatter)
    line_normal = eigenvectors[..., :, 0]  # smallest eigenvalue: across the edge, (N, 4, 2)
    offset = np.sum(line_normal * centre, axis=-1)  # line: normal . x = offset
    # corner k is where edge k-1 (ending at it) meets edge k (starting at it)
    previous_normal, previous_offset = np.roll(line_normal, 1, axis=1), np.roll(offset, 1, axis=1)
    matrix = np.stack([previous_normal, line_normal], axis=-2)  # (N, 4, 2, 2)
    determinant = np.linalg.det(matrix)
    usable = (count >= 3) & np.roll(count >= 3, 1, axis=1) & (np.abs(determinant) > 1e-6)
    safe = np.where(usable[..., None, None], matrix, np.eye(2))
    intersection = np.linalg.solve(safe, np.stack([previous_offset, offset], axis=-1)[..., None])[..., 0]
    # a wild fit (an edge hidden or spoilt) keeps the detector's corner
    usable &= np.linalg.norm(intersection - corners, axis=-1) < 2.0
    # damage: scatter of each edge's crossings about its line (smallest eigenvalue of the scatter), contrast
    # dips along the edges, corners left to the detector
    line_rms = np.sqrt(np.maximum(eigenvalues[..., 0], 0.0) / np.maximum(count, 1.0))
    contrast = (bright - dark).reshape(len(corners), 4, -1)
    low = contrast < DAMAGE_CONTRAST * np.median(contrast.reshape(len(corners), -1), axis=1)[:, None, None]
    # the cell across edge k: the mean distance of the two far corners from its line, over the cells a side
    far = np.abs(np.sum((np.roll(corners, -2, axis=1) - starts) * normals, axis=-1))
    far += np.abs(np.sum((np.roll(corners, -3, axis=1) - starts) * normals, axis=-1))
    resolved = 0.5 * far / cells >= 2.0 * half_width[..., 0]  # (N, 4)
    dips = (low.sum(axis=2) * resolved).max(axis=1) >= DAMAGE_DIPS
    damaged = ~usable.all(axis=1) | (line_rms.max(axis=1) > DAMAGE_LINE_RMS) | dips
    spacing = half_width.reshape(-1) * step
    widths = _edge_widths(profiles, dark, bright, valid, spacing)
    return np.where(usable[..., None], intersection, corners), damaged, widths


def _edge_widths(
    profiles: np.ndarray, dark: np.ndarray, bright: np.ndarray, valid: np.ndarray, spacing: np.ndarray
) -> np.ndarray:
    """Each marker's second widest edge (px): per edge, the mean over its valid profiles (dark to bright,
    ``spacing`` px a sample for each marker) of the distance between the 25 % and 75 % crossings, with the
    levels the marker's median dark and bright ends (a profile's own ends may lie on the ramp)."""
    # profiles (N·4·P, S) in marker, edge, point order; dark, bright (N·4·P,); valid (N, 4, P)
    markers, _, points = valid.shape
    n_offsets = profiles.shape[1]
    dark_level = np.repeat(np.median(dark.reshape(markers, -1), axis=1), 4 * points)
    bright_level = np.repeat(np.median(bright.reshape(markers, -1), axis=1), 4 * points)
    normalised = (profiles - dark_level[:, None]) / np.maximum(bright_level - dark_level, 1e-9)[:, None]
    rows = np.arange(len(profiles))

    def crossing(level: float) -> np.ndarray:  # the first upward crossing of ``level``, in samples
        first = np.argmax(normalised >= level, axis=1).clip(1, n_offsets - 1)
        before, after = normalised[rows, first - 1], normalised[rows, first]
        return first - 1 + np.clip((level - before) / np.maximum(after - before, 1e-9), 0.0, 1.0)

    widths = (crossing(0.75) - crossing(0.25)).reshape(markers, 4, points) * spacing[:, None, None]
    # per edge, the mean of its valid profiles' widths
    count = valid.sum(axis=2)
    per_edge = np.where(valid, widths, 0.0).sum(axis=2) / np.maximum(count, 1)
    return np.sort(per_edge, axis=1)[:, -2]
