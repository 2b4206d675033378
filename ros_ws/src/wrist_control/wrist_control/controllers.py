"""The wrist's controllers (ROS-free): the paper's PD computed-torque law and its kinematic PID baseline.

Both take the desired joint motion (a_d, ȧ_d, ä_d: wrist_flexion, wrist_deviation in rad, rad/s, rad/s²) and
the measured one (a, ȧ), and return tendon targets: a tension (N) and a length (m) per actuated tendon, the
form the stepper driver turns into spool positions (length minus the tendon's stretch under that tension).

Computed torque (paper eqs. 20–22, DESIGN.md §5), in the model's coordinates q = S a (see shape.py):

    e_f = S (K_P (a_d − a) + K_I ∫(a_d − a) dt + K_D (ȧ_d − ȧ))     (per-joint gains, eqs. 21–22)
    τ = M(q_d) (q̈_d + e_f) + C(q_d, q̇_d) q̇_d + D q̇_d + K q_d − F(q_d, q̇_d)

K_I = 0 is the paper's PD law; a small K_I removes the steady-state error that the tendons' inability to
produce every strain mode (and any model mismatch) leaves. The error a_d − a may first pass a notch at the
wrist's tendon mode (notch.py), so that the feedback does not ring it.
    T = argmin ‖A K⁻¹ (B(q_d) T − τ)‖   with  T_min ≤ T ≤ T_max          (allocation.py)
    l = l(q_d + N K⁻¹ (B T − τ)),   N = I − S A

The lengths are taken at the shape the wrist settles into under T: the modes that do not change the angles
(the springs' compression under the tensions, gravity's sag) deflect by the force q_d leaves unbalanced.
The stepper driver turns (l, T) into a spool angle, so a length that ignored the compression would leave the
tendons slack or overtight.

Both also give the rates of their targets along the desired motion (the feedback held), by a central
difference of the same law at the desired state carried ±1 ms along itself: the velocity feedforward the
driver streams so that the motors move between commands (joint_trajectory_controller's convention).

Kinematic PID (the paper's Fig. 9): the angle error corrects the reference, a kinematic model turns the
corrected angles into tendon lengths, and the tendons are held at the pretension:

    a_c = a_d + K_P e + K_I ∫e dt + K_D ė,   q_c = S a_c,   T = T_min,
    l = l(q_c + N K⁻¹ (B(q_c) T + F(q_c) − K q_c)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .adaptation import ModelAdaptation
from .allocation import TensionAllocator
from .notch import NotchFilter
from .recent import RecentDynamics
from .shape import ShapeMap


@dataclass(frozen=True)
class ControlOutput:
    tensions: np.ndarray  # N, per actuated tendon
    lengths: np.ndarray  # m, per actuated tendon
    generalized_force: np.ndarray  # τ of the model's coordinates (zeros for the kinematic controller)
    saturated: np.ndarray  # bool per actuated tendon
    # d/dt of tensions (N/s) and lengths (m/s) along the desired motion, the feedback held: the velocity
    # feedforward that lets the motors move between commands instead of stopping at each one.
    tension_rates: np.ndarray | None = None
    length_rates: np.ndarray | None = None


# Half-width (s) of the central difference that gives the targets' rates along the desired motion.
RATE_STEP = 1e-3


def along(desired: tuple, dt: float) -> tuple:
    """The desired motion carried dt along itself (second order in the angles, first in the rates)."""
    angles, rates, accelerations = desired
    return angles + dt * rates + 0.5 * dt * dt * accelerations, rates + dt * accelerations, accelerations


def _gains(values, name: str) -> np.ndarray:
    gains = np.broadcast_to(np.asarray(values, dtype=float), (2,)).copy()
    if not np.all(np.isfinite(gains)) or np.any(gains < 0.0):
        raise ValueError(f"{name} must be finite and >= 0 (one value, or one per joint), got {values}")
    return gains


class _TendonTargets:
    """The actuated tendons' indices in the model, their bounds, and the tensions of the undriven ones."""

    def __init__(self, model, actuated: list[int], minimum: float, maximum: float) -> None:
        n_tendons = len(model.tendons)
        if (
            not actuated
            or any(not 0 <= i < n_tendons for i in actuated)
            or len(set(actuated)) != len(actuated)
        ):
            raise ValueError(f"actuated tendon indices must be distinct, in [0, {n_tendons}), got {actuated}")
        self.model = model
        self.actuated = np.asarray(actuated, dtype=int)
        self.shape = ShapeMap(model)
        self.dynamics = RecentDynamics(
            model
        )  # at the desired state: the same for the law and its rates at rest
        self.allocator = TensionAllocator(np.full(len(actuated), minimum), np.full(len(actuated), maximum))
        # The undriven tendon (the central one) is tied off at the pretension, like the driven ones at rest.
        self.undriven_tensions = np.full(n_tendons, float(minimum))
        self.undriven_tensions[self.actuated] = 0.0

        zeros = np.zeros(model.n_dof)
        self.stiffness = model.dynamics(zeros, zeros, self.undriven_tensions).K
        # N = I − S A: moves in coordinate space that leave the tip angles unchanged (A N = 0, as A S = I).
        self.angle_null_space = np.eye(model.n_dof) - self.shape.matrix @ self.shape.angle_jacobian

    def lengths(self, q: np.ndarray, unbalanced_force: np.ndarray) -> np.ndarray:
        """Tendon lengths at the shape the wrist takes statically: q plus, in the modes that do not change the
        angles, the deflection K⁻¹ f of the force the shape q does not balance (the springs' compression
        under the tensions, the sag under gravity)."""
        settled = q + self.angle_null_space @ np.linalg.solve(self.stiffness, unbalanced_force)
        return np.asarray(self.model.tendon_lengths(settled), dtype=float)[self.actuated]

    def unbalanced_force(self, q: np.ndarray, actuated_tensions: np.ndarray) -> np.ndarray:
        """B(q) T + F(q) − K q with T the actuated tensions plus the passive ones: the static imbalance at q."""
        tensions = self.undriven_tensions.copy()
        tensions[self.actuated] = actuated_tensions
        dynamics = self.model.dynamics(q, np.zeros_like(q), tensions)
        return dynamics.B @ tensions + dynamics.F - dynamics.K @ q


class ComputedTorqueController:
    """PD computed torque at the desired state (eq. 20), with bounded tension allocation."""

    def __init__(
        self,
        model,
        actuated: list[int],
        kp,
        kd,
        min_tension: float,
        max_tension: float,
        ki=0.0,
        integral_limit: float = 0.1,
        adaptation_memory: float | None = None,
        notch: NotchFilter | None = None,
        adaptation_smoothing: float = 0.0,
    ) -> None:
        self.targets = _TendonTargets(model, actuated, min_tension, max_tension)
        # The feedback error through a notch at the wrist's tendon mode (notch.py); None: unfiltered.
        self.notch = notch
        self.kp, self.ki, self.kd = _gains(kp, "kp"), _gains(ki, "ki"), _gains(kd, "kd")
        if not integral_limit > 0.0:
            raise ValueError(f"integral_limit must be > 0 rad·s, got {integral_limit}")
        self.integral_limit = float(integral_limit)
        self.integral = np.zeros(2)
        # A K⁻¹: the static tip-angle error per unit residual force, what the allocation should minimise.
        self.angle_weight = np.linalg.solve(self.targets.stiffness.T, self.targets.shape.angle_jacobian.T).T
        # Online estimate of the rig's spring rate and payload (adaptation.py); None: the nominal model.
        self.adaptation = None
        if adaptation_memory is not None:
            loaded = model.with_payload(model.payload_mass + 1.0)  # a derived model: ``model`` is unchanged
            self.adaptation = ModelAdaptation(
                model, loaded, self.angle_weight, memory=adaptation_memory, smoothing=adaptation_smoothing
            )

    def reset(self) -> None:
        self.integral[:] = 0.0
        if self.adaptation is not None:
            self.adaptation.reset()
        if self.notch is not None:
            self.notch.reset()

    def step(self, desired: tuple, measured: tuple, dt: float, integrate: bool = True) -> ControlOutput:
        desired = tuple(np.asarray(x, dtype=float) for x in desired)
        a_d, rate_d, _ = desired
        a, rate = (np.asarray(x, dtype=float) for x in measured)
        error = a_d - a
        if self.notch is not None:
            error = self.notch(error)
        if integrate:
            self.integral = np.clip(
                self.integral + error * max(dt, 0.0), -self.integral_limit, self.integral_limit
            )
        # K_P e + K_I ∫e + K_D ė with per-joint gains, mapped to the coordinates by S.
        feedback = self.targets.shape.coordinates(
            self.kp * error + self.ki * self.integral + self.kd * (rate_d - rate)
        )
        tensions, lengths, tau, saturated = self._targets(desired, feedback)
        if self.adaptation is not None:
            if integrate and self._holding(desired, error, rate):
                self._adapt(desired[0], tau, dt)
            self._take_in(desired[0], self.adaptation.follow(dt))
        if np.any(rate_d) or np.any(desired[2]):
            later, earlier = (self._targets(along(desired, d), feedback)[:2] for d in (RATE_STEP, -RATE_STEP))
            tension_rates = (later[0] - earlier[0]) / (2.0 * RATE_STEP)
            length_rates = (later[1] - earlier[1]) / (2.0 * RATE_STEP)
        else:
            # At rest the desired state carried ±RATE_STEP along itself is itself: the rates are zero.
            tension_rates, length_rates = np.zeros_like(tensions), np.zeros_like(lengths)
        return ControlOutput(
            tensions, lengths, tau, saturated, tension_rates=tension_rates, length_rates=length_rates
        )

    def _dynamics(self, q: np.ndarray, qd: np.ndarray):
        """(M, M of the feedback, C + D, K, F, B) of the law's model: the nominal one, or the adapted one.

        With adaptation the feedback acts through κ̂ M₀, not M̂: the loop closes through the tendons' stretch
        at a bandwidth below the wrist's own, where a force moves the angles by the compliance (∝ 1/κ), not by
        M⁻¹. Scaled by κ̂ the loop's gain stays what it was tuned for; through M̂ (a payload makes it heavier)
        it grew as the rig grew softer, and the mismatched rig rang at 6-10 °/s in its holds.
        """
        if self.adaptation is not None:
            mass, damping, stiffness, force, tendon_map, *_, nominal = self.adaptation.dynamics(
                q, qd, self.targets.undriven_tensions, with_nominal_mass=True
            )
            return mass, self.adaptation.law_theta[0] * nominal, damping, stiffness, force, tendon_map
        d = self.targets.dynamics(q, qd, self.targets.undriven_tensions)
        return d.M, d.M, d.C + d.D, d.K, d.F, d.B

    def _targets(self, desired: tuple, feedback: np.ndarray):
        """Eq. 20 at the desired state with the feedback ``feedback``: tensions, lengths, τ, saturation."""
        q_d, qd_d, qdd_d = (self.targets.shape.coordinates(x) for x in desired)
        mass, feedback_mass, damping, stiffness, force, tendon_map = self._dynamics(q_d, qd_d)
        # The undriven tendons' pull is known: take it off what the driven ones must produce.
        passive = tendon_map @ self.targets.undriven_tensions
        tau = mass @ qdd_d + feedback_mass @ feedback + damping @ qd_d + stiffness @ q_d - force - passive
        driven = tendon_map[:, self.targets.actuated]
        allocation = self.targets.allocator.allocate(driven, tau, residual_weight=self.angle_weight)
        unbalanced = driven @ allocation.tensions - tau
        # The settled shape deflects by K̂⁻¹ f = K₀⁻¹ f / κ̂ (the springs' rate estimate).
        scale = 1.0 if self.adaptation is None else float(self.adaptation.law_theta[0])
        lengths = self.targets.lengths(q_d, unbalanced / scale)
        return allocation.tensions, lengths, tau, allocation.saturated

    # Quasi-static: no motion asked (rad/s, rad/s²), a still wrist (rad/s) and an error the integral has all
    # but closed (rad): before that the force balance is not yet the rig's, and the estimate would lag.
    HOLD_RATE, HOLD_ACCELERATION, HOLD_ERROR, HOLD_MEASURED_RATE = 1e-3, 1e-2, np.deg2rad(0.3), 0.05

    def _holding(self, desired: tuple, error: np.ndarray, rate: np.ndarray) -> bool:
        return bool(
            np.all(np.abs(desired[1]) < self.HOLD_RATE)
            and np.all(np.abs(desired[2]) < self.HOLD_ACCELERATION)
            and np.all(np.abs(error) < self.HOLD_ERROR)
            and np.all(np.abs(rate) < self.HOLD_MEASURED_RATE)
        )

    def _adapt(self, angles: np.ndarray, applied: np.ndarray, dt: float) -> None:
        """Feed one quasi-static tick to the estimate."""
        q_d = self.targets.shape.coordinates(angles)
        adaptation = self.adaptation
        _, _, _, _, tendon_map, spring_force, weight, nominal_force = adaptation.dynamics(
            q_d, np.zeros_like(q_d), self.targets.undriven_tensions
        )
        # τ is the driven tendons' share; the rig's balance is against the undriven ones' pull as well.
        applied = applied + tendon_map @ self.targets.undriven_tensions
        adaptation.update(applied, spring_force, weight, nominal_force, dt)

    def _take_in(self, angles: np.ndarray, change: np.ndarray) -> None:
        """The estimate in force moved by ``change``: move what it now explains out of the integral."""
        if not np.any(change) or not np.all(self.ki > 0.0):
            return
        q_d = self.targets.shape.coordinates(angles)
        *_, spring_force, weight, _, nominal_mass = self.adaptation.dynamics(
            q_d, np.zeros_like(q_d), self.targets.undriven_tensions, with_nominal_mass=True
        )
        mass = self.adaptation.law_theta[0] * nominal_mass
        # Bumpless: the feedforward grew by [K₀ q, −G] Δθ; the integral's share of M̂ S u shrinks by as much
        # (seen through the angle weight W, where the two compare).
        feedforward = self.angle_weight @ (np.column_stack([spring_force, -weight]) @ change)
        integral_map = self.angle_weight @ mass @ self.targets.shape.matrix
        self.integral = np.clip(
            self.integral - np.linalg.solve(integral_map, feedforward) / self.ki,
            -self.integral_limit,
            self.integral_limit,
        )


class KinematicPIDController:
    """PID on the angles correcting the reference fed to a kinematic (length) model: the paper's Fig. 9."""

    def __init__(
        self,
        model,
        actuated: list[int],
        kp,
        ki,
        kd,
        tension: float,
        max_tension: float,
        integral_limit: float,
    ) -> None:
        self.targets = _TendonTargets(model, actuated, tension, max_tension)
        self.kp, self.ki, self.kd = _gains(kp, "kp"), _gains(ki, "ki"), _gains(kd, "kd")
        if not integral_limit > 0.0:
            raise ValueError(f"integral_limit must be > 0 rad·s, got {integral_limit}")
        self.integral_limit = float(integral_limit)
        self.integral = np.zeros(2)
        self.tension = float(tension)

    def reset(self) -> None:
        self.integral[:] = 0.0

    def step(self, desired: tuple, measured: tuple, dt: float, integrate: bool = True) -> ControlOutput:
        a_d, rate_d, _ = (np.asarray(x, dtype=float) for x in desired)
        a, rate = (np.asarray(x, dtype=float) for x in measured)
        error = a_d - a
        if integrate:
            self.integral = np.clip(
                self.integral + error * max(dt, 0.0), -self.integral_limit, self.integral_limit
            )
        correction = self.kp * error + self.ki * self.integral + self.kd * (rate_d - rate)
        tensions = np.full(len(self.targets.actuated), self.tension)
        lengths = self._lengths(a_d + correction, tensions)
        # Along the desired motion, the correction held (the tensions are constant).
        later, earlier = (
            self._lengths(a_d + d * rate_d + correction, tensions) for d in (RATE_STEP, -RATE_STEP)
        )
        return ControlOutput(
            tensions,
            lengths,
            np.zeros(self.targets.model.n_dof),
            np.zeros(len(tensions), bool),
            tension_rates=np.zeros(len(tensions)),
            length_rates=(later - earlier) / (2.0 * RATE_STEP),
        )

    def _lengths(self, corrected: np.ndarray, tensions: np.ndarray) -> np.ndarray:
        q_c = self.targets.shape.coordinates(corrected)
        return self.targets.lengths(q_c, self.targets.unbalanced_force(q_c, tensions))
