"""Reference trajectories of the wrist's two joints (wrist_flexion, wrist_deviation), in rad.

The paper moves the wrist from neutral to ±50° in each direction (its Fig. 6); here a motion is a sequence of
rest-to-rest segments, each a quintic (minimum-jerk) blend

    a(t) = a₀ + (a₁ − a₀)(10σ³ − 15σ⁴ + 6σ⁵),   σ = (t − t₀)/T ∈ [0, 1],

whose velocity and acceleration vanish at both ends, so a computed-torque law sees a smooth q̈_d.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wrist_model.description import JOINT_NAMES  # noqa: F401 - defined once there, used from here

LIMIT = np.deg2rad(50.0)

# Unit directions in (flexion, deviation) of the paper's four motions (DESIGN.md §2 signs).
MOTIONS = {
    "flexion": (1.0, 0.0),
    "extension": (-1.0, 0.0),
    "radial": (0.0, 1.0),
    "ulnar": (0.0, -1.0),
}


@dataclass(frozen=True)
class Segment:
    start_time: float  # s
    duration: float  # s
    start: np.ndarray  # rad, (2,)
    end: np.ndarray  # rad, (2,)


class Trajectory:
    """Piecewise quintic rest-to-rest motion through waypoints, holding the last one afterwards."""

    def __init__(self, waypoints: np.ndarray, durations: np.ndarray, start_time: float = 0.0) -> None:
        waypoints = np.asarray(waypoints, dtype=float)
        durations = np.asarray(durations, dtype=float).reshape(-1)
        if waypoints.ndim != 2 or waypoints.shape[1] != 2 or len(waypoints) < 2:
            raise ValueError(
                f"waypoints must be (N >= 2, 2): (flexion, deviation) in rad, got shape {waypoints.shape}"
            )
        if len(durations) != len(waypoints) - 1:
            raise ValueError(f"need {len(waypoints) - 1} segment durations for {len(waypoints)} waypoints")
        if not np.all(np.isfinite(waypoints)):
            raise ValueError("waypoints must be finite")
        if np.any(np.abs(waypoints) > LIMIT + 1e-9):
            raise ValueError(
                f"waypoints beyond the wrist's ±{np.rad2deg(LIMIT):.0f}° range: {np.rad2deg(waypoints)}"
            )
        if not np.all(np.isfinite(durations)) or np.any(durations <= 0.0):
            raise ValueError(f"segment durations must be > 0 s, got {durations}")
        self.waypoints = waypoints
        self.durations = durations
        self.start_time = float(start_time)
        self.end_time = self.start_time + float(durations.sum())
        self._segment_starts = self.start_time + np.concatenate([[0.0], np.cumsum(durations)[:-1]])

    @classmethod
    def motion(
        cls, name: str, amplitude: float = LIMIT, duration: float = 2.0, hold: float = 0.0
    ) -> Trajectory:
        """Neutral → amplitude along one of the paper's motions (or 'a+b' combinations), then hold."""
        direction = np.zeros(2)
        for part in name.split("+"):
            if part not in MOTIONS:
                raise ValueError(
                    f"unknown motion '{part}'; expected one of {sorted(MOTIONS)} or a '+' combination"
                )
            direction += MOTIONS[part]
        target = amplitude * direction
        waypoints = [np.zeros(2), target] + ([target] if hold > 0.0 else [])
        durations = [duration] + ([hold] if hold > 0.0 else [])
        return cls(np.array(waypoints), np.array(durations))

    def sample(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions (rad), velocities (rad/s), accelerations (rad/s²) at time(s) t; shape (..., 2)."""
        t = np.asarray(t, dtype=float)
        index = np.clip(
            np.searchsorted(self._segment_starts, t, side="right") - 1, 0, len(self.durations) - 1
        )
        start = self.waypoints[index]
        delta = self.waypoints[index + 1] - start
        duration = self.durations[index]
        sigma = np.clip((t - self._segment_starts[index]) / duration, 0.0, 1.0)
        s = sigma[..., None]
        blend = 10 * s**3 - 15 * s**4 + 6 * s**5
        rate = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration[..., None]
        curvature = (60 * s - 180 * s**2 + 120 * s**3) / duration[..., None] ** 2
        moving = ((sigma > 0.0) & (sigma < 1.0))[..., None]
        return (
            start + delta * blend,
            np.where(moving, delta * rate, 0.0),
            np.where(moving, delta * curvature, 0.0),
        )
