"""The rig's transmission, derived from the wrist description: what the stepper driver's tendon↔motor mapping
must hold for the motors to do what the model asks (ROS-free).

The one place these numbers are computed. The driver node declares them as its mapping parameters' defaults,
the simulated rig and the controller evaluation build their ``MotorMapping`` from them; nobody copies them.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .description import MOTOR_NAMES, TRANSMISSION_SOURCES, WristDescription  # noqa: F401 - re-exported

if TYPE_CHECKING:  # the GVS code loads only where a model is built: reeled_in_cable is for the light cores
    from .wrist import WristModel


def reeled_in_cable(
    zero_lengths, lengths, tendon_compliance: float, tensions, zero_tension: float
) -> np.ndarray:
    """Δs = (l₀ − l) + c (T − T₀): the cable (m) a spool holds in from the zero for a tendon of length l (m)
    at tension T (N), with l₀ the tendon's length at the zero tension T₀ and c its compliance (m/N).

    The driver turns it into a spool angle (Δs / r); the state estimator compares it with the spools' own.
    """
    return (np.asarray(zero_lengths, dtype=float) - np.asarray(lengths, dtype=float)) + tendon_compliance * (
        np.asarray(tensions, dtype=float) - zero_tension
    )


def pretension_equilibrium(model: WristModel) -> np.ndarray:
    """The configuration q at the zero: every tendon (driven or not) at ``motors.pretension``, no payload.

    The same equilibrium the simulated rig's plant starts at (``WristPlant.q_pretensioned``)."""
    pretension = WristDescription.from_config(model.config).pretension
    tensions = model.motor_tensions(np.full(len(MOTOR_NAMES), pretension), pretension)
    return model.statics(tensions, payload_mass=0.0)


def rig_transmission(model: WristModel) -> dict[str, object]:
    """The driver mapping that describes a rig built as ``model``'s description says (plain values, SI).

    Keys, as wrist_driver's parameters (``TRANSMISSION_SOURCES`` names the wrist.yaml entries):

    - ``motor_tendons`` (list of int): the tendon number (1..5) each motor (motor_1..motor_4) drives;
      ``motors.driven_tendons``.
    - ``spool_radius`` (m): the spool on each motor shaft; ``motors.spool_radius``.
    - ``microsteps_per_rev`` (int): microsteps per shaft revolution, round(2π / ``motors.step_angle``) ×
      ``motors.microsteps``.
    - ``zero_lengths`` (list of m, one per motor): each driven tendon's length, base to tip disc, at the
      zero: the equilibrium of the whole description (springs, discs, hand, gravity) with every tendon at
      ``motors.pretension`` (:func:`pretension_equilibrium`), where the tendons were tightened to it.
    - ``zero_tension`` (N): the tension at the zero, ``motors.pretension``.
    - ``tendon_compliance`` (m/N): stretch per newton, 1 / ``motors.tendon_stiffness``.
    - ``max_speed`` (rad/s): the usable shaft speed, ``motors.max_speed``.
    - ``motor_torque`` (N·m): what a motor holds, ``motors.max_torque`` (the largest tension is
      motor_torque / spool_radius).

    Pass the nominal model: a mismatched one (``plant.scale_config``) describes the mismatched rig.
    """
    description = WristDescription.from_config(model.config)
    driven = list(description.motor_tendons)
    lengths = model.tendon_lengths(pretension_equilibrium(model))[driven]
    return {
        "motor_tendons": [i + 1 for i in driven],
        "spool_radius": description.spool_radius,
        "microsteps_per_rev": description.microsteps_per_rev,
        "zero_lengths": [float(length) for length in lengths],
        "zero_tension": description.pretension,
        "tendon_compliance": 1.0 / description.tendon_stiffness,
        "max_speed": description.max_speed,
        "motor_torque": description.max_torque,
    }


def load_rig_transmission(path: str | Path | None = None) -> dict[str, object]:
    """:func:`rig_transmission` of the wrist in ``path`` (default: the package's ``config/wrist.yaml``)."""
    from .wrist import WristModel

    return rig_transmission(WristModel.from_yaml(path))
