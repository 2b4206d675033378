"""Acceleration-limited step generation for one stepper channel, integer arithmetic exactly as the firmware.

The firmware (firmware/src/stepper.cpp) plans every millisecond. The speed wanted is the feedforward speed
v_ff plus the largest speed that can still stop at the target, clipped to the speed limit:

    v_want = clip(v_ff + sign(d) · min(v_max, ⌊sqrt(2 a |d|)⌋), −v_max, v_max)

for the remaining distance d (steps, v in steps/s, a in steps/s²), and the speed moves toward it by at most
a · 1 ms. Speeds are held in millisteps/s so that one planning tick changes them by exactly ``a`` units. A
phase accumulator turns speed into whole steps: here per millisecond in units of 1e-6 step; the firmware's
10 kHz timer interrupt adds the same speed each tick against a threshold 10 times larger, which gives the
same steps at every millisecond boundary, spread evenly. At the target, a speed the motor can shed within
one step relative to the target's ((v − v_ff)² ≤ 2a · 1 step) becomes the target's: v := v_ff (within v_max)
and the motor's phase := the target's, so it then moves in step with the target instead of hunting around
it (for a fixed target, v_ff = 0: it stops there). The square root is taken of a 32-bit quantity, as the AVR
does.

A moving target (SET_MOTION): before each plan the target advances by v_ff · 1 ms, through an accumulator of
its own in the same 1e-6 step units, so after k ticks it is exactly target₀ + ⌊k · v_ff / 10⁶⌋ (toward zero
for negative v_ff). It does so for MOTION_LEAD_MS ticks after the SET_MOTION; then v_ff becomes 0 and the
target stays where it got to, so a host that goes silent leaves the motor holding near its last command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

PLAN_HZ = 1000
"""Planning ticks per second (the firmware's 1 ms planning interval)."""
PHASE_PER_STEP = 1_000_000
"""Phase units per step: a speed of v millisteps/s advances the phase by v units per 1 ms tick."""
MOTION_LEAD_MS = 50
"""Planning ticks (ms) a SET_MOTION's target keeps advancing along its velocity: five 10 ms command periods."""
MAX_MOTION_TARGET = 1 << 30
"""Largest |target| (steps) SET_MOTION accepts: the advance can then never overflow the firmware's int32."""


@dataclass
class StepperChannel:
    """One motor: position and target in steps, speeds in millisteps/s, limits in steps/s and steps/s².

    ``feed_msps`` is the target's velocity (the feedforward), ``target_phase`` its sub-step accumulator
    (1e-6 step) and ``lead_ms`` the planning ticks it still advances for.
    """

    position: int = 0
    target: int = 0
    velocity_msps: int = 0
    phase: int = 0
    max_speed: int = 1000
    acceleration: int = 4000
    feed_msps: int = 0
    target_phase: int = 0
    lead_ms: int = 0

    @property
    def velocity(self) -> int:
        """Speed in whole steps/s, truncated toward zero (what STATUS reports)."""
        return int(self.velocity_msps / 1000)

    @property
    def moving(self) -> bool:
        """True while the motor turns, has not reached its target or its target moves (SET_POSITION: BUSY)."""
        return self.velocity_msps != 0 or self.target != self.position or self.feed_msps != 0

    def set_target(self, target: int) -> None:
        """SET_TARGETS: a fixed target (steps); any feedforward ends."""
        self.target = target
        self.feed_msps = 0
        self.target_phase = 0
        self.lead_ms = 0

    def set_motion(self, target: int, feed_msps: int, lead_ms: int = MOTION_LEAD_MS) -> None:
        """SET_MOTION: the target (steps) now, moving at ``feed_msps`` (millisteps/s) for ``lead_ms`` ticks."""
        if lead_ms < 1:
            raise ValueError(f"lead_ms must be >= 1 planning tick, got {lead_ms}")
        self.target = target
        self.feed_msps = feed_msps
        self.target_phase = 0
        self.lead_ms = lead_ms if feed_msps else 0

    def set_motion_fine(self, target_millisteps: int, feed_msps: int, lead_ms: int = MOTION_LEAD_MS) -> None:
        """SET_MOTION_FINE: a moving target given to 1/1000 step, t = 1000 n + f (0 ≤ f < 1000): the target is
        n steps with the sub-step phase f · 1000 (1e-6 step), so the target's ramp, and the steps of a motor
        locked to it, fall where the host's continuous trajectory puts them rather than at a rounding of it.
        With ``feed_msps`` 0 it is SET_TARGETS at the nearest step (halves up): a fixed target has no phase."""
        steps, fraction = divmod(target_millisteps, 1000)  # floor division, as the firmware makes it
        if not feed_msps:  # the nearest step, halves up
            self.set_motion(steps + 1 if fraction >= 500 else steps, 0, lead_ms)
            return
        self.set_motion(steps, feed_msps, lead_ms)
        self.target_phase = fraction * (PHASE_PER_STEP // 1000)

    def wanted_speed_msps(self) -> int:
        distance = self.target - self.position
        limit = self.max_speed * 1000
        if distance == 0:
            correction = 0
        else:
            reach = 2 * self.acceleration * abs(distance)
            # Below cruising reach, reach < v_max² ≤ 2.5e7: a 32-bit square root on the AVR.
            cruising = reach >= self.max_speed * self.max_speed
            magnitude = limit if cruising else math.isqrt(reach) * 1000
            correction = magnitude if distance > 0 else -magnitude
        return max(-limit, min(limit, self.feed_msps + correction))

    def advance_target(self) -> None:
        """One millisecond of the target's own motion (nothing without a feedforward)."""
        if not self.feed_msps:
            return
        self.target_phase += self.feed_msps
        while self.target_phase >= PHASE_PER_STEP:
            self.target_phase -= PHASE_PER_STEP
            self.target += 1
        while self.target_phase <= -PHASE_PER_STEP:
            self.target_phase += PHASE_PER_STEP
            self.target -= 1
        self.lead_ms -= 1
        if self.lead_ms == 0:  # the lead is used up: the target holds where it got to
            self.feed_msps = 0
            self.target_phase = 0

    def plan_tick(self) -> int:
        """Advance one millisecond; returns the signed number of steps taken."""
        self.advance_target()
        relative = self.velocity_msps - self.feed_msps
        if self.target == self.position and relative**2 <= 2 * self.acceleration * 1_000_000:
            # At the target with a relative speed the motor can shed within one step: from here it moves
            # with the target, phase and all (a fixed target: it stops there), never beyond v_max.
            limit = self.max_speed * 1000
            self.velocity_msps = max(-limit, min(limit, self.feed_msps))
            self.phase = self.target_phase
        else:
            change = self.wanted_speed_msps() - self.velocity_msps
            change = max(-self.acceleration, min(self.acceleration, change))
            self.velocity_msps += change
        self.phase += self.velocity_msps
        steps = 0
        while self.phase >= PHASE_PER_STEP:
            self.phase -= PHASE_PER_STEP
            steps += 1
        while self.phase <= -PHASE_PER_STEP:
            self.phase += PHASE_PER_STEP
            steps -= 1
        self.position += steps
        return steps

    def stop_here(self) -> None:
        """Immediate stop (motor drivers de-energised): the target becomes the current position."""
        self.set_target(self.position)
        self.velocity_msps = 0
        self.phase = 0
