"""A reference for the controller received as a trajectory message, checked and sampled (ROS-free).

The controller node hands the fields of a trajectory_msgs/JointTrajectory here: joint names, point times
(s from the trajectory's start, its ``header.stamp``; a zero stamp means "now"), positions (rad), and optional
velocities and accelerations. Between points positions are interpolated by cubic Hermite segments (positions
and velocities, a velocity not given being zero) and accelerations linearly; after the last point the last is
held (with zero rates).

A trajectory is a move, as joint_trajectory_controller follows it: :meth:`SampledReference.starting_from`
prepends the state the desired motion is in when the trajectory arrives, so the first point is reached over its
``time_from_start`` along a cubic from that state (position and velocity continuous, its acceleration the
cubic's own), instead of the desired angle jumping to it:

- start stamp in the past or now, first point not yet due: the cubic starts now, from the current state;
- start stamp in the future: the current state is held (at rest) until the start, the cubic starts then
  (a first point at ``time_from_start`` 0 is then jumped to at the start), so time_from_start is always the
  move's duration from the stamp (ROS 2's joint_trajectory_controller starts this cubic on reception instead);
- first point already due (start + its ``time_from_start`` <= now): nothing is prepended; the desired angle
  jumps, and the reference governor (governor.py) turns that jump into the fastest feasible motion.

Before the first point of a reference without a prepended state, the first point is held.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import numpy as np

from .trajectories import JOINT_NAMES, LIMIT


class ReferenceError(ValueError):
    """A reference that cannot be followed; the message says which field and why."""


class SampledReference:
    def __init__(
        self,
        joint_names: Sequence[str],
        times: Sequence[float],
        positions: Sequence[Sequence[float]],
        velocities: Sequence[Sequence[float]] | None = None,
        accelerations: Sequence[Sequence[float]] | None = None,
        start_time: float = 0.0,
    ) -> None:
        names = list(joint_names)
        missing = [j for j in JOINT_NAMES if j not in names]
        if missing or len(set(names)) != len(names):
            raise ReferenceError(f"joint_names must hold {list(JOINT_NAMES)} once each, got {names}")
        order = [names.index(j) for j in JOINT_NAMES]
        self.times = np.asarray(times, dtype=float)
        if self.times.ndim != 1 or len(self.times) == 0:
            raise ReferenceError("points: need at least one trajectory point")
        if not np.all(np.isfinite(self.times)) or np.any(np.diff(self.times) <= 0.0) or self.times[0] < 0.0:
            raise ReferenceError(
                f"points[].time_from_start must be >= 0 and strictly increasing, got {self.times}"
            )
        self.positions = self._field(positions, "positions", len(names), order, required=True)
        if np.any(np.abs(self.positions) > LIMIT + 1e-9):
            raise ReferenceError(
                f"points[].positions beyond the wrist's ±{np.rad2deg(LIMIT):.0f}° range "
                f"(max |angle| {np.rad2deg(np.abs(self.positions).max()):.1f}°)"
            )
        self.velocities = self._field(velocities, "velocities", len(names), order)
        self.accelerations = self._field(accelerations, "accelerations", len(names), order)
        self.start_time = float(start_time)
        self.end_time = self.start_time + float(self.times[-1])
        self.before = self.positions[0].copy()  # held before the first point
        # Per segment: its acceleration is the cubic's own (a prepended state) rather than the points' given
        # accelerations interpolated linearly.
        self.cubic_acceleration = np.zeros(len(self.times) - 1, dtype=bool)

    def _field(self, rows, field: str, width: int, order: list[int], required: bool = False) -> np.ndarray:
        count = len(self.times)
        rows = [] if rows is None else [list(r) for r in rows]
        if not required and all(len(r) == 0 for r in rows):
            return np.zeros((count, 2))
        if len(rows) != count or any(len(r) != width for r in rows):
            raise ReferenceError(
                f"points[].{field}: every point needs {width} values (one per joint name)"
                + ("" if required else " or none")
            )
        values = np.asarray(rows, dtype=float)[:, order]
        if not np.all(np.isfinite(values)):
            raise ReferenceError(f"points[].{field}: values must be finite (NaN or inf found)")
        return values

    def starting_from(self, position: np.ndarray, velocity: np.ndarray, now: float) -> SampledReference:
        """This reference as received at ``now`` (s, the clock of ``start_time``) while the desired motion is at
        ``position`` (rad) moving at ``velocity`` (rad/s), both in JOINT_NAMES order: a new reference whose first
        point is reached from that state over its time_from_start (see the module's docstring). With a start in
        the future the state is held at rest until then, so ``velocity`` is not used: pass where the motion can
        stop. A position beyond the wrist's range is taken at its edge. This reference is left as it is."""
        position = np.asarray(position, dtype=float)
        velocity = np.asarray(velocity, dtype=float)
        if position.shape != (2,) or velocity.shape != (2,):
            raise ValueError(
                f"starting_from: position and velocity need one value per joint {list(JOINT_NAMES)}, "
                f"got shapes {position.shape} and {velocity.shape}"
            )
        if not (np.all(np.isfinite(position)) and np.all(np.isfinite(velocity)) and np.isfinite(now)):
            raise ValueError("starting_from: position, velocity and now must be finite")
        if self.start_time + self.times[0] <= now:
            return self  # the first point is due: nothing to move there over
        waits = self.start_time > now
        position = np.clip(position, -LIMIT, LIMIT)
        velocity = np.zeros(2) if waits else velocity
        anchor = max(0.0, now - self.start_time)  # local time the state is prepended at
        result = copy.copy(self)
        result.before = position.copy()
        if anchor < self.times[0]:  # not so only for a future start with a first point at 0: jumped to then
            result.times = np.concatenate([[anchor], self.times])
            result.positions = np.vstack([position, self.positions])
            result.velocities = np.vstack([velocity, self.velocities])
            result.accelerations = np.vstack([np.zeros(2), self.accelerations])
            result.cubic_acceleration = np.concatenate([[True], self.cubic_acceleration])
            result.accelerations[0] = result._segment(0, 0.0)[2]
        return result

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired angles (rad), rates (rad/s), accelerations (rad/s²) at absolute time t (s)."""
        local = t - self.start_time
        if local < self.times[0]:
            return self.before.copy(), np.zeros(2), np.zeros(2)
        if local >= self.times[-1]:
            return self.positions[-1].copy(), np.zeros(2), np.zeros(2)
        i = int(np.searchsorted(self.times, local, side="right") - 1)
        return self._segment(i, (local - self.times[i]) / (self.times[i + 1] - self.times[i]))

    def _segment(self, i: int, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Segment i (from point i to i + 1) at the fraction s of its duration."""
        h = self.times[i + 1] - self.times[i]
        p0, p1 = self.positions[i], self.positions[i + 1]
        v0, v1 = self.velocities[i], self.velocities[i + 1]
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
        position = h00 * p0 + h10 * h * v0 + h01 * p1 + h11 * h * v1
        d00, d10, d01, d11 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
        velocity = (d00 * p0 + d01 * p1) / h + d10 * v0 + d11 * v1
        if self.cubic_acceleration[i]:
            acceleration = ((12 * s - 6) * (p0 - p1) / h + (6 * s - 4) * v0 + (6 * s - 2) * v1) / h
        else:
            acceleration = (1 - s) * self.accelerations[i] + s * self.accelerations[i + 1]
        return position, velocity, acceleration
