"""The demo's program (ROS-free): the paper's motions one after another, as one reference trajectory.

Each motion is a segment on the sim clock: the move from neutral to the target (a quintic of ``duration``,
or a step: the reference jumps there at once), held for ``settle``, then back to neutral (a quintic, not
scored) and a rest. The whole program goes to the controller as a single JointTrajectory, stamped with its
start in sim time, before the rig's clock runs: the run is then fixed by the configuration alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wrist_control.trajectories import MOTIONS, Trajectory

PROFILES = ("trajectory", "step")
SAMPLE_RATE = 50.0  # Hz, points of the reference (the controller interpolates between them)


@dataclass(frozen=True)
class Segment:
    motion: str
    profile: str  # "trajectory" or "step"
    target: tuple[float, float]  # rad (wrist_flexion, wrist_deviation)
    start: float  # s (sim): the move begins (a step: the reference jumps)
    move_end: float  # s: the reference reaches the target
    end: float  # s: end of the scored window (the hold at the target)
    rest_end: float  # s: back at neutral and rested; the next segment starts here


@dataclass(frozen=True)
class Program:
    segments: list[Segment]
    times: np.ndarray  # s from the program's start, (N,)
    positions: np.ndarray  # rad, (N, 2)
    velocities: np.ndarray  # rad/s
    accelerations: np.ndarray  # rad/s²
    start: float  # s (sim): time of the first point

    @property
    def end(self) -> float:
        return self.start + float(self.times[-1])


def _quintic(start: np.ndarray, target: np.ndarray, duration: float, offset: float):
    count = max(2, round(duration * SAMPLE_RATE) + 1)
    times = np.linspace(0.0, duration, count)
    p, v, a = Trajectory(np.array([start, target]), np.array([duration])).sample(times)
    return times + offset, p, v, a


def _hold(position: np.ndarray, start: float, duration: float, include_start: bool):
    count = max(1, round(duration * SAMPLE_RATE))
    times = start + np.arange(0 if include_start else 1, count + 1) * (duration / count)
    zeros = np.zeros((len(times), 2))
    return times, np.tile(position, (len(times), 1)), zeros, zeros


def build_program(
    motions: list[tuple[str, str]],
    amplitude: float,
    duration: float,
    settle: float,
    rest: float,
    start: float,
    lead: float = 0.5,
) -> Program:
    """``motions``: (motion, profile) pairs in order; amplitude (rad); times in s; ``start`` in sim time.

    The program opens with ``lead`` s at neutral, so the first segment starts at start + lead.
    """
    for motion, profile in motions:
        if motion not in MOTIONS:
            raise ValueError(f"unknown motion {motion!r}; expected one of {sorted(MOTIONS)}")
        if profile not in PROFILES:
            raise ValueError(f"unknown profile {profile!r}; expected one of {list(PROFILES)}")
    if not (amplitude > 0.0 and duration > 0.0 and settle > 0.0 and rest >= 0.0 and lead > 0.0):
        raise ValueError("amplitude, duration, settle and lead must be > 0 and rest >= 0")
    neutral = np.zeros(2)
    pieces = [_hold(neutral, 0.0, lead, include_start=True)]
    segments = []
    t = lead
    for motion, profile in motions:
        target = amplitude * np.asarray(MOTIONS[motion], dtype=float)
        if profile == "step":
            # The reference jumps at t: a point at the target 1 µs after the last neutral one.
            jump = (np.array([t + 1e-6]), target[None, :], np.zeros((1, 2)), np.zeros((1, 2)))
            pieces.append(jump)
            move_end = t + 1e-6
            pieces.append(_hold(target, move_end, duration + settle - 1e-6, include_start=False))
        else:
            times, p, v, a = _quintic(neutral, target, duration, t)
            pieces.append((times[1:], p[1:], v[1:], a[1:]))
            move_end = t + duration
            pieces.append(_hold(target, move_end, settle, include_start=False))
        end = t + duration + settle
        times, p, v, a = _quintic(target, neutral, duration, end)
        pieces.append((times[1:], p[1:], v[1:], a[1:]))
        rest_end = end + duration + rest
        if rest > 0.0:
            pieces.append(_hold(neutral, end + duration, rest, include_start=False))
        segments.append(
            Segment(motion, profile, (float(target[0]), float(target[1])), start + t, start + move_end,
                    start + end, start + rest_end)
        )  # fmt: skip
        t = rest_end
    times = np.concatenate([piece[0] for piece in pieces])
    return Program(
        segments=segments,
        times=times,
        positions=np.concatenate([piece[1] for piece in pieces]),
        velocities=np.concatenate([piece[2] for piece in pieces]),
        accelerations=np.concatenate([piece[3] for piece in pieces]),
        start=start,
    )
