"""The driver parameters that the wrist description gives, their values and the overrides of them (ROS-free).

The tendon↔motor mapping (motor_tendons, spool_radius, microsteps_per_rev, zero_lengths, zero_tension,
tendon_compliance, max_speed) and the tension envelope (motor_torque) describe the wrist's hardware, which
wrist_model's ``config/wrist.yaml`` describes once: ``wrist_model.transmission`` derives them from it, the
zero lengths from the model's statics at the pretension. The node declares these parameters with the
derived values as their defaults, so ``ros2 param get`` shows what is in force and a params file or ``-p``
still wins; an override that disagrees with the description is named in a WARN at start and in
/diagnostics (``mapping_overrides``).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from wrist_model.description import TRANSMISSION_SOURCES, default_config_path

# Driver parameter -> the wrist.yaml entries it comes from (defined once, in the light description module).
DESCRIBED = TRANSMISSION_SOURCES
UNITS = {
    "spool_radius": " m",
    "zero_lengths": " m",
    "zero_tension": " N",
    "tendon_compliance": " m/N",
    "max_speed": " rad/s",
    "motor_torque": " N m",
}


def resolve_wrist_config(wrist_config: str) -> Path:
    """The wrist description a ``wrist_config`` parameter names ("" = wrist_model's config/wrist.yaml)."""
    return Path(wrist_config).resolve() if wrist_config else default_config_path().resolve()


def plain(value: object) -> object:
    """A parameter value as Python compares it: arrays (ROS gives array.array, tuples) as lists."""
    if isinstance(value, str | bytes) or not hasattr(value, "__iter__"):
        return value
    return list(value)


def _text(name: str, value: object) -> str:
    return f"{plain(value)}{UNITS.get(name, '')}"


@dataclass(frozen=True)
class DescribedMapping:
    """The described parameters' values (driver names, plain Python values) from the wrist YAML at
    ``path``, and how long deriving them took (s: loading the model and its statics)."""

    path: Path
    values: Mapping[str, object] = field(repr=False)
    seconds: float = 0.0

    @classmethod
    def load(cls, wrist_config: str = "") -> DescribedMapping:
        """Derive the values from ``wrist_config`` ("" = wrist_model's config/wrist.yaml); a description that
        does not load raises ValueError naming the file and the problem."""
        path = resolve_wrist_config(wrist_config)
        start = time.perf_counter()
        # The GVS model, imported only here: the emulator and the mapping's other users need none of it.
        from wrist_model.statics import StaticsConvergenceError
        from wrist_model.transmission import load_rig_transmission

        try:
            values = load_rig_transmission(path)
        except (OSError, ValueError, StaticsConvergenceError) as error:
            raise ValueError(
                f"wrist_config {path}: cannot derive the tendon↔motor mapping: {error}"
            ) from None
        return cls(path, {name: values[name] for name in DESCRIBED}, time.perf_counter() - start)

    def overrides(self, effective: Mapping[str, object]) -> dict[str, object]:
        """The described parameters whose ``effective`` value differs from the description's, with that value."""
        return {
            name: plain(effective[name])
            for name, described in self.values.items()
            if name in effective and plain(effective[name]) != described
        }

    def start_line(self, effective: Mapping[str, object]) -> str:
        """The INFO line at start: where the mapping comes from, and what it is."""
        overridden = self.overrides(effective)
        values = ", ".join(f"{name} {_text(name, value)}" for name, value in self.values.items())
        max_tension = self.values["motor_torque"] / self.values["spool_radius"]
        line = (
            f"tendon↔motor mapping from the wrist description {self.path} (zero_lengths: its statics at the "
            f"{self.values['zero_tension']} N pretension, derived in {self.seconds:.2f} s): {values} "
            f"(max tension {max_tension:.2f} N)"
        )
        if overridden:
            line += f"; overridden by parameters: {', '.join(overridden)} (see the WARN lines)"
        return line

    def warnings(self, effective: Mapping[str, object]) -> list[str]:
        """One WARN line per override that disagrees with the description."""
        return [
            f"{name} {_text(name, value)} (a parameter override) disagrees with the wrist description: "
            f"{_text(name, self.values[name])} from {self.path} ({DESCRIBED[name]}); the driver's mapping no "
            "longer describes that wrist"
            for name, value in self.overrides(effective).items()
        ]

    def diagnostic_values(self, effective: Mapping[str, object]) -> Sequence[tuple[str, str]]:
        """/diagnostics key/values: the description read, and every override of it (name=value (wrist.yaml:
        value); '' for none)."""
        overridden = self.overrides(effective)
        text = "; ".join(
            f"{name}={plain(value)} (wrist.yaml: {self.values[name]})" for name, value in overridden.items()
        )
        return [("wrist_config", str(self.path)), ("mapping_overrides", text)]
