"""Benchmark of the ArUco tracker on rendered sequences with known ground truth.

For each configuration a 5 s, 30 fps sequence is rendered with the wrist sweeping both joints over ±50°
(flexion 50° sin(2π 0.25 t), deviation 50° sin(2π 0.2 t + 1)), tracked frame by frame, and compared with the
truth: RMS angle error of the raw per-frame measurement and of the Kalman output, RMS rate error of the Kalman
rate, the share of frames with angles, and the per-frame latency of the tracker (detection + pose + angles +
filter; rendering not counted). Sweeps: marker size, camera distance, resolution, noise, corner refinement,
the filter's acceleration density, and the single-40-mm-marker baseline.

Then the speed goal of issue 10 (item 5): per frame, ``WristTracker.process`` against
``cv2.aruco.ArucoDetector.detectMarkers`` alone with the tracker's own detector parameters, timed in pairs on
the same pre-rendered images at 640x480 and 1280x720 (``side_by_side``).

    python bench/bench_tracker.py [--frames N] [--quick] [--speed-only] [--pairs N] [--passes N]

Prints a table and writes the same numbers to results/bench/tracker.json (``--speed-only`` replaces only the
side-by-side part of it, keeping the accuracy rows of the last full run, with when and where each was made).
"""

from __future__ import annotations

import argparse
import copy
import datetime
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "ros_ws" / "src" / "aruco_tracker"
sys.path.insert(0, str(PACKAGE))

from aruco_tracker.detection import DetectorSettings  # noqa: E402
from aruco_tracker.layout import parse_layout  # noqa: E402
from aruco_tracker.renderer import MarkerRenderer, RenderOptions  # noqa: E402
from aruco_tracker.tracker import FilterSettings, WristTracker  # noqa: E402
from wrist_model.description import WristDescription  # noqa: E402

FPS = 30.0
#: image sizes of the side-by-side timing against detectMarkers alone
SIDE_BY_SIDE = ((640, 480), (1280, 720))
AMPLITUDE = np.radians(50.0)


def trajectory(times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """True angles (N, 2) and rates (N, 2) in rad and rad/s."""
    w_f, w_d = 2 * np.pi * 0.25, 2 * np.pi * 0.2
    angles = np.stack([AMPLITUDE * np.sin(w_f * times), AMPLITUDE * np.sin(w_d * times + 1.0)], axis=1)
    rates = np.stack(
        [
            AMPLITUDE * w_f * np.cos(w_f * times),
            AMPLITUDE * w_d * np.cos(w_d * times + 1.0),
        ],
        axis=1,
    )
    return angles, rates


def base_layout() -> dict:
    with open(PACKAGE / "config" / "marker_layout.yaml", encoding="utf-8") as stream:
        return yaml.safe_load(stream)


def scaled_markers(data: dict, scale: float) -> dict:
    """Every marker's size and position scaled (the bodies' shapes kept, so markers do not collide)."""
    data = copy.deepcopy(data)
    for body in data["bodies"].values():
        for marker in body["markers"]:
            marker["size"] *= scale
            marker["translation"] = [scale * value for value in marker["translation"]]
    return data


def camera_distance(data: dict, distance: float) -> dict:
    """Camera on the axis at ``distance`` (m) from the hand body's face."""
    data = copy.deepcopy(data)
    hand_face = WristDescription.load().length + data["bodies"]["hand"]["pose_in_disc"]["translation"][2]
    data["camera"]["pose_in_base"]["translation"][2] = hand_face + distance
    return data


def resolution(data: dict, width: int, height: int) -> dict:
    data = copy.deepcopy(data)
    scale = width / data["camera"]["width"]
    K = np.array(data["camera"]["K"], dtype=float).reshape(3, 3)
    K[:2, :] *= scale
    K[0, 2] = (width - 1) / 2.0
    K[1, 2] = (height - 1) / 2.0
    data["camera"].update(width=width, height=height, K=K.ravel().tolist())
    return data


def single_marker(data: dict, size: float = 0.04) -> dict:
    """The baseline: one flat marker per body (base on the platform beside the wrist, hand centred)."""
    data = copy.deepcopy(data)
    data["bodies"]["base"]["markers"] = [
        {"id": 0, "size": size, "translation": [0.07, 0.0, 0.0], "rpy": [0, 0, 0]}
    ]
    data["bodies"]["hand"]["markers"] = [
        {"id": 10, "size": size, "translation": [0.0, 0.0, 0.0], "rpy": [0, 0, 0]}
    ]
    return data


def run(
    name: str,
    data: dict,
    frames: int,
    options: RenderOptions | None = None,
    refinement: str = "edges",
    filtering: FilterSettings | None = None,
    seed: int = 0,
) -> dict:
    layout = parse_layout(data)
    renderer = MarkerRenderer(layout, options=options or RenderOptions())
    tracker = WristTracker(
        layout,
        DetectorSettings(dictionary=layout.dictionary, corner_refinement=refinement),
        filtering or FilterSettings(),
    )
    rng = np.random.default_rng(seed)
    times = np.arange(frames) / FPS
    truth, true_rates = trajectory(times)
    raw, filtered, rates, latencies, tracked = [], [], [], [], []
    for index, stamp in enumerate(times):
        image = renderer.render(truth[index, 0], truth[index, 1], rng=rng)
        started = time.perf_counter()
        result = tracker.process(image, float(stamp), renderer.camera)
        latencies.append(time.perf_counter() - started)
        if result.angles is None:
            continue
        tracked.append(index)
        raw.append([result.angles.flexion, result.angles.deviation])
        filtered.append(result.filtered)
        rates.append(result.rates)
    tracked = np.array(tracked, dtype=int)
    settle = tracked >= int(0.5 * FPS)  # the filter's first half second (rate starting at zero) is not scored

    def rms_deg(values, reference, mask=None):
        if len(values) == 0:
            return float("nan")
        error = np.asarray(values) - reference[tracked]
        if mask is not None:
            error = error[mask]
        return float(np.degrees(np.sqrt(np.mean(error**2))))

    latency_ms = np.array(latencies) * 1e3
    return {
        "name": name,
        "frames": frames,
        "tracked_fraction": len(tracked) / frames,
        "raw_rms_deg": rms_deg(raw, truth),
        "filtered_rms_deg": rms_deg(filtered, truth, settle),
        "rate_rms_deg_s": rms_deg(rates, true_rates, settle),
        "latency_mean_ms": float(latency_ms.mean()),
        "latency_p95_ms": float(np.percentile(latency_ms, 95)),
        "image": f"{layout.camera.width}x{layout.camera.height}",
    }


def latency_only(data: dict, frames: int = 300) -> dict:
    """Per-frame latency of the tracker alone: the default sequence pre-rendered, then tracked back to back."""
    layout = parse_layout(data)
    renderer = MarkerRenderer(layout)
    rng = np.random.default_rng(1)
    times = np.arange(frames) / FPS
    truth, _ = trajectory(times)
    images = [renderer.render(*truth[index], rng=rng) for index in range(frames)]
    tracker = WristTracker(layout)
    latencies, cpu_times = [], []
    for image, stamp in zip(images, times, strict=True):
        started, cpu_started = time.perf_counter(), time.process_time()
        tracker.process(image, float(stamp), renderer.camera)
        latencies.append(time.perf_counter() - started)
        cpu_times.append(time.process_time() - cpu_started)
    latency_ms = np.array(latencies) * 1e3
    # CPU time of the process (all its threads) per frame: the cost itself, less inflated than the wall-clock
    # latency when other processes compete for the two cores
    cpu_ms = np.array(cpu_times) * 1e3
    return {
        "frames": frames,
        "median_ms": float(np.median(latency_ms)),
        "mean_ms": float(latency_ms.mean()),
        "p95_ms": float(np.percentile(latency_ms, 95)),
        "cpu_mean_ms": float(cpu_ms.mean()),
    }


def run_metadata() -> dict:
    """When and on what the figures were made: UTC time, commit (and whether the tracker or this bench had
    uncommitted changes), OpenCV and numpy versions, the 1-minute load average at the start."""

    def git(*arguments: str) -> str:
        try:
            return subprocess.run(
                ["git", *arguments],
                cwd=ROOT,
                capture_output=True,
                text=True,
                check=True,
            ).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            return ""

    dirty = git(
        "status",
        "--porcelain",
        "--",
        "ros_ws/src/aruco_tracker",
        "bench/bench_tracker.py",
    )
    return {
        "utc": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M"),
        "commit": git("rev-parse", "--short", "HEAD") + (" + uncommitted changes" if dirty else ""),
        "opencv": cv2.__version__,
        "numpy": np.__version__,
        "load_average_start": os.getloadavg()[0],
    }


def _stats(values_ms: np.ndarray) -> dict:
    return {
        "median_ms": float(np.median(values_ms)),
        "mean_ms": float(values_ms.mean()),
        "p95_ms": float(np.percentile(values_ms, 95)),
    }


def side_by_side(width: int, height: int, frames: int = 300, passes: int = 3) -> dict:
    """``WristTracker.process`` against ``cv2.aruco.ArucoDetector.detectMarkers`` alone (the tracker's own
    detector parameters, full image) on the default sequence rendered at ``width`` x ``height`` beforehand.

    Per frame both are timed on the same image, one right after the other, their order alternating from frame
    to frame, so that a load that comes and goes slows both alike. The sequence is run ``passes`` times, each
    with a fresh tracker (it is deterministic: frame i is the same work in every pass). Reported: over all
    pairs, the medians, p95, the ratio of the medians and the distribution of the per-frame ratios; and, per
    frame, the minimum over the passes of each (what a frame costs when nothing else got in its way), with
    their ratio of medians: the figure least moved by other processes on the machine."""
    data = base_layout()
    if (width, height) != (data["camera"]["width"], data["camera"]["height"]):
        data = resolution(data, width, height)
    layout = parse_layout(data)
    renderer = MarkerRenderer(layout)
    rng = np.random.default_rng(1)
    times = np.arange(frames) / FPS
    truth, _ = trajectory(times)
    images = [renderer.render(*truth[index], rng=rng) for index in range(frames)]
    detect_ms, process_ms = np.zeros((passes, frames)), np.zeros((passes, frames))
    full = np.zeros(frames, dtype=bool)
    for run_index in range(passes):
        tracker = WristTracker(layout)
        # a detector of its own, built from the tracker's parameters and dictionary (nothing shared with it)
        detector = cv2.aruco.ArucoDetector(tracker.detector.dictionary, tracker.detector.parameters)
        detector.detectMarkers(images[0])  # first-call set-up (thread pool, buffers) not counted
        for index, (image, stamp) in enumerate(zip(images, times, strict=True)):
            for which in (0, 1) if index % 2 == 0 else (1, 0):
                started = time.perf_counter()
                if which == 0:
                    detector.detectMarkers(image)
                    detect_ms[run_index, index] = (time.perf_counter() - started) * 1e3
                else:
                    result = tracker.process(image, float(stamp), renderer.camera)
                    process_ms[run_index, index] = (time.perf_counter() - started) * 1e3
            full[index] = result.full_search
    ratios = process_ms / detect_ms
    best_detect, best_process = detect_ms.min(axis=0), process_ms.min(axis=0)
    summary = {
        "image": f"{width}x{height}",
        "frames": frames,
        "passes": passes,
        "detect_markers": _stats(detect_ms.ravel()),
        "process": _stats(process_ms.ravel()),
        "ratio_of_medians": float(np.median(process_ms) / np.median(detect_ms)),
        "per_frame_ratio": {f"p{q}": float(np.percentile(ratios, q)) for q in (5, 25, 50, 75, 95)},
        "per_frame_minimum": {
            "detect_markers_median_ms": float(np.median(best_detect)),
            "process_median_ms": float(np.median(best_process)),
            "ratio_of_medians": float(np.median(best_process) / np.median(best_detect)),
        },
        "full_search_frames": int(full.sum()),
    }
    for name, mask in (("full_search", full), ("tracked", ~full)):
        if mask.any():
            summary[f"process_{name}"] = {
                **_stats(process_ms[:, mask].ravel()),
                "ratio_of_medians": float(np.median(process_ms[:, mask]) / np.median(detect_ms[:, mask])),
            }
    return summary


def print_side_by_side(row: dict) -> None:
    detect, process, ratio = row["detect_markers"], row["process"], row["per_frame_ratio"]
    best = row["per_frame_minimum"]
    print(
        f"{row['image']:>9}: detectMarkers median {detect['median_ms']:.2f} ms (p95 {detect['p95_ms']:.2f}), "
        f"process median {process['median_ms']:.2f} ms (p95 {process['p95_ms']:.2f}): ratio of medians "
        f"{row['ratio_of_medians']:.2f}; per-frame ratio p5/p25/p50/p75/p95 {ratio['p5']:.2f}/{ratio['p25']:.2f}/"
        f"{ratio['p50']:.2f}/{ratio['p75']:.2f}/{ratio['p95']:.2f}",
        flush=True,
    )
    print(
        f"{'':>11}per-frame minimum over {row['passes']} passes: detectMarkers {best['detect_markers_median_ms']:.2f} "
        f"ms, process {best['process_median_ms']:.2f} ms, ratio {best['ratio_of_medians']:.2f}; "
        f"{row['full_search_frames']} of {row['frames']} frames searched in full"
    )
    for name in ("tracked", "full_search"):
        if f"process_{name}" in row:
            part = row[f"process_{name}"]
            print(
                f"{'':>11}{name} frames: process median {part['median_ms']:.2f} ms (p95 {part['p95_ms']:.2f}), "
                f"ratio {part['ratio_of_medians']:.2f}"
            )


def configurations(quick: bool):
    data = base_layout()
    hand_face = WristDescription.load().length + data["bodies"]["hand"]["pose_in_disc"]["translation"][2]
    distance = data["camera"]["pose_in_base"]["translation"][2] - hand_face
    yield f"default (640x480, {distance:.2f} m, noise 2)", data, {}
    for scale in (0.75, 1.25) if quick else (0.5, 0.75, 1.25):
        yield f"marker size x{scale}", scaled_markers(data, scale), {}
    for distance in (0.25, 0.40) if quick else (0.25, 0.35, 0.40, 0.50):
        yield f"distance {distance:.2f} m", camera_distance(data, distance), {}
    for width, height in ((320, 240), (1280, 720), (1280, 960)):
        yield f"resolution {width}x{height}", resolution(data, width, height), {}
    for noise in (0.0, 5.0) if quick else (0.0, 5.0, 10.0):
        yield (
            f"noise sigma {noise:g}",
            data,
            {"options": RenderOptions(noise_sigma=noise)},
        )
    yield "blur sigma 1.0 px", data, {"options": RenderOptions(blur_sigma=1.0)}
    for refinement in ("subpix", "none"):
        yield f"refinement {refinement}", data, {"refinement": refinement}
    for q in (0.5, 8.0):
        yield (
            f"filter q {q:g} rad2/s3",
            data,
            {"filtering": FilterSettings(acceleration_density=q)},
        )
    baseline = camera_distance(single_marker(data), 0.35)
    yield (
        "baseline: one 40 mm marker/body, 0.35 m, subpix",
        baseline,
        {"refinement": "subpix"},
    )
    yield "one 40 mm marker/body, 0.35 m, edges", baseline, {}


def accuracy_table(frames: int, quick: bool) -> tuple[list[dict], dict]:
    """The accuracy rows (printed as they come) and the tracker-alone latency on the default frames."""
    rows = []
    header = (
        f"{'configuration':<48} {'image':>9} {'tracked':>7} {'raw RMS':>8} {'filt RMS':>8} "
        f"{'rate RMS':>9} {'lat mean':>8} {'lat p95':>8}"
    )
    print(header)
    print(f"{'':<48} {'':>9} {'':>7} {'(deg)':>8} {'(deg)':>8} {'(deg/s)':>9} {'(ms)':>8} {'(ms)':>8}")
    for name, data, extra in configurations(quick):
        row = run(name, data, frames, **extra)
        rows.append(row)
        print(
            f"{name:<48} {row['image']:>9} {row['tracked_fraction']:>7.2f} {row['raw_rms_deg']:>8.3f} "
            f"{row['filtered_rms_deg']:>8.3f} {row['rate_rms_deg_s']:>9.3f} {row['latency_mean_ms']:>8.2f} "
            f"{row['latency_p95_ms']:>8.2f}",
            flush=True,
        )
    latency = latency_only(base_layout())
    print(
        f"\ntracker alone on {latency['frames']} pre-rendered default frames: median {latency['median_ms']:.2f} ms, "
        f"mean {latency['mean_ms']:.2f} ms, p95 {latency['p95_ms']:.2f} ms (CPU time {latency['cpu_mean_ms']:.2f} ms)"
    )
    return rows, latency


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=150, help="frames per sequence (30 fps)")
    parser.add_argument("--quick", action="store_true", help="fewer sweep points")
    parser.add_argument(
        "--speed-only",
        action="store_true",
        help="only the side-by-side timing against detectMarkers",
    )
    parser.add_argument("--pairs", type=int, default=300, help="frames of the side-by-side timing")
    parser.add_argument("--passes", type=int, default=3, help="runs of the side-by-side sequence")
    args = parser.parse_args()
    if args.frames < 30:
        parser.error("--frames must be >= 30 (the filter's first 0.5 s is not scored)")
    rows, latency, run_info = [], None, None
    if not args.speed_only:
        started = run_metadata()
        rows, latency = accuracy_table(args.frames, args.quick)
        run_info = {**started, "load_average_end": os.getloadavg()[0]}
    speed_started = run_metadata()
    print(
        "\nside by side, per frame on the same image: detectMarkers alone (tracker's parameters) and process"
    )
    speed = []
    for width, height in SIDE_BY_SIDE:
        speed.append(side_by_side(width, height, args.pairs, args.passes))
        print_side_by_side(speed[-1])
    speed_info = {**speed_started, "load_average_end": os.getloadavg()[0]}
    print(f"\nrun: {speed_info}")
    output = ROOT / "results" / "bench" / "tracker.json"
    output.parent.mkdir(parents=True, exist_ok=True)
    summary = {
        "benchmark": "aruco_tracker",
        "sequence": "5 s at 30 fps: flexion 50 deg sin(2 pi 0.25 t), deviation 50 deg sin(2 pi 0.2 t + 1)",
        "goal": "<= 0.1 deg RMS angle error at 640x480 with the default layout, <= 5 ms per frame",
        "speed_goal": "process <= 1.5x detectMarkers alone (ratio of medians), at 640x480 and 1280x720",
        "run": run_info,
        "rows": rows,
        "latency_prerendered_default": latency,
        "side_by_side": {"run": speed_info, "results": speed},
    }
    if (
        args.speed_only and output.exists()
    ):  # keep the accuracy rows of the last full run, with their run info
        previous = json.loads(output.read_text())
        summary.update({key: previous.get(key) for key in ("run", "rows", "latency_prerendered_default")})
    output.write_text(json.dumps(summary, indent=2) + "\n")
    print(f"\nwritten {output.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
