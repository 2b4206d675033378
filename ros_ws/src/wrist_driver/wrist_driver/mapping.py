"""Tendon ↔ motor mapping: target tendon length and tension → spool angle → microsteps, and back.

Each motor winds one tendon on a spool of radius r fixed to its shaft. Steps are counted from a zero where the
tendon, at the zero tension T₀, has the length l₀ between base and tip discs. A tendon is elastic with
compliance c (m/N, its free length over EA): under tension T it is c·(T − T₀) longer than at T₀, so to hold
the geometric length l at tension T the spool must have wound in

    Δs = (l₀ − l) + c (T − T₀)            (m of cable, positive = reeled in)
    θ  = Δs / r                            (spool and shaft angle, rad)
    n  = n₀ + σ · round(θ · N / 2π)        (microsteps; σ = ±1 the winding direction, N microsteps/rev)

The velocity feedforward of a streamed trajectory is the time derivative of the same formula, for the rates
l̇ (m/s) and Ṫ (N/s) of the commanded length and tension:

    θ̇  = (−l̇ + c Ṫ) / r                    (rad/s)
    ṅ  = σ · θ̇ · N / 2π                     (steps/s; SET_MOTION carries it in millisteps/s)

so a tendon getting longer pays cable out, and a rising tension reels its extra stretch in.

Travel is limited to θ_min ≤ θ ≤ θ_max; commands beyond it are refused, not clipped, so the controller learns
of them. Speed and acceleration limits (rad/s, rad/s²) become steps/s and steps/s² for the firmware.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from wrist_model.transmission import reeled_in_cable

TENDON_NAMES = tuple(f"tendon_{i}" for i in range(1, 6))
MOTOR_NAMES = tuple(f"motor_{i}" for i in range(1, 5))


@dataclass(frozen=True)
class MotorMapping:
    """Geometry and limits of the motor-to-tendon transmission (all SI; steps are microsteps)."""

    motor_tendons: tuple[int, ...] = (1, 2, 4, 5)
    spool_radius: float = 0.006
    microsteps_per_rev: int = 6400  # the firmware's (DeviceConfig): 200 full steps x 32 on the DM542s
    directions: tuple[int, ...] = (1, 1, 1, 1)
    zero_offset_steps: tuple[int, ...] = (0, 0, 0, 0)
    zero_lengths: tuple[float, ...] = (0.1, 0.1, 0.1, 0.1)
    zero_tension: float = 2.0
    tendon_compliance: float = 0.0
    travel_min: float = -3.0 * math.pi
    travel_max: float = 3.0 * math.pi
    max_speed: float = 3.0 * math.pi  # 1.5 rev/s = 9600 steps/s: within the firmware's MAX_STEP_RATE 10000
    max_acceleration: float = 40.0 * math.pi
    names: tuple[str, ...] = field(default=MOTOR_NAMES)

    def __post_init__(self) -> None:
        problems = self.problems()
        if problems:
            raise ValueError("invalid motor mapping: " + "; ".join(problems))

    def problems(self) -> list[str]:
        """Every inconsistency, each naming the field and what was expected."""
        n = len(self.motor_tendons)
        out = []
        if n == 0:
            out.append("motor_tendons is empty; expected one tendon number (1..5) per motor")
        if any(t not in range(1, 6) for t in self.motor_tendons):
            out.append(f"motor_tendons {list(self.motor_tendons)} must hold tendon numbers 1..5")
        if len(set(self.motor_tendons)) != n:
            out.append(f"motor_tendons {list(self.motor_tendons)} drives one tendon with two motors")
        for name, values in (
            ("directions", self.directions),
            ("zero_offset_steps", self.zero_offset_steps),
            ("zero_lengths", self.zero_lengths),
            ("names", self.names),
        ):
            if len(values) != n:
                out.append(f"{name} has {len(values)} entries, expected {n} (one per motor)")
        if any(d not in (-1, 1) for d in self.directions):
            out.append(f"directions {list(self.directions)} must each be +1 or -1")
        if not self.spool_radius > 0:
            out.append(f"spool_radius {self.spool_radius} m must be > 0")
        if self.microsteps_per_rev <= 0:
            out.append(f"microsteps_per_rev {self.microsteps_per_rev} must be > 0")
        if any(not length > 0 for length in self.zero_lengths):
            out.append(f"zero_lengths {list(self.zero_lengths)} m must all be > 0")
        if self.zero_tension < 0:
            out.append(f"zero_tension {self.zero_tension} N must be >= 0")
        if self.tendon_compliance < 0:
            out.append(f"tendon_compliance {self.tendon_compliance} m/N must be >= 0")
        if not self.travel_min < self.travel_max:
            out.append(f"travel_min {self.travel_min} rad must be below travel_max {self.travel_max} rad")
        if not self.max_speed > 0 or not self.max_acceleration > 0:
            out.append("max_speed (rad/s) and max_acceleration (rad/s²) must be > 0")
        return out

    @property
    def motor_count(self) -> int:
        return len(self.motor_tendons)

    @property
    def steps_per_radian(self) -> float:
        return self.microsteps_per_rev / (2.0 * math.pi)

    def spool_angles(self, lengths: np.ndarray, tensions: np.ndarray) -> np.ndarray:
        """θ = ((l₀ − l) + c (T − T₀)) / r for each motor's tendon (rad); inputs ordered by motor."""
        reeled_in = reeled_in_cable(
            self.zero_lengths, lengths, self.tendon_compliance, tensions, self.zero_tension
        )
        return reeled_in / self.spool_radius

    def spool_rates(self, length_rates: np.ndarray, tension_rates: np.ndarray) -> np.ndarray:
        """θ̇ = (−l̇ + c Ṫ) / r (rad/s) from length rates (m/s) and tension rates (N/s); ordered by motor."""
        return (
            -np.asarray(length_rates, dtype=np.float64)
            + self.tendon_compliance * np.asarray(tension_rates, dtype=np.float64)
        ) / self.spool_radius

    def step_rates_for_angle_rates(self, rates: np.ndarray) -> np.ndarray:
        """ṅ = σ θ̇ N / 2π in millisteps/s, rounded to the nearest integer: SET_MOTION's velocity unit."""
        return np.asarray(self.directions, dtype=np.int64) * np.rint(
            np.asarray(rates, dtype=np.float64) * self.steps_per_radian * 1000.0
        ).astype(np.int64)

    def steps_for_angles(self, angles: np.ndarray) -> np.ndarray:
        """n = n₀ + σ round(θ N / 2π) (microsteps)."""
        return np.asarray(self.zero_offset_steps, dtype=np.int64) + np.asarray(
            self.directions, dtype=np.int64
        ) * np.rint(np.asarray(angles) * self.steps_per_radian).astype(np.int64)

    def millisteps_for_angles(self, angles: np.ndarray) -> np.ndarray:
        """n = 1000 n₀ + σ round(1000 θ N / 2π): the targets to 1/1000 microstep (SET_MOTION_FINE's unit)."""
        return 1000 * np.asarray(self.zero_offset_steps, dtype=np.int64) + np.asarray(
            self.directions, dtype=np.int64
        ) * np.rint(np.asarray(angles) * self.steps_per_radian * 1000.0).astype(np.int64)

    def angles_for_steps(self, steps: np.ndarray) -> np.ndarray:
        """Inverse of steps_for_angles: spool angle θ (rad) of each motor from its step count."""
        relative = np.asarray(steps, dtype=np.int64) - np.asarray(self.zero_offset_steps, dtype=np.int64)
        return np.asarray(self.directions) * relative / self.steps_per_radian

    def reeled_in(self, steps: np.ndarray) -> np.ndarray:
        """Δs = r θ: the cable (m) each spool has reeled in from the zero, for its step count."""
        return self.angles_for_steps(steps) * self.spool_radius

    def reeling_rates(self, step_rates: np.ndarray) -> np.ndarray:
        """d(Δs)/dt = r σ ṅ 2π / N (m/s) for step rates ṅ (steps/s)."""
        return (
            np.asarray(self.directions) * np.asarray(step_rates, dtype=np.float64) / self.steps_per_radian
        ) * self.spool_radius

    def shaft_angles(self, steps: np.ndarray) -> np.ndarray:
        """Motor shaft angle (rad) as the shaft turns: step count × 2π / N, no direction or offset applied."""
        return np.asarray(steps, dtype=np.float64) / self.steps_per_radian

    def tendon_lengths(self, steps: np.ndarray, tensions: np.ndarray) -> np.ndarray:
        """Inverse mapping: the tendon lengths (m) that these step counts hold at these tensions."""
        reeled_in = self.angles_for_steps(steps) * self.spool_radius
        return (
            np.asarray(self.zero_lengths)
            - reeled_in
            + self.tendon_compliance * (np.asarray(tensions) - self.zero_tension)
        )

    def travel_violations(self, angles: np.ndarray) -> list[str]:
        """A reason for each motor whose spool angle is outside [travel_min, travel_max]."""
        return [
            f"{name} spool angle {angle:.4f} rad outside travel "
            f"[{self.travel_min:.4f}, {self.travel_max:.4f}] rad"
            for name, angle in zip(self.names, angles, strict=True)
            if not self.travel_min <= angle <= self.travel_max
        ]

    def speed_limit_steps(self) -> int:
        """max_speed as a step rate (steps/s, at least 1)."""
        return max(1, round(self.max_speed * self.steps_per_radian))

    def acceleration_limit_steps(self) -> int:
        """max_acceleration as steps/s² (at least 1)."""
        return max(1, round(self.max_acceleration * self.steps_per_radian))


class StepHysteresis:
    """Whole-microstep targets with hysteresis: n = n₀ + σ m, where m, the step count the spool angle θ asks
    (θ N / 2π, relative to the zero), moves to round(θ N / 2π) only once θ N / 2π is more than ½ + h steps
    from it; within that band the previous target stands.

    Plain rounding (h = 0) sends a spool one microstep back and forth whenever the commanded angle sits near
    a half step and the feedback's noise moves it across: each of those steps is a jump the elastic tendons
    hand to the wrist, which rings at its tendon-spring mode. A band of h steps costs at most h steps more of
    static error (which an integral removes) and stops the chatter. The first target of a stream (after
    :meth:`reset`) is plain rounding."""

    def __init__(self, mapping: MotorMapping, hysteresis: float) -> None:
        if not 0.0 <= hysteresis < 1.0:
            raise ValueError(f"step hysteresis must be in [0, 1) microsteps, got {hysteresis}")
        self.mapping = mapping
        self.hysteresis = float(hysteresis)
        self._counts: np.ndarray | None = None  # m of the last targets, relative to the zero, before σ

    def reset(self) -> None:
        """The next target starts a new stream (the spools were held, re-zeroed or re-connected)."""
        self._counts = None

    def targets(self, angles: np.ndarray) -> tuple[int, ...]:
        """Step targets (microsteps) for spool angles θ (rad, per motor)."""
        wanted = np.asarray(angles, dtype=np.float64) * self.mapping.steps_per_radian
        nearest = np.rint(wanted).astype(np.int64)
        if self._counts is None:
            counts = nearest
        else:
            moved = np.abs(wanted - self._counts) > 0.5 + self.hysteresis
            counts = np.where(moved, nearest, self._counts)
        self._counts = counts
        steps = (
            np.asarray(self.mapping.zero_offset_steps, dtype=np.int64)
            + np.asarray(self.mapping.directions, dtype=np.int64) * counts
        )
        return tuple(int(s) for s in steps)

    def fine_targets(self, angles: np.ndarray, velocities_msps) -> tuple[int, ...]:
        """Targets in millisteps (SET_MOTION_FINE) for spool angles θ (rad) moving at these step velocities:
        a moving spool's target is its commanded angle to 1/1000 step, so the firmware's ramp and the motor's
        steps follow the trajectory itself rather than a rounding of it that jumps at every command; a spool
        at rest gets its whole-step target with hysteresis (:meth:`targets`, whose band follows the moves)."""
        whole = np.asarray(self.targets(angles), dtype=np.int64) * 1000
        fine = self.mapping.millisteps_for_angles(angles)
        moving = np.asarray(velocities_msps, dtype=np.int64) != 0
        return tuple(int(t) for t in np.where(moving, fine, whole))
