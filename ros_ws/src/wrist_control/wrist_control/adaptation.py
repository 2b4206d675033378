"""Online adaptation of the controller's model to the rig's drift (ROS-free): spring rate and payload.

The paper's own failure cause is springs that lose stiffness with use; a hand that carries a load is the
other thing the model does not know. Both enter the dynamics linearly (wrist_model: K and D are proportional
to the spring rate; M, C and F to each body's mass), so the model the law uses is

    K̂ = κ̂ K₀,  D̂ = κ̂ D₀,   M̂ = M₀ + m̂ (M₁ − M₀),  Ĉ = C₀ + m̂ (C₁ − C₀),  F̂ = F₀ + m̂ (F₁ − F₀)

with index 0 the nominal model (no payload) and 1 the same carrying 1 kg at the hand: κ̂ is the spring rate
as a fraction of the nominal one, m̂ the payload (kg).

Where the wrist holds still at a desired pose q_d (no motion asked, the error small), the generalized force
the law applies, τ = K̂ q_d − F̂(q_d) + M̂ S u (u = K_P e + K_I ∫e, the feedback), is what the rig needs:

    τ ≈ κ K₀ q_d − F₀(q_d) − m G(q_d),   G = F₁ − F₀   (the payload's weight, per kg)

Seen through the angle weight W = A K₀⁻¹ (the tip-angle deflection per unit force, what the tendons can act
on), each such tick is a linear measurement of θ = (κ, m):

    W (τ + F₀(q_d)) = W [K₀ q_d, −G(q_d)] θ

and recursive least squares with forgetting (memory ``memory`` s) estimates θ from them, from a prior
(κ = 1, m = 0) with standard deviations ``prior_std``. The estimate is clipped to a physical range.

The law does not take a new estimate at once: θ_law, the one in force, follows θ through two first-order
lags of ``smoothing`` / 2 s each (critically damped: no overshoot, and it starts with zero slope),

    θ₁ += (θ − θ₁)(1 − e^(−2 dt / T_s)),   θ_law += (θ₁ − θ_law)(1 − e^(−2 dt / T_s)),

because κ̂ also sets how far the springs compress under the tendons (controllers.py: the lengths), and the
first estimates after a motion moved every tendon's length by 8 steps (the nominal rig) to 4.6 mm (the
mismatched one) within one 10 ms tick: a jerk that rang the wrist's ~6 Hz tendon mode. Each tick θ_law
moves, the integral of the law is reduced by what the feedforward now explains (bumpless: τ unchanged).

What the data can tell apart: at one bend angle, K₀ q_d and G point the same way (both flex the wrist
further or less), so κ and m are separated only by the difference between a spring's linear and gravity's
sine-like dependence on the angle; motions to a single amplitude determine one combination of the two,
which is what the feedforward needs there. The covariance says how well each is known.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .recent import RecentDynamics


@dataclass(frozen=True)
class Estimate:
    spring_rate_scale: float  # κ̂: the rig's spring rate over the model's
    payload_mass: float  # m̂ (kg)
    covariance: np.ndarray  # 2×2 of (κ̂, m̂)
    samples: int  # quasi-static ticks used


class ModelAdaptation:
    """RLS estimate of (spring rate scale, payload) from the law's quasi-static force balance."""

    def __init__(
        self,
        nominal_model,
        loaded_model,
        angle_weight: np.ndarray,
        memory: float = 30.0,
        prior_std: tuple[float, float] = (0.3, 0.5),
        measurement_std: float = 0.005,
        scale_range: tuple[float, float] = (0.3, 2.0),
        payload_range: tuple[float, float] = (0.0, 1.0),
        smoothing: float = 0.0,
    ) -> None:
        if not memory > 0.0:
            raise ValueError(f"adaptation memory must be > 0 s, got {memory}")
        if not smoothing >= 0.0:
            raise ValueError(f"adaptation smoothing must be >= 0 s, got {smoothing}")
        self.smoothing = float(smoothing)
        if not (min(prior_std) > 0.0 and measurement_std > 0.0):
            raise ValueError("adaptation prior and measurement standard deviations must be > 0")
        self.nominal, self.loaded = nominal_model, loaded_model
        self._nominal_dynamics, self._loaded_dynamics = (
            RecentDynamics(nominal_model),
            RecentDynamics(loaded_model),
        )
        self.angle_weight = np.asarray(angle_weight, dtype=float)
        self.memory = float(memory)
        self.prior_std = tuple(float(s) for s in prior_std)
        self.measurement_variance = float(measurement_std) ** 2
        self.scale_range, self.payload_range = scale_range, payload_range
        self.reset()

    def reset(self) -> None:
        self.theta = np.array([1.0, 0.0])
        self.covariance = np.diag(np.square(self.prior_std))
        self.samples = 0
        self._following = self.theta.copy()  # θ₁, the first lag's state
        self.law_theta = self.theta.copy()  # θ_law: the estimate the law uses

    # Closer than this to the estimate (in κ̂ and kg), the estimate in force is the estimate.
    FOLLOWED = 1e-9

    def follow(self, dt: float) -> np.ndarray:
        """Advance the estimate in force toward the estimate by ``dt`` s (module docstring); its change."""
        previous = self.law_theta.copy()
        if self.smoothing == 0.0 or np.abs(self.theta - self.law_theta).max() < self.FOLLOWED:
            self._following, self.law_theta = self.theta.copy(), self.theta.copy()
        else:
            step = 1.0 - float(np.exp(-2.0 * max(dt, 0.0) / self.smoothing))
            self._following = self._following + (self.theta - self._following) * step
            self.law_theta = self.law_theta + (self._following - self.law_theta) * step
        return self.law_theta - previous

    def take_over(self, other: ModelAdaptation) -> None:
        """Carry on from ``other``'s state: what it learnt and what it has in force."""
        self.theta, self.covariance, self.samples = other.theta.copy(), other.covariance.copy(), other.samples
        self._following, self.law_theta = other._following.copy(), other.law_theta.copy()

    @property
    def estimate(self) -> Estimate:
        return Estimate(float(self.theta[0]), float(self.theta[1]), self.covariance.copy(), self.samples)

    def dynamics(self, q: np.ndarray, qd: np.ndarray, tensions: np.ndarray, with_nominal_mass: bool = False):
        """(M̂, Ĉ + D̂, K̂, F̂, B, K₀ q, G, F₀) at (q, q̇) under the estimate in force (module docstring), and
        M₀ last if ``with_nominal_mass``."""
        scale, payload = self.law_theta
        nominal = self._nominal_dynamics(q, qd, tensions)
        loaded = self._loaded_dynamics(q, qd, tensions)
        mass = nominal.M + payload * (loaded.M - nominal.M)
        coriolis = nominal.C + payload * (loaded.C - nominal.C)
        weight = loaded.F - nominal.F  # G: generalized force of 1 kg at the hand
        force = nominal.F + payload * weight
        damping = coriolis + scale * nominal.D
        result = (mass, damping, scale * nominal.K, force, nominal.B, nominal.K @ q, weight, nominal.F)
        return (*result, nominal.M) if with_nominal_mass else result

    def update(
        self,
        applied_force: np.ndarray,
        spring_force: np.ndarray,
        weight: np.ndarray,
        nominal_force: np.ndarray,
        dt: float,
    ) -> np.ndarray:
        """One quasi-static tick: τ applied, K₀ q_d, G(q_d), F₀(q_d); returns the change of θ (the estimate,
        not yet the one in force: see :meth:`follow`)."""
        regressor = self.angle_weight @ np.column_stack([spring_force, -weight])  # 2×2
        measurement = self.angle_weight @ (applied_force + nominal_force)
        if not (np.all(np.isfinite(regressor)) and np.all(np.isfinite(measurement))):
            return np.zeros(2)
        forgetting = float(np.exp(-max(dt, 0.0) / self.memory))
        covariance = self.covariance / forgetting
        innovation = regressor @ covariance @ regressor.T + self.measurement_variance * np.eye(2)
        gain = covariance @ regressor.T @ np.linalg.inv(innovation)
        previous = self.theta.copy()
        theta = self.theta + gain @ (measurement - regressor @ self.theta)
        covariance = (np.eye(2) - gain @ regressor) @ covariance
        # Forgetting must not inflate what the data never constrained beyond the prior: cap the eigenvalues.
        values, vectors = np.linalg.eigh(0.5 * (covariance + covariance.T))
        values = np.clip(values, 0.0, max(self.prior_std) ** 2)
        self.covariance = (vectors * values) @ vectors.T
        self.theta = np.array([np.clip(theta[0], *self.scale_range), np.clip(theta[1], *self.payload_range)])
        self.samples += 1
        return self.theta - previous
