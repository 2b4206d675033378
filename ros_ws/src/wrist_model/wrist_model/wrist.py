"""``WristModel``: the PRISMA Hand II wrist as a GVS rod with discs, hand, tendons 1–5 and motors.

Built from a configuration (``config/wrist.yaml`` documents every value and assumption): the spring–disc
stack is homogenised into an equivalent rod (``homogenise``), discs 2–5 and the hand become rigid bodies at
their stations, the tendons sit where DESIGN.md §2 puts them. The angles follow DESIGN.md §2:
ω = log(R_base→tip), flexion = ω_y, deviation = −ω_x, torsion = ω_z.

Like every ``RodModel`` it is immutable once built (at the end of the constructor) and may be shared. A
payload in the hand is a load: ``payload_mass=`` of the call that needs it (statics, dynamics, inverse
dynamics, the residual, the energy), or ``with_payload(m)``, a wrist that carries it, sharing every other
array with this one. (``set_payload``, which changed the model in place, is kept for the callers that
still use it.)
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import yaml

from . import se3
from .description import (
    MOTOR_NAMES,
    TENDON_NAMES,
    default_config_path,
    positive,
    require,
)
from .homogenise import SpringDiscStack, box_inertia, disc_inertia, equivalent_rod
from .loads import PointWrench, RigidBody
from .rod import RodModel

# The names and the config file are the description's (description.py): defined once, re-exported here.
_require, _positive = require, positive


class WristModel(RodModel):
    """A ``RodModel`` of the wrist plus its bodies, tendons 1–5, motor map and angle helpers."""

    def __init__(self, config: Mapping) -> None:
        self.config = copy.deepcopy(dict(config))
        cfg = self.config
        n_discs = int(_require(cfg, "geometry.n_discs"))
        if n_discs < 2:
            raise ValueError(f"wrist configuration: geometry.n_discs must be >= 2, got {n_discs}")
        gap = _positive(cfg, "geometry.disc_gap")
        thickness = _positive(cfg, "geometry.disc_thickness")
        disc_radius = _positive(cfg, "geometry.disc_radius")
        self.pitch = gap + thickness
        r_s = _positive(cfg, "springs.peripheral_radius")
        if r_s >= disc_radius:
            raise ValueError(f"wrist configuration: springs.peripheral_radius {r_s} must be < disc_radius")
        diagonal = r_s / np.sqrt(2.0)
        positions = [(sx * diagonal, sy * diagonal) for sx in (-1, 1) for sy in (-1, 1)]
        if bool(_require(cfg, "springs.central")):
            positions.append((0.0, 0.0))
        stack = SpringDiscStack(
            spring_rate=_positive(cfg, "springs.rate"),
            spring_positions=np.array(positions),
            pitch=self.pitch,
            lateral_ratio=_positive(cfg, "springs.lateral_ratio"),
            spring_mass=_positive(cfg, "springs.mass", allow_zero=True),
        )
        self.equivalent = equivalent_rod(stack)
        model = _require(cfg, "model")
        super().__init__(
            length=(n_discs - 1) * self.pitch,
            strains=tuple(_require(cfg, "model.strains")),
            order=model.get("order", 2),
            gravity=tuple(_require(cfg, "model.gravity")),
            damping_time=_positive(cfg, "model.damping_time", allow_zero=True),
            n_gauss=int(model.get("n_gauss", 6)),
            **self.equivalent,
        )
        # discs 2..n: rigid bodies at their stations (disc 1 is the fixed platform and moves with nothing)
        fill = _positive(cfg, "discs.fill_fraction")
        disc_mass = _positive(cfg, "discs.density") * fill * np.pi * disc_radius**2 * thickness
        self.disc_mass = disc_mass
        self.disc_stations = tuple(i / (n_discs - 1) for i in range(n_discs))
        for i, s in enumerate(self.disc_stations[1:], start=2):
            self.add_body(s, disc_mass, disc_inertia(disc_mass, disc_radius, thickness), name=f"disc_{i}")
        hand_mass = _positive(cfg, "hand.mass", allow_zero=True)
        self.hand_com = np.asarray(_require(cfg, "hand.com_offset"), dtype=float).reshape(3)
        hand_inertia = box_inertia(hand_mass, tuple(_require(cfg, "hand.size")))
        self.add_body(1.0, hand_mass, hand_inertia, self.hand_com, name="hand")
        self.payload_mass = 0.0  # kg at the hand's centre of mass: none (``with_payload`` makes one carry it)
        self.max_payload = _positive(cfg, "hand.max_payload", allow_zero=True)
        quadrants = _require(cfg, "tendons.quadrants")
        self.tendon_names = TENDON_NAMES
        for name in TENDON_NAMES:
            if name not in quadrants:
                raise ValueError(f"wrist configuration: tendons.quadrants has no {name}")
            sx, sy = (float(v) for v in quadrants[name])
            self.add_tendon(offset=(sx * diagonal, sy * diagonal), name=name)
        driven = list(_require(cfg, "motors.driven_tendons"))
        unknown = [t for t in driven if t not in TENDON_NAMES]
        if unknown or len(driven) != len(MOTOR_NAMES):
            raise ValueError(
                f"wrist configuration: motors.driven_tendons must name 4 of {TENDON_NAMES}, got {driven}"
            )
        self.motor_tendons = tuple(TENDON_NAMES.index(t) for t in driven)
        self.ensure_built()

    # -- construction -----------------------------------------------------------------------------------
    @classmethod
    def from_yaml(cls, path: str | Path | None = None, overrides: Mapping | None = None) -> WristModel:
        """The wrist from a YAML file (default: the package's ``config/wrist.yaml``), with optional overrides
        merged key by key (e.g. ``{"springs": {"rate": 2600.0}}``)."""
        path = Path(path) if path is not None else default_config_path()
        try:
            config = yaml.safe_load(path.read_text())
        except (OSError, yaml.YAMLError) as error:
            raise ValueError(f"cannot read wrist configuration {path}: {error}") from error
        if not isinstance(config, Mapping):
            raise ValueError(f"wrist configuration {path} must be a mapping at the top level")
        return cls(_merge(config, overrides or {}))

    def with_overrides(self, overrides: Mapping) -> WristModel:
        """A new wrist with ``overrides`` merged into this configuration (parameter mismatch, tuning)."""
        return type(self)(_merge(self.config, overrides))

    # -- wrist helpers ----------------------------------------------------------------------------------
    def wrist_angles(self, q) -> tuple[float, float, float]:
        """(flexion, deviation, torsion) in rad: ω = log(R_tip), (ω_y, −ω_x, ω_z) (DESIGN.md §2)."""
        omega = se3.log_so3(self.pose(q, 1.0)[:3, :3])
        return float(omega[1]), float(-omega[0]), float(omega[2])

    def angles(self, q) -> tuple[float, float]:
        """(wrist_flexion, wrist_deviation) in rad (DESIGN.md §2)."""
        flexion, deviation, _ = self.wrist_angles(q)
        return flexion, deviation

    # -- the payload: a load of the calls that need it -------------------------------------------------
    def with_payload(self, mass: float) -> WristModel:
        """This wrist carrying ``mass`` kg at the hand's centre of mass instead of what it carries (0 = none);
        itself if that is what it carries. It shares every array but the lumped inertia with this model, to
        which only the payload's is added (~0.1 ms); this model is unchanged."""
        if not (np.isfinite(mass) and mass >= 0.0):
            raise ValueError(f"payload mass must be finite and >= 0 kg, got {mass}")
        if mass == self.payload_mass:
            return self
        bodies = [body for body in self.bodies if body.name != "payload"]
        if mass > 0.0:
            bodies.append(RigidBody(1.0, float(mass), np.zeros(3), self.hand_com, name="payload"))
        derived = self.with_bodies(bodies)
        derived.payload_mass = float(mass)
        return derived

    def carrying(self, payload_mass: float | None) -> WristModel:
        """The wrist a call with ``payload_mass`` (kg; None: what this one carries) evaluates."""
        return self if payload_mass is None else self.with_payload(payload_mass)

    def set_payload(self, mass: float) -> None:
        """Legacy: make this model carry ``mass`` kg at the hand, in place. It changes the model for every
        holder (not thread-safe); pass ``payload_mass=`` to the call, or use ``with_payload``, instead."""
        carrying = self.with_payload(mass)
        for name in (
            "bodies",
            "payload_mass",
            "node_inertia_all",
            "massive",
            "node_inertia",
            "kernel_arrays",
        ):
            setattr(self, name, getattr(carrying, name))

    def statics(
        self,
        tensions=None,
        q0=None,
        payload_mass: float | None = None,
        wrenches: Sequence[PointWrench] = (),
        **options,
    ) -> np.ndarray:
        """Equilibrium under tensions (N, tendons 1..5), gravity and ``wrenches``, with ``payload_mass`` kg
        in the hand for this call (None: what the model carries); nothing of the model changes."""
        return RodModel.statics(self.carrying(payload_mass), tensions, q0, wrenches, **options)

    def dynamics(self, q, qd=None, tensions=None, wrenches=(), payload_mass: float | None = None):
        """``RodModel.dynamics`` with ``payload_mass`` kg in the hand (None: what the model carries)."""
        return RodModel.dynamics(self.carrying(payload_mass), q, qd, tensions, wrenches)

    def inverse_dynamics(
        self, q, qd, qdd, tensions=None, wrenches=(), workspace=None, payload_mass: float | None = None
    ) -> np.ndarray:
        """``RodModel.inverse_dynamics`` with ``payload_mass`` kg in the hand (None: what it carries)."""
        model = self.carrying(payload_mass)
        return RodModel.inverse_dynamics(model, q, qd, qdd, tensions, wrenches, workspace)

    def equilibrium_residual(
        self, q, tensions, load_factor=1.0, jacobian=True, wrenches=(), payload_mass: float | None = None
    ):
        """``RodModel.equilibrium_residual`` with ``payload_mass`` kg in the hand (None: what it carries)."""
        model = self.carrying(payload_mass)
        return RodModel.equilibrium_residual(model, q, tensions, load_factor, jacobian, wrenches)

    def energy(self, q, qd, wrenches=(), payload_mass: float | None = None) -> float:
        """``RodModel.energy`` with ``payload_mass`` kg in the hand (None: what the model carries)."""
        return RodModel.energy(self.carrying(payload_mass), q, qd, wrenches)

    def disc_poses(self, q) -> np.ndarray:
        """Poses of discs 1..n in the base frame, (n, 4, 4)."""
        kin = self.kinematics(q)
        return np.stack([kin.g[self.grid.node_index(s)] for s in self.disc_stations])

    def motor_tensions(self, motor_tensions, passive_tension: float = 0.0) -> np.ndarray:
        """Tendon tensions (tendons 1..5) from the 4 motor tensions; undriven ones get ``passive_tension``."""
        motor_tensions = np.asarray(motor_tensions, dtype=float).reshape(-1)
        if motor_tensions.shape != (len(MOTOR_NAMES),):
            raise ValueError(
                f"motor tensions must have {len(MOTOR_NAMES)} values, got {motor_tensions.shape[0]}"
            )
        tensions = np.full(self.n_tendons, float(passive_tension))
        tensions[list(self.motor_tendons)] = motor_tensions
        return tensions

    def summary(self) -> dict:
        """DOF, derived stiffness and masses (the ``wrist-model info`` report)."""
        eq = self.equivalent
        return {
            "n_dof": self.n_dof,
            "strain_modes": {m: self.basis.orders[m] for m in self.basis.modes},
            "length_m": self.length,
            "pitch_m": self.pitch,
            "EA_N": eq["EA"],
            "EI_Nm2": list(eq["EI"]),
            "GA_N": list(eq["GA"]),
            "GJ_Nm2": eq["GJ"],
            "rho_A_kg_per_m": eq["rho_A"],
            "disc_mass_kg": self.disc_mass,
            "hand_mass_kg": next(b.mass for b in self.bodies if b.name == "hand"),
            "moving_mass_kg": self.disc_mass * (len(self.disc_stations) - 1)
            + sum(b.mass for b in self.bodies if b.name in ("hand", "payload"))
            + eq["rho_A"] * self.length,
            "bending_stiffness_Nm_per_rad": [ei / self.length for ei in eq["EI"]],
            "tendons": {t.name: t.offset(np.array([0.0]))[0, :2].tolist() for t in self.tendons},
            "motor_tendons": [TENDON_NAMES[i] for i in self.motor_tendons],
        }


def _merge(base: Mapping, overrides: Mapping) -> dict:
    out = copy.deepcopy(dict(base))
    for key, value in overrides.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out
