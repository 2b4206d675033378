"""Sub-pixel marker corners from the four edges of the black square (line fits to edge crossings).

OpenCV's CORNER_REFINE_SUBPIX (cornerSubPix) is biased toward the marker's inside by ~0.1–0.3 px on sharp
synthetic views and more on oblique ones, which is several tenths of a degree of tilt for a 40 px marker. Here
each edge is sampled at points along its middle part; at each point the intensity profile across the edge (21
bilinear samples over ±h, h below one marker cell so only the black border and the white quiet zone are seen)
is cut at the mid level between its two ends, which locates the edge to a fraction of a pixel, and the edge's
position is then taken from the profile's area over ±AREA_WINDOW·h around that crossing: normalised to 0 at
the dark end and 1 at the bright one, a step at u in a window [c − w, c + w] has the area c + w − u, whatever
a symmetric blur (its tails cut by the window cancel on the two sides when the window is centred on the edge,
hence the area is taken again around its own estimate: ``AREA_STEPS``). The mid-level crossing alone moves with
the edge's sub-pixel phase (a sharp edge is under-sampled and its bilinear interpolation is no erf): up to
~0.15 px on an edge near a pixel row or column, where the samples along it all have the same phase, which
tilted a lone 40 px hand marker by up to ±0.6° (with or without noise); the area is what the pixels conserve,
so it does not. A total-least-squares line goes through each edge's crossings and the corners are the
intersections of consecutive lines. Lens distortion bends an edge by far less than the noise over a marker's
extent, so straight lines are used.

``refine_corners_checked`` also says which markers look partly hidden (``DAMAGE_LINE_RMS``: the tracker leaves
them out of its body fits) and refines a blurred image's corners twice (``BLURRED_EDGE_WIDTH``).
``refine_corners_contrast`` adds each marker's weakest edge contrast, and, for corners predicted from the
frames before (``near``), also reads the levels at fixed distances from each crossing, not only at the
profile's ends, which makes the result nearly independent of where the pass started (the tracker's markers
between full searches).

Speed: every marker of every frame goes through here, so a pass is a few dozen whole-array numpy operations
over all markers at once (one remap for all profiles; closed forms for the 2x2 line fits and intersections;
the area as the exact integral of the profile's linear interpolation, from its cumulative sums).
"""

from __future__ import annotations

import cv2
import numpy as np

EDGE_SPAN = (0.15, 0.85)  # part of each edge used (the ends are spoilt by the corner)
AREA_WINDOW = 0.5  # half width of the area window around the mid-level crossing, in units of h
#: area estimates per profile, each around the last (the first around the mid-level crossing): see
#: ``_area_edge``. With one, part of the crossing's phase error stayed in (blur σ 0.5 px: the hand's centre
#: marker at 58°, fitted from its true corners, had its foreshortened edges turned by 0.032-0.039 px at the
#: corners, 0.019-0.025 px with three); on pure flexion and deviation poses at 20-55° of bend, noise-free, the
#: hand's angle error went 0.037 -> 0.027° RMS (worst 0.083 -> 0.059°, at ±55° where the hand is seen
#: through one marker), the per-frame scatter at noise σ 2 unchanged. A wider window (0.7 h) took the bias
#: a little further down (0.022° RMS) but the scatter up by ~20 %.
AREA_STEPS = 3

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
    gray: np.ndarray, corners: np.ndarray, cells: int, passes: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Refined (N, 4, 2) corners and, per marker, whether its edges look damaged (N,) bool: see
    ``DAMAGE_LINE_RMS``. ``passes``: how many times (each from the last one's corners; a marker damaged in
    any is damaged); by default once, twice if the image is blurred (``BLURRED_EDGE_WIDTH``)."""
    return refine_corners_contrast(gray, corners, cells, passes)[:2]


def refine_corners_contrast(
    gray: np.ndarray, corners: np.ndarray, cells: int, passes: int | None = None, near: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``refine_corners_checked`` and, per marker, its weakest edge profile's contrast (dark to bright end)
    over the median of its profiles' in the last pass: ~0.85–1 on a clean marker, less where something
    covers part of its border or quiet zone (below ``DAMAGE_CONTRAST`` on two samples of an edge it is
    damaged). ``near``: ``corners`` are already within ~0.1 of a profile's half width of the edges (predicted
    from the frames before, not the detector's), so each profile's levels are also read at fixed distances
    from its crossing, not only at its ends (``_refine_pass``): the result then hardly depends on them."""
    if len(corners) == 0:
        return corners, np.zeros(0, dtype=bool), np.zeros(0)
    refined, damaged, widths, weakest = _refine_pass(
        gray, np.asarray(corners, dtype=np.float64), cells, widths=passes is None, levels_at_crossing=near
    )
    if passes is None:
        passes = 2 if float(_row_median(widths[None, :])[0]) > BLURRED_EDGE_WIDTH else 1
    for _ in range(passes - 1):
        refined, damaged_again, _, weakest = _refine_pass(
            gray, refined, cells, widths=False, levels_at_crossing=near
        )
        damaged |= damaged_again
    return refined, damaged, weakest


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


_POINTS = 12  # profiles along each edge, over EDGE_SPAN
#: where a profile's dark and bright levels are read (two places each, in units of h from its mid-level
#: crossing; within the profile's ±h as long as the pass started within 0.1 h of the edge)
_LEVEL_OFFSETS = np.array([[-0.9], [-0.8], [0.8], [0.9]])
_OFFSETS = 21  # samples across the edge over ±h (h <= 4 px, so <= 0.4 px apart)
_FRACTIONS = np.linspace(*EDGE_SPAN, _POINTS)
_UNIT_OFFSETS = np.linspace(-1.0, 1.0, _OFFSETS)  # scaled by each marker's half width h
_UNIT_STEP = float(_UNIT_OFFSETS[1] - _UNIT_OFFSETS[0])
_NEXT, _PREVIOUS = np.array([1, 2, 3, 0]), np.array([3, 0, 1, 2])  # edge k: from corner k to corner k+1
_OPPOSITE, _LAST = np.array([2, 3, 0, 1]), np.array([3, 0, 1, 2])  # the two corners off edge k
_WIDTH_LEVELS = np.array([[0.25], [0.75]])  # the edge width is the rise between these levels
#: ``profile @ _CUMULATIVE``: the trapezoid integral of a profile from its first sample to each sample (unit
#: spacing), i.e. the exact integral of its linear interpolation
_CUMULATIVE = np.zeros((_OFFSETS, _OFFSETS))
for _i in range(1, _OFFSETS):
    _CUMULATIVE[: _i + 1, _i] = 1.0
    _CUMULATIVE[[0, _i], _i] = 0.5


def _row_median(values: np.ndarray) -> np.ndarray:
    """Median of each row of a 2-D array (np.median's overhead is ten times a sort of these small rows)."""
    ordered = np.sort(values, axis=1)
    count = values.shape[1]
    return 0.5 * (ordered[:, (count - 1) // 2] + ordered[:, count // 2])


def _refine_pass(
    gray: np.ndarray, corners: np.ndarray, cells: int, widths: bool = True, levels_at_crossing: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
    """One refinement of ``corners`` (N, 4, 2) from profiles across the edges they define: the refined
    corners, whether each marker looks damaged (``DAMAGE_LINE_RMS``), each marker's edge width (px, see
    ``BLURRED_EDGE_WIDTH``; None unless ``widths``) and its weakest profile's contrast relative to its median
    one. ``levels_at_crossing``: see below (for corners already within ~0.1 h of the edges: predicted ones).

    Written for speed (a few dozen whole-array operations for all markers at once, closed forms for the 2x2
    line fits and intersections): it runs on every marker of every frame."""
    markers = len(corners)
    vectors = corners[:, _NEXT] - corners  # (N, 4, 2)
    lengths = np.sqrt((vectors * vectors).sum(axis=2))
    directions = vectors / np.maximum(lengths, 1e-9)[..., None]
    # outward normals: ArUco's corners run clockwise in the image (y down), so these point from the black
    # border to the white quiet zone and a profile sampled along them usually runs dark -> bright as it is
    out_x, out_y = directions[..., 1], -directions[..., 0]
    half_width = np.minimum(
        np.maximum(0.45 * (lengths.sum(axis=1) / 4.0) / cells, 1.0), 4.0
    )  # (N,) px: < a cell
    # the profiles' centres on each edge, x and y apart (a trailing axis of 2 would make every broadcast crawl)
    along_x = corners[..., 0, None] + _FRACTIONS * vectors[..., 0, None]  # (N, 4, P)
    along_y = corners[..., 1, None] + _FRACTIONS * vectors[..., 1, None]
    offsets = half_width[:, None, None] * _UNIT_OFFSETS  # (N, 1, S) px along the outward normal
    map_x = (along_x[..., None] + (out_x[..., None] * offsets)[:, :, None, :]).astype(np.float32)
    map_y = (along_y[..., None] + (out_y[..., None] * offsets)[:, :, None, :]).astype(np.float32)
    # one row: OpenCV splits a remap of many rows over its threads, which costs more than these few thousand
    # samples (and waits for a second core, when other processes hold it)
    profiles = (
        cv2.remap(
            gray,
            map_x.reshape(1, -1),
            map_y.reshape(1, -1),
            cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_REPLICATE,
        )
        .reshape(-1, _OFFSETS)
        .astype(np.float64)
    )  # (M, S), M = N·4·P profiles in marker, edge, point order
    first_end = (profiles[:, 0] + profiles[:, 1]) * 0.5
    last_end = (profiles[:, -2] + profiles[:, -1]) * 0.5
    flip = first_end > last_end  # brighter inside (a plate, a foreign pattern): turned dark -> bright
    if flip.any():
        profiles = np.where(flip[:, None], profiles[:, ::-1], profiles)
    orientation = np.where(flip, -1.0, 1.0)
    dark, bright = np.minimum(first_end, last_end), np.maximum(first_end, last_end)  # the ends' levels
    contrast = (bright - dark).reshape(markers, 4, _POINTS)  # per profile: the damage checks'
    ends_dark, ends_bright = dark, bright
    count_profiles = len(profiles)
    row_start = np.arange(count_profiles) * _OFFSETS
    flat = profiles.ravel()
    # the mid-level crossing (phase-biased), by linear interpolation between the samples either side
    level = (dark + bright) * 0.5
    first = np.argmax(profiles >= level[:, None], axis=1)
    first = np.minimum(np.maximum(first, 1), _OFFSETS - 1)
    before, after = flat[row_start + first - 1], flat[row_start + first]
    fraction = np.minimum(np.maximum((level - before) / np.maximum(after - before, 1e-9), 0.0), 1.0)
    crossing_unit = _UNIT_OFFSETS[first - 1] + fraction * _UNIT_STEP
    # with ``levels_at_crossing``, the levels the area is normalised with are also read at fixed distances
    # from that crossing (LEVEL_OFFSETS): the ends' alone depend on where in the profile the edge lies, i.e. on
    # the corners the pass started from (a start 0.3 px off moved a corner by up to 0.06 px; with the levels
    # read there too, by ~0.01 px)
    if levels_at_crossing:
        reading = (np.minimum(np.maximum(crossing_unit + _LEVEL_OFFSETS, -1.0), 1.0) + 1.0) / _UNIT_STEP
        low = np.minimum(reading.astype(np.intp), _OFFSETS - 2)  # (4, M)
        at = row_start + low
        levels = flat[at] + (reading - low) * (flat[at + 1] - flat[at])
        # the more extreme of those and the ends': a level read too near the edge (on its ramp) or over
        # something covering the quiet zone there is the less extreme one
        dark = np.minimum(dark, 0.5 * (levels[0] + levels[1]))
        bright = np.maximum(bright, 0.5 * (levels[2] + levels[3]))
    span = np.maximum(bright - dark, 1e-9)
    # the edge from the area of the normalised profile over ±AREA_WINDOW (at most: it stays inside the
    # profile) around that crossing, exactly for the profile's linear interpolation: phase-free; then again
    # around that estimate (AREA_STEPS)
    cumulative = (profiles @ _CUMULATIVE).ravel()
    for _ in range(AREA_STEPS):
        crossing_unit = _area_edge(flat, cumulative, row_start, crossing_unit, dark, span)
    # px along the outward normal, (N, 4, P); profiles without contrast are no edge
    crossing = (orientation * crossing_unit).reshape(markers, 4, _POINTS) * half_width[:, None, None]
    valid = contrast > 10.0  # grey levels
    points_x = along_x + crossing * out_x[..., None]  # (N, 4, P)
    points_y = along_y + crossing * out_y[..., None]
    # total-least-squares line per edge through its valid points: weighted centre and scatter, the 2x2
    # scatter's smaller eigenvalue and its eigenvector (the line's normal) in closed form
    if valid.all():  # the usual case, without the weights (the same numbers)
        count = np.full((markers, 4), float(_POINTS))
        safe_count = count
        centre_x, centre_y = points_x.sum(axis=2) / _POINTS, points_y.sum(axis=2) / _POINTS
        dx, dy = points_x - centre_x[..., None], points_y - centre_y[..., None]
    else:
        weights = valid.astype(np.float64)
        count = weights.sum(axis=2)  # (N, 4)
        safe_count = np.maximum(count, 1.0)
        centre_x = (points_x * weights).sum(axis=2) / safe_count
        centre_y = (points_y * weights).sum(axis=2) / safe_count
        dx = (points_x - centre_x[..., None]) * weights
        dy = (points_y - centre_y[..., None]) * weights
    sxx, syy, sxy = (dx * dx).sum(axis=2), (dy * dy).sum(axis=2), (dx * dy).sum(axis=2)
    smallest = 0.5 * (sxx + syy) - np.sqrt((0.5 * (sxx - syy)) ** 2 + sxy * sxy)
    angle = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)  # the line's direction (larger eigenvalue)
    normal_x, normal_y = -np.sin(angle), np.cos(angle)
    offset = normal_x * centre_x + normal_y * centre_y  # line: normal . x = offset
    # corner k is where edge k-1 (ending at it) meets edge k (starting at it): Cramer's rule
    previous_x, previous_y, previous_offset = (
        normal_x[:, _PREVIOUS],
        normal_y[:, _PREVIOUS],
        offset[:, _PREVIOUS],
    )
    determinant = previous_x * normal_y - previous_y * normal_x
    usable = (count >= 3) & (count[:, _PREVIOUS] >= 3) & (np.abs(determinant) > 1e-6)
    safe = np.where(usable, determinant, 1.0)
    intersection = np.stack(
        [
            (previous_offset * normal_y - previous_y * offset) / safe,
            (previous_x * offset - previous_offset * normal_x) / safe,
        ],
        axis=-1,
    )
    # a wild fit (an edge hidden or spoilt) keeps the detector's corner
    moved = intersection - corners
    usable &= (moved * moved).sum(axis=-1) < 4.0  # within 2 px
    # damage: scatter of each edge's crossings about its line, contrast dips along the edges, corners left to
    # the detector
    line_rms = np.sqrt(np.maximum(smallest, 0.0) / safe_count)
    marker_contrast = _row_median(contrast.reshape(markers, -1))
    low = contrast < DAMAGE_CONTRAST * marker_contrast[:, None, None]
    # the cell across edge k: the mean distance of the two far corners from its line, over the cells a side
    far = np.abs(
        (corners[:, _OPPOSITE, 0] - corners[..., 0]) * out_x
        + (corners[:, _OPPOSITE, 1] - corners[..., 1]) * out_y
    )
    far += np.abs(
        (corners[:, _LAST, 0] - corners[..., 0]) * out_x + (corners[:, _LAST, 1] - corners[..., 1]) * out_y
    )
    resolved = 0.5 * far / cells >= 2.0 * half_width[:, None]  # (N, 4)
    dips = (low.sum(axis=2) * resolved).max(axis=1) >= DAMAGE_DIPS
    damaged = ~usable.all(axis=1) | (line_rms.max(axis=1) > DAMAGE_LINE_RMS) | dips
    edge_widths = (
        _edge_widths(profiles, ends_dark, ends_bright, valid, half_width * _UNIT_STEP) if widths else None
    )
    weakest = contrast.reshape(markers, -1).min(axis=1) / np.maximum(marker_contrast, 1e-9)
    return np.where(usable[..., None], intersection, corners), damaged, edge_widths, weakest


def _area_edge(
    flat: np.ndarray,
    cumulative: np.ndarray,
    row_start: np.ndarray,
    centre_unit: np.ndarray,
    dark: np.ndarray,
    span: np.ndarray,
) -> np.ndarray:
    """The edge position (units of h, (M,)) of each profile from its area over the window [c − w, c + w]
    around ``centre_unit`` c, w = min(AREA_WINDOW, 1 − |c|): with the profile normalised to
    q = (p − dark) / span, a step at u blurred by a symmetric kernel k gives

        A(c) = ∫ q dx over [c − w, c + w] = w + (c − u) + ∫ over [c − w − u, c + w − u] of (k * step − step),

    and u ≈ c + w − A. The last integral, the kernel's tails cut by the window (k * step − step is odd), is zero
    only when c = u: it leaves a fraction ≈ 2·Q(w/σ) of the offset c − u in the estimate (Q the Gaussian
    tail, σ the blur), 10 % at w = 1.6σ, which is why the estimate is taken again around the last one
    (``AREA_STEPS``). ``flat``: the profiles (M, S) raveled; ``cumulative``: their running integrals
    (``_CUMULATIVE``) raveled; ``row_start``: each profile's first index in them; ``dark``, ``span``: grey
    levels (M,). Profiles whose window is two samples or less (c outside the profile or at its end: no edge
    in it) keep ``centre_unit``."""
    window = np.minimum(1.0 - np.abs(centre_unit), AREA_WINDOW)
    centre, half = (centre_unit + 1.0) / _UNIT_STEP, window / _UNIT_STEP  # in samples
    # the integral from the first sample to either end of the window (both at once, (2, M), grey levels)
    ends = np.minimum(np.maximum(np.stack([centre - half, centre + half]), 0.0), _OFFSETS - 1.0)
    low = np.minimum(ends.astype(np.intp), _OFFSETS - 2)
    t = ends - low
    at = row_start + low
    value = flat[at]
    integrals = cumulative[at] + t * (value + 0.5 * t * (flat[at + 1] - value))
    area = (integrals[1] - integrals[0] - 2.0 * half * dark) / span * _UNIT_STEP
    return np.where(window > 2.0 * _UNIT_STEP, centre_unit + window - area, centre_unit)


def _edge_widths(
    profiles: np.ndarray, dark: np.ndarray, bright: np.ndarray, valid: np.ndarray, spacing: np.ndarray
) -> np.ndarray:
    """Each marker's second widest edge (px): per edge, the mean over its valid profiles (dark to bright,
    ``spacing`` px a sample for each marker) of the distance between the 25 % and 75 % crossings, with the
    levels the marker's median dark and bright ends (a profile's own ends may lie on the ramp)."""
    # profiles (N·4·P, S) in marker, edge, point order; dark, bright (N·4·P,); valid (N, 4, P)
    markers, _, points = valid.shape
    dark_level = _row_median(dark.reshape(markers, -1))
    span = np.maximum(_row_median(bright.reshape(markers, -1)) - dark_level, 1e-9)
    # each profile's 25 % and 75 % levels (of its marker's median ends), grey levels, (2, M)
    levels = np.repeat(dark_level + _WIDTH_LEVELS * span, 4 * points, axis=1)
    first = np.argmax(profiles >= levels[..., None], axis=2)  # the first sample at or above, (2, M)
    first = np.minimum(np.maximum(first, 1), _OFFSETS - 1)
    at = np.arange(len(profiles)) * _OFFSETS + first
    flat = profiles.ravel()
    before, after = flat[at - 1], flat[at]
    rise = np.maximum(after - before, 1e-9 * np.repeat(span, 4 * points))
    crossing = first - 1 + np.minimum(np.maximum((levels - before) / rise, 0.0), 1.0)  # in samples
    widths = (crossing[1] - crossing[0]).reshape(markers, 4, points) * spacing[:, None, None]
    # per edge, the mean of its valid profiles' widths
    count = valid.sum(axis=2)
    per_edge = np.where(valid, widths, 0.0).sum(axis=2) / np.maximum(count, 1)
    return np.sort(per_edge, axis=1)[:, -2]
