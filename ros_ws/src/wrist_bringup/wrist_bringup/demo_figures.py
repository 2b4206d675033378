"""The demo's figures (PNG), the ones a reader of the paper looks for: per motion the angles and their errors
for both controllers (its Figs. 7–8, 10–11), the step responses, the tensions over time, and the workspace
(its Fig. 3, drawn by ``wrist-model workspace``). Degrees in the plots; the data are the demo's recordings.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

from wrist_bringup.demo_metrics import NS, Recording

JOINTS = ("wrist_flexion", "wrist_deviation")
STYLE = {
    "computed_torque": ("tab:blue", "dc (computed torque)"),
    "computed_torque_camera": ("tab:green", "dc, camera only (estimator off)"),
    "kinematic_pid": ("tab:orange", "kc (PID)"),
}


def _window(recording: Recording, start: float, end: float):
    ticks = [k for k in sorted(recording.state) if start * NS <= k <= end * NS and k in recording.truth]
    t = np.array(ticks, dtype=float) / NS
    desired = np.array([recording.state[k][1] for k in ticks]).reshape(-1, 2)
    true = np.array([recording.truth[k][0] for k in ticks]).reshape(-1, 2)
    tensions = [recording.tendons[k][0] if k in recording.tendons else () for k in ticks]
    return t, desired, true, tensions


def _segments(infos: list[dict], plant: str, profile: str) -> dict[tuple[str, str], dict]:
    return {
        (info["controller"], segment["motion"]): segment
        for info in infos
        if info["plant"] == plant
        for segment in info["segments"]
        if segment["profile"] == profile
    }


def write_figures(directory: Path, infos: list[dict], recordings: dict) -> list[str]:
    """Write the PNGs into ``directory``; return their names."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    motions = sorted({s["motion"] for info in infos for s in info["segments"]})
    for plant in sorted({info["plant"] for info in infos}):
        chosen = _segments(infos, plant, "trajectory")
        for motion in motions:
            runs = [(c, chosen[(c, motion)]) for c in STYLE if (c, motion) in chosen]
            if not runs:
                continue
            figure, axes = plt.subplots(2, 2, sharex=True, figsize=(11, 6))
            for controller, segment in runs:
                t, desired, true, _ = _window(
                    recordings[(controller, plant)], segment["start"], segment["end"]
                )
                colour, label = STYLE[controller]
                for k, joint in enumerate(JOINTS):
                    if controller == runs[0][0]:
                        axes[0][k].plot(t - segment["start"], np.rad2deg(desired[:, k]), "k--", lw=1,
                                        label="desired")  # fmt: skip
                    axes[0][k].plot(t - segment["start"], np.rad2deg(true[:, k]), color=colour, label=label)
                    axes[1][k].plot(
                        t - segment["start"], np.rad2deg(desired[:, k] - true[:, k]), color=colour
                    )
                    axes[0][k].set_ylabel(f"{joint} (°)")
                    axes[1][k].set_ylabel(f"{joint} error (°)")
            for k in range(2):
                axes[1][k].set_xlabel("time from the motion's start (s)")
            axes[0][0].legend(fontsize=8)
            figure.suptitle(
                f"{motion}, smooth trajectory, {plant} plant: true angles (ground truth) and errors"
            )
            figure.tight_layout()
            name = f"angles_{motion}_{plant}.png"
            figure.savefig(directory / name, dpi=90)
            plt.close(figure)
            written.append(name)
        steps = _segments(infos, plant, "step")
        if steps:
            figure, axes = plt.subplots(1, len(motions), figsize=(3.2 * len(motions), 3.4), squeeze=False)
            for column, motion in enumerate(motions):
                axis = axes[0][column]
                for controller in STYLE:
                    segment = steps.get((controller, motion))
                    if segment is None:
                        continue
                    t, _, true, _ = _window(recordings[(controller, plant)], segment["start"], segment["end"])
                    target = np.asarray(segment["target"])
                    along = true @ (target / np.linalg.norm(target))
                    colour, label = STYLE[controller]
                    axis.plot(t - segment["start"], np.rad2deg(along), color=colour, label=label)
                    amplitude = np.rad2deg(np.linalg.norm(target))
                    axis.axhspan(0.98 * amplitude, 1.02 * amplitude, color="0.9")
                axis.set_title(motion, fontsize=9)
                axis.set_xlabel("time from the step (s)")
            axes[0][0].set_ylabel("angle toward the target (°)")
            axes[0][0].legend(fontsize=7)
            figure.suptitle(f"step responses to 50°, {plant} plant (grey: the 2 % band)")
            figure.tight_layout()
            name = f"steps_{plant}.png"
            figure.savefig(directory / name, dpi=90)
            plt.close(figure)
            written.append(name)
        for controller in STYLE:
            runs = [(m, chosen[(controller, m)]) for m in motions if (controller, m) in chosen]
            if not runs:
                continue
            figure, axes = plt.subplots(
                1, len(runs), figsize=(3.2 * len(runs), 3.2), squeeze=False, sharey=True
            )
            for column, (motion, segment) in enumerate(runs):
                t, _, _, tensions = _window(recordings[(controller, plant)], segment["start"], segment["end"])
                rows = [(ti, T) for ti, T in zip(t, tensions, strict=True) if len(T)]
                if rows:
                    times = np.array([r[0] for r in rows]) - segment["start"]
                    axes[0][column].plot(times, np.array([r[1] for r in rows]))
                axes[0][column].set_title(motion, fontsize=9)
                axes[0][column].set_xlabel("time (s)")
            axes[0][0].set_ylabel("tendon tension (N), tendons 1-5")
            figure.suptitle(
                f"the plant's tendon tensions, {STYLE[controller][1]}, smooth trajectories, {plant}"
            )
            figure.tight_layout()
            name = f"tensions_{controller}_{plant}.png"
            figure.savefig(directory / name, dpi=90)
            plt.close(figure)
            written.append(name)
    workspace = directory / "workspace.png"
    done = subprocess.run(
        [sys.executable, "-m", "wrist_model.cli", "workspace", "--steps", "7", "--output", str(workspace)],
        capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    if done.returncode == 0 and workspace.exists():
        written.append(workspace.name)
    else:
        print(f"demo: the workspace figure failed: {done.stderr.strip()[-300:]}", file=sys.stderr)
    return written
