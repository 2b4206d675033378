"""The tracker's static error at the closed loop's hold poses, noise-free, against the renderer's marker sampling.

    python bench/bench_tracker_static.py

In the closed loop the wrist settles where the tracker reads zero error, so the steady-state error there is
the tracker's systematic error. Eight poses of pure flexion or deviation at 30-50° of bend (a constant-curvature
arc of 79 mm, the GVS rod's under tension), rendered without noise, each tracked over four frames (acquisition,
then tracked from the frame before); the error is the last frame's, per joint (°). Per marker sampling of the
renderer (``renderer.MARKER_SAMPLES_PER_PIXEL``, samples a side per output pixel): the worst and RMS error over
the poses, and the median time to render a frame (ms, this machine, whatever else runs).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
for package in ("aruco_tracker", "wrist_model"):
    sys.path.insert(0, str(REPO / "ros_ws" / "src" / package))

import aruco_tracker.renderer as renderer  # noqa: E402
from aruco_tracker.kinematics import disc_poses, tip_pose  # noqa: E402
from aruco_tracker.layout import default_layout_path, load_layout  # noqa: E402
from aruco_tracker.tracker import WristTracker  # noqa: E402
from wrist_model.description import WristDescription  # noqa: E402

ARC_LENGTH = 0.079  # m
POSES_DEG = [(50, 0), (-50, 0), (0, 50), (0, -50), (45, 0), (0, 45), (40, 0), (30, 0)]  # (flexion, deviation)


def measure(layout, samples: int) -> tuple[float, float, float]:
    """(worst |error| °, RMS error °, median render ms) at ``samples`` marker samples a side per pixel."""
    renderer.MARKER_SAMPLES_PER_PIXEL = samples
    clean = renderer.MarkerRenderer(layout, options=renderer.RenderOptions(noise_sigma=0.0))
    stations = np.asarray(layout.wrist.disc_stations) * ARC_LENGTH / layout.wrist.length
    errors, times = [], []
    for flexion_deg, deviation_deg in POSES_DEG:
        flexion, deviation = np.radians(flexion_deg), np.radians(deviation_deg)
        pose = (
            tip_pose(flexion, deviation, ARC_LENGTH),
            disc_poses(flexion, deviation, stations, ARC_LENGTH),
        )
        start = time.perf_counter()
        image = clean.render_pose(*pose)
        times.append(time.perf_counter() - start)
        tracker = WristTracker(layout)
        for frame in range(4):
            result = tracker.process(image, frame / 30.0, clean.camera)
        errors.append(np.degrees([result.angles.flexion - flexion, result.angles.deviation - deviation]))
    errors = np.asarray(errors)
    return float(np.abs(errors).max()), float(np.sqrt(np.mean(errors**2))), 1000.0 * float(np.median(times))


def main() -> None:
    layout = load_layout(default_layout_path(), WristDescription.load(None))
    shipped = renderer.MARKER_SAMPLES_PER_PIXEL
    print("| marker samples a side per pixel | worst error (°) | RMS error (°) | render (ms/frame) |")
    print("|---|---|---|---|")
    for samples in (2, 4, 8):
        worst, rms, render_ms = measure(layout, samples)
        mark = " (shipped)" if samples == shipped else ""
        print(f"| {samples}{mark} | {worst:.4f} | {rms:.4f} | {render_ms:.1f} |")
    renderer.MARKER_SAMPLES_PER_PIXEL = shipped


if __name__ == "__main__":
    main()
