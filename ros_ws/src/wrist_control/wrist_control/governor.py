"""The reference governor (ROS-free): the desired motion the wrist can follow, from any reference.

A reference may ask for what the rig cannot do: a step (the angle jumps), a point velocity of 1e6 rad/s, 50°
in 10 ms. Fed to the computed-torque law as it is, the feedforward of a jump saturates the tendons and the
integral winds up: the wrist overshoots and rings, and settles later than it would along a feasible path.
The governor turns the reference into the fastest motion within per-joint bounds on rate and acceleration
that reaches it (the time-optimal approach of a double integrator, the same rule as the stepper planner of
wrist_driver.stepper), and passes a feasible reference through unchanged.

Per joint, with e = p + h v − p_r and ė = v − v_r (governed minus reference, the governed angle carried
over the control period h at its rate), each period:

    v_want = v_r − sign(e) · min(V, √(2 A |e|))          (the fastest approach that can still stop at p_r)
    v ← v + clip(v_want − v, −A h, A h),   v ← clip(v, −V, V),   p ← p + h (v_old + v) / 2
    a = (v − v_old) / h

with V (rad/s) and A (rad/s²) the parameters ``max_rate`` and ``max_acceleration``. A reference beyond the
wrist's range (±50°, ``trajectories.LIMIT``) is taken at the range's edge. When the state is within
one period's reach of the reference (|e| ≤ A h²/2 and |ė| ≤ A h) and the reference itself is within bounds,
the governor locks onto it and outputs it exactly, so a smooth trajectory is followed to the bit.
"""

from __future__ import annotations

import numpy as np

from .trajectories import LIMIT


class ReferenceGovernor:
    """Rate- and acceleration-bounded desired motion toward a reference; all angles in rad, times in s."""

    def __init__(self, max_rate: float, max_acceleration: float, angle_limit: float = LIMIT) -> None:
        if not (np.isfinite(max_rate) and max_rate > 0.0):
            raise ValueError(f"max_rate must be a finite rate > 0 rad/s, got {max_rate}")
        if not (np.isfinite(max_acceleration) and max_acceleration > 0.0):
            raise ValueError(
                f"max_acceleration must be a finite acceleration > 0 rad/s^2, got {max_acceleration}"
            )
        if not (np.isfinite(angle_limit) and angle_limit > 0.0):
            raise ValueError(f"angle_limit must be a finite angle > 0 rad, got {angle_limit}")
        self.angle_limit = float(angle_limit)
        self.max_rate = float(max_rate)
        self.max_acceleration = float(max_acceleration)
        self.state: tuple[np.ndarray, np.ndarray] | None = None  # governed (angles, rates)
        self.last_time: float | None = None
        self.limited = np.zeros(2, dtype=bool)  # per joint: the last output differed from the reference

    def reset(
        self, angles: np.ndarray | None = None, rates: np.ndarray | None = None, t: float | None = None
    ) -> None:
        """Start from the given state (e.g. the measured one), or from the next reference if None."""
        if angles is None:
            self.state, self.last_time = None, None
            return
        rates = np.zeros(2) if rates is None else np.asarray(rates, dtype=float)
        self.state = (np.asarray(angles, dtype=float).copy(), np.clip(rates, -self.max_rate, self.max_rate))
        self.last_time = t

    def stopping_point(self) -> np.ndarray:
        """Where the governed motion comes to rest decelerating at the bound: p + v |v| / (2 A)."""
        if self.state is None:
            raise RuntimeError("the governor has no state yet")
        p, v = self.state
        return p + v * np.abs(v) / (2.0 * self.max_acceleration)

    def feasible(self, rates: np.ndarray, accelerations: np.ndarray) -> np.ndarray:
        """Per joint: the reference's own rate and acceleration are within the bounds."""
        return (np.abs(rates) <= self.max_rate + 1e-12) & (
            np.abs(accelerations) <= self.max_acceleration + 1e-12
        )

    def step(self, t: float, reference: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The governed (angles, rates, accelerations) at time t for the reference's sample at t."""
        p_r, v_r, a_r = (np.asarray(x, dtype=float) for x in reference)
        # Between its points a reference may swing past the wrist's range (a point velocity of 1e6 rad/s);
        # there it is not followed: its target is the range's edge, at rest.
        beyond = np.abs(p_r) > self.angle_limit
        if np.any(beyond):
            p_r = np.clip(p_r, -self.angle_limit, self.angle_limit)
            v_r, a_r = np.where(beyond, 0.0, v_r), np.where(beyond, 0.0, a_r)
        if self.state is None:
            # Nothing to move from: start on the reference (its rate bounded).
            self.state = (p_r.copy(), np.clip(v_r, -self.max_rate, self.max_rate))
            self.last_time = t
        h = 0.0 if self.last_time is None else t - self.last_time
        self.last_time = t
        p, v = self.state
        if h <= 0.0:
            self.limited = ~(np.isclose(p, p_r, rtol=0, atol=1e-12) & self.feasible(v_r, a_r))
            return p.copy(), v.copy(), np.where(self.limited, 0.0, a_r)
        limit_a, limit_v = self.max_acceleration, self.max_rate
        # The error were the rate held over the period: zero on a followed reference, up to ½ a_r h².
        e, e_rate = p + h * v - p_r, v - v_r
        lock = (
            (np.abs(e) <= 0.5 * limit_a * h * h) & (np.abs(e_rate) <= limit_a * h) & self.feasible(v_r, a_r)
        )
        v_want = v_r - np.sign(e) * np.minimum(limit_v, np.sqrt(2.0 * limit_a * np.abs(e)))
        v_new = np.clip(v + np.clip(v_want - v, -limit_a * h, limit_a * h), -limit_v, limit_v)
        p_new = p + 0.5 * h * (v + v_new)
        a_new = (v_new - v) / h
        p_out = np.where(lock, p_r, p_new)
        v_out = np.where(lock, v_r, v_new)
        a_out = np.where(lock, a_r, a_new)
        self.state = (p_out.copy(), v_out.copy())
        self.limited = ~lock
        return p_out, v_out, a_out
