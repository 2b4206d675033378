"""The one description of the wrist: ``config/wrist.yaml`` read once, and what follows from it (ROS-free).

Every package reads the wrist from here, never from a copy: the model (``WristModel``), the tracker's marker
layout (disc stations and radius), the driver's tendon↔motor mapping (spool radius, microsteps, speed, the
zero at the pretension), the simulated rig. The names and the angle convention are defined here once:

- joints ``wrist_flexion`` = ω_y and ``wrist_deviation`` = −ω_x of ω = log(R_base→tip) (rad), torsion ω_z;
- tendons 1..5 (1 radial + extension, 2 radial + flexion, 3 central, 4 ulnar + extension, 5 ulnar + flexion);
- motors 1..4, driving the tendons ``motors.driven_tendons`` names (1, 2, 4, 5).

This module imports numpy and yaml only, so a node that needs the geometry does not load the GVS model.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

JOINT_NAMES = ("wrist_flexion", "wrist_deviation")
TENDON_NAMES = ("tendon_1", "tendon_2", "tendon_3", "tendon_4", "tendon_5")
MOTOR_NAMES = ("motor_1", "motor_2", "motor_3", "motor_4")
# The rig's transmission (wrist_model.transmission derives the values) named as wrist_driver's parameters, and
# the wrist.yaml entries each comes from: here, so the driver knows them without loading the GVS model.
TRANSMISSION_SOURCES = {
    "motor_tendons": "motors.driven_tendons",
    "spool_radius": "motors.spool_radius",
    "microsteps_per_rev": "motors.step_angle, motors.microsteps",
    "zero_lengths": "the statics of the whole description at motors.pretension",
    "zero_tension": "motors.pretension",
    "tendon_compliance": "1 / motors.tendon_stiffness",
    "max_speed": "motors.max_speed",
    "motor_torque": "motors.max_torque",
}


def default_config_path() -> Path:
    """The package's ``config/wrist.yaml`` (source tree, symlink install, or the ament share directory)."""
    here = Path(__file__).resolve().parent.parent / "config" / "wrist.yaml"
    if here.is_file():
        return here
    try:  # an installed (non-symlink) package keeps its YAML in the share directory
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory("wrist_model")) / "config" / "wrist.yaml"
    except Exception as error:
        raise FileNotFoundError(f"cannot find wrist_model's config/wrist.yaml (looked at {here})") from error


def require(config: Mapping, path: str) -> Any:
    node = config
    for key in path.split("."):
        if not isinstance(node, Mapping) or key not in node:
            raise ValueError(f"wrist configuration: missing key {path!r}")
        node = node[key]
    return node


def positive(config: Mapping, path: str, allow_zero: bool = False) -> float:
    value = require(config, path)
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"wrist configuration: {path} must be a number, got {value!r}") from None
    if not np.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        raise ValueError(f"wrist configuration: {path} must be {'>=' if allow_zero else '>'} 0, got {value}")
    return value


def load_config(path: str | Path | None = None) -> dict:
    """The wrist YAML as a mapping (default: the package's ``config/wrist.yaml``)."""
    path = Path(path) if path else default_config_path()
    try:
        config = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ValueError(f"wrist configuration {path}: cannot be read: {error}") from None
    if not isinstance(config, dict):
        raise ValueError(
            f"wrist configuration {path}: expected a mapping of sections, got {type(config).__name__}"
        )
    return config


@dataclass(frozen=True)
class WristDescription:
    """The wrist's geometry, transmission and names, as ``config/wrist.yaml`` gives them. SI units."""

    n_discs: int
    disc_gap: float  # m, face to face
    disc_thickness: float  # m
    disc_radius: float  # m
    motor_tendons: tuple[int, ...]  # 0-based tendon index driven by motor_1..motor_4
    step_angle: float  # rad, one full step
    microsteps: int  # per full step
    max_torque: float  # N·m a motor holds
    spool_radius: float  # m
    max_speed: float  # rad/s, usable shaft speed
    tendon_stiffness: float  # N/m
    pretension: float  # N

    @property
    def pitch(self) -> float:
        """Disc centre to disc centre (m)."""
        return self.disc_gap + self.disc_thickness

    @property
    def length(self) -> float:
        """The backbone from the centre of disc 1 (wrist_base) to that of the last disc (wrist_tip), m."""
        return (self.n_discs - 1) * self.pitch

    @property
    def disc_stations(self) -> tuple[float, ...]:
        """Arc length of each disc's centre from wrist_base (m)."""
        return tuple(i * self.pitch for i in range(self.n_discs))

    @property
    def microsteps_per_rev(self) -> int:
        return round(2.0 * np.pi / self.step_angle) * self.microsteps

    @property
    def max_tension(self) -> float:
        """The most a motor can hold on its spool (N): max_torque / spool_radius."""
        return self.max_torque / self.spool_radius

    @classmethod
    def from_config(cls, config: Mapping) -> WristDescription:
        n_discs = int(require(config, "geometry.n_discs"))
        if n_discs < 2:
            raise ValueError(f"wrist configuration: geometry.n_discs must be >= 2, got {n_discs}")
        driven = list(require(config, "motors.driven_tendons"))
        unknown = [t for t in driven if t not in TENDON_NAMES]
        if unknown or len(driven) != len(MOTOR_NAMES):
            raise ValueError(
                f"wrist configuration: motors.driven_tendons must name 4 of {TENDON_NAMES}, got {driven}"
            )
        microsteps = require(config, "motors.microsteps")
        if not isinstance(microsteps, int) or microsteps < 1:
            raise ValueError(
                f"wrist configuration: motors.microsteps must be an integer >= 1, got {microsteps!r}"
            )
        return cls(
            n_discs=n_discs,
            disc_gap=positive(config, "geometry.disc_gap"),
            disc_thickness=positive(config, "geometry.disc_thickness"),
            disc_radius=positive(config, "geometry.disc_radius"),
            motor_tendons=tuple(TENDON_NAMES.index(t) for t in driven),
            step_angle=positive(config, "motors.step_angle"),
            microsteps=microsteps,
            max_torque=positive(config, "motors.max_torque"),
            spool_radius=positive(config, "motors.spool_radius"),
            max_speed=positive(config, "motors.max_speed"),
            tendon_stiffness=positive(config, "motors.tendon_stiffness"),
            pretension=positive(config, "motors.pretension", allow_zero=True),
        )

    @classmethod
    def load(cls, path: str | Path | None = None) -> WristDescription:
        """The description in a wrist YAML (default: the package's ``config/wrist.yaml``)."""
        return cls.from_config(load_config(path))
