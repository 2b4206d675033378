"""The simulated rig's plant: the wrist model plus what the rig adds on top (DESIGN.md §6).

* Tendon elasticity: each driven tendon is a spring of stiffness k_t between the motor spool and its anchor
  on disc 5; its tension is T = k_t · max(0, e) with the stretch
      e = T_pre/k_t + (l(q) − l(q_pre)) + r θ_motor,
  with q_pre the equilibrium under the pretensions alone (where the plant starts): at θ = 0 and q = q_pre
  every tendon carries its pretension, winding in (θ > 0) tightens it and bending
  that lengthens the tendon's path tightens it too. A slack tendon (e ≤ 0) carries nothing.
* Motor/spool kinematics: the shaft angle θ slews toward its target at most at ``max_speed``; a stepper
  holds only whole microsteps, so θ is quantised to step_angle / microsteps; a tension above
  max_torque / r stalls the motor (the tension saturates there).
* Parameter mismatch: ``WristPlant.from_yaml(mismatch={"springs.rate": 1.1, ...})`` scales any numeric
  entries of the wrist configuration, so the plant differs from the controller's model.
* The undriven tendon(s) (tendon 3 by default) carry a constant ``passive_tension``.

The plant is stepped with either tendon tensions (an ideal tension source: for controller evaluation) or
motor shaft targets (what the emulated firmware produces), integrated by the implicit midpoint rule
(``integrators``, θ = 1/2) with the elastic tendons' tensions taken implicitly (at the step's midpoint, inside
the Newton iterations): energy-conserving without damping, so the plant's damping is only what the wrist
description puts in it (``model.damping_time``, taken at 0.55 of the step so that its stiff modes do not ring).
Within a step the motors stand at their angle at its end.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .description import WristDescription
from .integrators import ElasticTendons, ImplicitIntegrator
from .wrist import MOTOR_NAMES, WristModel


@dataclass
class PlantParameters:
    tendon_stiffness: float  # N/m
    spool_radius: float  # m
    step_angle: float  # rad, full step
    microsteps: int
    max_speed: float  # rad/s, motor shaft
    max_torque: float  # N·m, motor stall torque
    pretension: float  # N in every driven tendon at θ = 0, q = 0
    passive_tension: float  # N in the undriven tendons
    quantise: bool = True
    elastic_tendons: bool = True

    @classmethod
    def from_wrist(cls, model: WristModel, **changes) -> PlantParameters:
        """The rig as ``model``'s wrist description has it (its motors section, read by
        ``WristDescription``: the same values the driver's mapping is derived from, ``transmission``), with
        ``changes`` by field name; the undriven tendons carry the pretension too."""
        described = WristDescription.from_config(model.config)
        values = {
            "tendon_stiffness": described.tendon_stiffness,
            "spool_radius": described.spool_radius,
            "step_angle": described.step_angle,
            "microsteps": described.microsteps,
            "max_speed": described.max_speed,
            "max_torque": described.max_torque,
            "pretension": described.pretension,
            "passive_tension": described.pretension,
        }
        values.update(changes)
        parameters = cls(**values)
        parameters.validate()
        return parameters

    def validate(self) -> None:
        for name in ("tendon_stiffness", "spool_radius", "step_angle", "max_speed", "max_torque"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"plant parameter {name} must be > 0, got {value}")
        for name in ("pretension", "passive_tension"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"plant parameter {name} must be >= 0 N, got {value}")
        if int(self.microsteps) < 1:
            raise ValueError(f"plant parameter microsteps must be >= 1, got {self.microsteps}")

    @property
    def max_tension(self) -> float:
        """Stall tension max_torque / spool_radius (N)."""
        return self.max_torque / self.spool_radius

    @property
    def resolution(self) -> float:
        """Smallest shaft increment (rad)."""
        return self.step_angle / self.microsteps


def scale_config(config: Mapping, factors: Mapping[str, float]) -> dict:
    """A copy of ``config`` with the numbers at dotted paths multiplied by their factors."""
    out = copy.deepcopy(dict(config))
    for path, factor in factors.items():
        if not np.isfinite(factor) or factor <= 0:
            raise ValueError(f"mismatch factor for {path} must be > 0, got {factor}")
        node = out
        keys = path.split(".")
        for key in keys[:-1]:
            if not isinstance(node.get(key), dict):
                raise ValueError(f"mismatch: no configuration section {path!r}")
            node = node[key]
        if keys[-1] not in node:
            raise ValueError(f"mismatch: no configuration entry {path!r}")
        value = node[keys[-1]]
        if isinstance(value, list):
            node[keys[-1]] = [float(v) * factor for v in value]
        elif isinstance(value, int | float) and not isinstance(value, bool):
            node[keys[-1]] = float(value) * factor
        else:
            raise ValueError(f"mismatch: entry {path!r} is not numeric ({value!r})")
    return out


class WristPlant:
    """State (t, q, q̇, motor angles) of the simulated wrist, advanced by ``step``."""

    def __init__(
        self, model: WristModel, parameters: PlantParameters | None = None, dt: float = 0.005, q0=None
    ) -> None:
        self.model = model
        self.parameters = parameters or PlantParameters.from_wrist(model)
        self.parameters.validate()
        # the implicit midpoint rule (θ = 1/2): no numerical damping; the rig's only damping is the wrist's
        # own (model.damping_time in the wrist description), taken at θ_d = 0.55 (integrators)
        self.integrator = ImplicitIntegrator(model, dt, theta=0.5, theta_damping=0.55)
        self.t = 0.0
        p = self.parameters
        self.pretensions = model.motor_tensions(np.full(len(MOTOR_NAMES), p.pretension), p.passive_tension)
        self.q_pretensioned = model.statics(self.pretensions)
        self.q = self.q_pretensioned.copy() if q0 is None else model.check_q(q0, "q0").copy()
        self.qd = np.zeros(model.n_dof)
        self.motor_angles = np.zeros(len(MOTOR_NAMES))
        self.motor_targets = np.zeros(len(MOTOR_NAMES))
        self.reference_lengths = model.tendon_lengths(self.q_pretensioned)
        self.tensions = self.tendon_tensions()
        self._driven_by_tensions = False  # how the last step was driven (``energy``)

    @classmethod
    def from_yaml(cls, path=None, mismatch: Mapping[str, float] | None = None, dt: float = 0.005, **changes):
        """A plant of the wrist in ``path`` (default config) with its numbers scaled by ``mismatch``."""
        nominal = WristModel.from_yaml(path)
        model = WristModel(scale_config(nominal.config, mismatch or {})) if mismatch else nominal
        return cls(model, PlantParameters.from_wrist(model, **changes), dt)

    def set_payload(self, mass: float) -> None:
        """From now on the hand holds ``mass`` kg (0: nothing): the plant goes on with
        ``model.with_payload(mass)``; its zero (the pretension equilibrium and the reference lengths) stays
        that of the wrist it started with. The wrist model it was given is left unchanged."""
        self.model = self.model.with_payload(mass)
        self.integrator.use_model(self.model)

    # -- rig kinematics ---------------------------------------------------------------------------------
    def tendon_tensions(self, q=None, motor_angles=None) -> np.ndarray:
        """Tensions (N, tendons 1..5) from the tendon elasticity at (q, θ) (module docstring)."""
        p = self.parameters
        q = self.q if q is None else q
        motor_angles = self.motor_angles if motor_angles is None else motor_angles
        tensions = np.full(self.model.n_tendons, p.passive_tension)
        driven = list(self.model.motor_tendons)
        stretch = (
            p.pretension / p.tendon_stiffness
            + (self.model.tendon_lengths(q)[driven] - self.reference_lengths[driven])
            + p.spool_radius * np.asarray(motor_angles)
        )
        tensions[driven] = np.clip(p.tendon_stiffness * stretch, 0.0, p.max_tension)
        return tensions

    def _advance_motors(self, dt: float) -> None:
        p = self.parameters
        reach = p.max_speed * dt
        moved = self.motor_angles + np.clip(self.motor_targets - self.motor_angles, -reach, reach)
        if p.quantise:
            moved = np.round(moved / p.resolution) * p.resolution
        self.motor_angles = moved

    # -- stepping ---------------------------------------------------------------------------------------
    def step(self, dt: float, tensions=None, motor_targets=None) -> None:
        """Advance by ``dt`` s driven by ``tensions`` (N, one per tendon 1..5, held over dt) or by
        ``motor_targets`` (shaft angles rad of motor_1..4, reached at most at max_speed); not both."""
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"plant step dt must be > 0 s, got {dt}")
        if (tensions is None) == (motor_targets is None):
            raise ValueError("plant step needs exactly one of tensions or motor_targets")
        self._driven_by_tensions = tensions is not None
        if motor_targets is not None:
            targets = np.asarray(motor_targets, dtype=float).reshape(-1)
            if targets.shape != (len(MOTOR_NAMES),) or not np.all(np.isfinite(targets)):
                raise ValueError(
                    f"motor_targets must be {len(MOTOR_NAMES)} finite shaft angles (rad), got {targets}"
                )
            self.motor_targets = targets
        else:
            applied = self.model.check_tensions(tensions)
            applied = np.minimum(applied, self.parameters.max_tension)
        n_sub = max(1, int(np.ceil(dt / self.integrator.dt - 1e-9)))
        h = dt / n_sub
        elastic = None
        for _ in range(n_sub):
            if motor_targets is not None:
                self._advance_motors(h)
                if self.parameters.elastic_tendons:
                    elastic = self._elastic_tendons()
                    applied = np.full(self.model.n_tendons, self.parameters.passive_tension)
                else:
                    applied = self._rigid_tensions()
            self.q, self.qd = self.integrator.step(self.q, self.qd, applied, h, elastic=elastic)
            self.t += h
            # the tensions that acted over the sub-step (the elastic ones: their discrete gradient)
            self.tensions = self.integrator.last_tensions if elastic is not None else applied

    def _elastic_tendons(self) -> ElasticTendons:
        """The driven tendons as springs at the motors' present angles (module docstring), for the integrator:
        T = k_t (l(q) − l0) with l0 = l(q_pre) − T_pre/k_t − r θ, clipped to [0, stall tension]."""
        p, n = self.parameters, self.model.n_tendons
        driven = list(self.model.motor_tendons)
        stiffness, rest_length, limit = np.zeros(n), np.zeros(n), np.full(n, p.max_tension)
        stiffness[driven] = p.tendon_stiffness
        rest_length[driven] = (
            self.reference_lengths[driven]
            - p.pretension / p.tendon_stiffness
            - p.spool_radius * np.asarray(self.motor_angles)
        )
        return ElasticTendons(stiffness, rest_length, limit)

    def _rigid_tensions(self) -> np.ndarray:
        """Without tendon elasticity the motors act as tension sources proportional to their angle."""
        p = self.parameters
        tensions = np.full(self.model.n_tendons, p.passive_tension)
        tensions[list(self.model.motor_tendons)] = np.clip(
            p.pretension + p.tendon_stiffness * p.spool_radius * self.motor_angles, 0.0, p.max_tension
        )
        return tensions

    # -- outputs ----------------------------------------------------------------------------------------
    def angles(self) -> tuple[float, float]:
        """True (wrist_flexion, wrist_deviation) in rad."""
        return self.model.angles(self.q)

    def angle_rates(self, step: float = 1e-6) -> tuple[float, float]:
        """Rates of (flexion, deviation) in rad/s, by a central difference along q̇."""
        plus = np.array(self.model.angles(self.q + step * self.qd))
        minus = np.array(self.model.angles(self.q - step * self.qd))
        rates = (plus - minus) / (2 * step)
        return float(rates[0]), float(rates[1])

    def tip_pose(self) -> np.ndarray:
        return self.model.pose(self.q, 1.0)

    def energy(self) -> float:
        """Mechanical energy (J): the rod's (kinetic, elastic, gravity; ``RodModel.energy``), the elastic
        tendons' spring energy at the present motor angles, and τ·l(q) of the tendons at a fixed tension.
        Constant while the motors stand still and nothing damps (the plant's integrator adds no damping)."""
        lengths = self.model.tendon_lengths(self.q)
        fixed = np.asarray(self.tensions, dtype=float)
        spring = 0.0
        if self.parameters.elastic_tendons and not self._driven_by_tensions:
            tendons = self._elastic_tendons()
            spring = tendons.energy(lengths)
            fixed = np.where(tendons.stiffness > 0.0, 0.0, self.parameters.passive_tension)
        return self.model.energy(self.q, self.qd) + spring + float(fixed @ lengths)
