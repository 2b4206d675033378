"""Validation of tendon commands: a command becomes step targets and velocities, or a refusal with a reason.

Refusal categories (each counted separately in /diagnostics; the node adds ``inactive``, ``disconnected``,
``positions_unknown`` (after a device reboot, until re-zeroed) and ``second_source`` (another publisher
than the one commanding) for commands it cannot pass on): ``stale`` (header stamp too old, in the future,
or zero), ``size`` (names, tensions and lengths differ in length, or length_rates / tension_rates are
neither empty nor one per name), ``names`` (unknown or repeated tendon names, or a motor-driven tendon
missing), ``not_finite`` (NaN or infinity in any field), ``tension`` (negative: tendons only pull; or above
what the motors can hold, the envelope's max_tension), ``length`` (a tendon length, or the mean of the
driven ones, outside what the wrist's geometry allows: :class:`CommandEnvelope`), ``travel`` (a spool
would leave its travel range). Lengths and travel are checked at the command and where the device's
extrapolation along the velocity takes it within its lead.

The rates are the velocity feedforward (wrist_driver.mapping: θ̇ = (−l̇ + c Ṫ) / r); empty means zero, which
makes the command a fixed target exactly as before they existed. A feedforward faster than the motors'
``max_speed`` is limited to it (the device could not follow faster anyway; the position is unchanged): the
command is accepted, and the decision names the motors so that the node can count it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from wrist_driver.mapping import TENDON_NAMES, MotorMapping
from wrist_driver.stepper import MOTION_LEAD_MS

REFUSAL_CATEGORIES = (
    "inactive",
    "disconnected",
    "positions_unknown",
    "second_source",
    "stale",
    "size",
    "names",
    "not_finite",
    "tension",
    "length",
    "travel",
)


@dataclass(frozen=True)
class CommandEnvelope:
    """What the wrist and its motors allow a command (SI), from the wrist description (driver YAML).

    max_tension (N): what a motor can hold, its torque over the spool radius (0.35 N·m / 8 mm = 43.75 N).
    tendon_shortening, tendon_lengthening (m): how far each driven tendon may be below or above its zero
    length. backbone_shortening, backbone_lengthening (m): the same for the mean of the driven tendons'
    lengths, which on this wrist (four tendons at the corners of a square) is the length of its axis: bending
    shortens some tendons and lengthens the opposite ones by as much, only compression moves the mean. The
    defaults (infinite) check nothing.
    """

    max_tension: float = math.inf
    tendon_shortening: float = math.inf
    tendon_lengthening: float = math.inf
    backbone_shortening: float = math.inf
    backbone_lengthening: float = math.inf

    def __post_init__(self) -> None:
        problems = [
            f"{name} {value} must be > 0"
            for name, value in self.__dict__.items()
            if not (isinstance(value, (int, float)) and value > 0)
        ]
        if problems:
            raise ValueError("invalid command envelope: " + "; ".join(problems))

    def describe(self) -> str:
        """One line for /diagnostics (N, mm)."""
        return (
            f"tension 0..{self.max_tension:.2f} N; tendon length zero -{self.tendon_shortening * 1e3:.1f}/"
            f"+{self.tendon_lengthening * 1e3:.1f} mm; mean -{self.backbone_shortening * 1e3:.1f}/"
            f"+{self.backbone_lengthening * 1e3:.1f} mm"
        )

    def length_violations(
        self, names: Sequence[str], lengths: np.ndarray, zero_lengths: np.ndarray, where: str
    ) -> list[str]:
        """A reason per tendon (and for the mean) outside the envelope; lengths by motor (m)."""
        out = [
            f"{name} length {length:.4f} m {where} is outside [{zero - self.tendon_shortening:.4f}, "
            f"{zero + self.tendon_lengthening:.4f}] m (zero length {zero:.4f} m "
            f"-{self.tendon_shortening:.4f}/+{self.tendon_lengthening:.4f})"
            for name, length, zero in zip(names, lengths, zero_lengths, strict=True)
            if not zero - self.tendon_shortening <= length <= zero + self.tendon_lengthening
        ]
        mean, zero_mean = float(np.mean(lengths)), float(np.mean(zero_lengths))
        if not zero_mean - self.backbone_shortening <= mean <= zero_mean + self.backbone_lengthening:
            out.append(
                f"mean tendon length {mean:.4f} m {where} (the wrist's axis) is outside "
                f"[{zero_mean - self.backbone_shortening:.4f}, {zero_mean + self.backbone_lengthening:.4f}] m: "
                "no tensions within the motors' reach compress or stretch the wrist that far"
            )
        return out


@dataclass(frozen=True)
class CommandDecision:
    """The outcome for one command: per motor, step targets (steps) and their velocities (millisteps/s, for
    SET_MOTION), or a refusal (category and reason). ``limited`` names the motors whose velocity was limited
    to max_speed; ``angles`` are the spool angles the targets stand for (for the rate limit)."""

    targets: tuple[int, ...] | None
    category: str = ""
    reason: str = ""
    velocities: tuple[int, ...] = ()
    limited: tuple[str, ...] = ()
    angles: tuple[float, ...] = ()  # the targets' spool angles (rad), before rounding to steps

    @property
    def accepted(self) -> bool:
        return self.targets is not None


def refuse(category: str, reason: str) -> CommandDecision:
    return CommandDecision(None, category, reason)


def decide(
    names: Sequence[str],
    tensions: Sequence[float],
    lengths: Sequence[float],
    age: float | None,
    mapping: MotorMapping,
    max_age: float,
    length_rates: Sequence[float] = (),
    tension_rates: Sequence[float] = (),
    lead: float = MOTION_LEAD_MS / 1000,
    envelope: CommandEnvelope = CommandEnvelope(),
) -> CommandDecision:
    """Check a TendonCommand's fields; ``age`` is now − header.stamp in s (None for a zero stamp).

    Lengths in m, tensions in N, their rates in m/s and N/s (empty = zero); ``lead`` (s) is how far ahead
    the device extrapolates a target along its velocity (HELLO_REPLY's motion_lead_ms); ``envelope`` the
    tension and length limits.
    """
    if age is None:
        return refuse("stale", "header.stamp is zero; expected the time the command was computed")
    if age > max_age:
        return refuse("stale", f"command is {age:.3f} s old, older than command_timeout {max_age:.3f} s")
    if age < -max_age:
        return refuse("stale", f"command stamp is {-age:.3f} s in the future (clocks out of step?)")
    if not (len(names) == len(tensions) == len(lengths)):
        return refuse(
            "size",
            f"names, tensions and lengths must have equal sizes, got {len(names)}, {len(tensions)}, "
            f"{len(lengths)}",
        )
    for field_name, rates in (("length_rates", length_rates), ("tension_rates", tension_rates)):
        if len(rates) not in (0, len(names)):
            return refuse(
                "size",
                f"{field_name} has {len(rates)} entries; expected none (= zero) or one per name ({len(names)})",
            )
    unknown = [name for name in names if name not in TENDON_NAMES]
    if unknown:
        return refuse("names", f"unknown tendon names {unknown}; expected names among {list(TENDON_NAMES)}")
    if len(set(names)) != len(names):
        return refuse("names", f"tendon names repeat in {list(names)}")
    index = {name: i for i, name in enumerate(names)}
    driven = [f"tendon_{t}" for t in mapping.motor_tendons]
    missing = [name for name in driven if name not in index]
    if missing:
        return refuse("names", f"command lacks {missing}, which motors drive (motor_tendons)")
    order = [index[name] for name in driven]

    def by_motor(values: Sequence[float]) -> np.ndarray:
        if not len(values):
            return np.zeros(len(order))
        return np.array([values[i] for i in order], dtype=np.float64)

    fields = {
        "tension": by_motor(tensions),
        "length": by_motor(lengths),
        "length_rate": by_motor(length_rates),
        "tension_rate": by_motor(tension_rates),
    }
    bad = [
        f"{name} {field}={values[m]}"
        for m, name in enumerate(driven)
        for field, values in fields.items()
        if not math.isfinite(values[m])
    ]
    if bad:
        return refuse("not_finite", "non-finite values: " + ", ".join(bad))
    motor_tensions = fields["tension"]
    negative = [f"{name} {t} N" for name, t in zip(driven, motor_tensions, strict=True) if t < 0]
    if negative:
        return refuse("tension", "negative tension (tendons only pull): " + ", ".join(negative))
    # A relative tolerance: 0.35 / 0.008 is 43.74999999999999 in floating point, and 43.75 N is allowed.
    ceiling = envelope.max_tension * (1.0 + 1e-9)
    beyond = [f"{name} {t} N" for name, t in zip(driven, motor_tensions, strict=True) if t > ceiling]
    if beyond:
        return refuse(
            "tension",
            f"tension above what the motors can hold (max_tension {envelope.max_tension:.2f} N = motor_torque / "
            "spool_radius): " + ", ".join(beyond),
        )
    zero_lengths = np.asarray(mapping.zero_lengths, dtype=np.float64)
    motor_lengths = fields["length"]
    outside = envelope.length_violations(driven, motor_lengths, zero_lengths, "at the command")
    if not outside:
        ahead = motor_lengths + fields["length_rate"] * lead
        outside = envelope.length_violations(driven, ahead, zero_lengths, f"{lead * 1000:.0f} ms ahead")
    if outside:
        return refuse("length", "; ".join(outside))
    angles = mapping.spool_angles(fields["length"], motor_tensions)
    violations = mapping.travel_violations(angles)
    if violations:
        return refuse("travel", "; ".join(violations))

    velocities = mapping.step_rates_for_angle_rates(
        mapping.spool_rates(fields["length_rate"], fields["tension_rate"])
    )
    limit = mapping.speed_limit_steps() * 1000  # millisteps/s
    limited = tuple(name for name, v in zip(mapping.names, velocities, strict=True) if abs(v) > limit)
    velocities = np.clip(velocities, -limit, limit)
    # Where the device's extrapolation could take each spool before it holds (no newer command in time).
    rates = np.asarray(mapping.directions) * velocities / 1000.0 / mapping.steps_per_radian
    extrapolated = [
        f"{name} spool angle {angle:.4f} rad moving at {rate:.4f} rad/s would leave travel "
        f"[{mapping.travel_min:.4f}, {mapping.travel_max:.4f}] rad within the device's {lead * 1000:.0f} ms lead"
        for name, angle, rate in zip(mapping.names, angles, rates, strict=True)
        if not mapping.travel_min <= angle + rate * lead <= mapping.travel_max
    ]
    if extrapolated:
        return refuse("travel", "; ".join(extrapolated))
    return CommandDecision(
        tuple(int(s) for s in mapping.steps_for_angles(angles)),
        velocities=tuple(int(v) for v in velocities),
        limited=limited,
        angles=tuple(float(a) for a in angles),
    )
