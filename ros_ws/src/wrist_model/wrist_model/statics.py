"""Static equilibrium K q = B(q) τ + F(q) (eq. 12 with q̇ = q̈ = 0) by Newton's method with the analytic
Jacobian ∂r/∂q = K − ∂(Bτ)/∂q − ∂F/∂q, and load stepping: the loads are scaled by λ ∈ (0, 1], λ growing
from the last converged state; a failed step is halved. Failure raises ``StaticsConvergenceError``; a solve that
exceeds its time or iteration budget raises ``StaticsBudgetError`` (a subclass), saying how far it got.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from . import se3
from .dynamics import generalized_force


class StaticsConvergenceError(RuntimeError):
    """Newton's method did not reach equilibrium; the message says how far the load stepping got."""


class StaticsBudgetError(StaticsConvergenceError):
    """The solve was stopped at its time or iteration budget; the message says which and how far it got."""


class _Budget:
    """Wall-time and total Newton-iteration budget of one solve (None: unbounded)."""

    def __init__(self, time_budget: float | None, max_total_iterations: int | None) -> None:
        for name, value in (("time_budget", time_budget), ("max_total_iterations", max_total_iterations)):
            if value is not None and not value > 0:
                raise ValueError(f"statics {name} must be > 0 (or None), got {value}")
        self.time_budget, self.max_total_iterations = time_budget, max_total_iterations
        self.start = time.monotonic()
        self.iterations = 0

    def spend(self, reached: float) -> None:
        """Count one Newton iteration; raise StaticsBudgetError once a budget is exhausted."""
        self.iterations += 1
        elapsed = time.monotonic() - self.start
        if self.time_budget is not None and elapsed > self.time_budget:
            what = f"its time budget of {self.time_budget:.3g} s"
        elif self.max_total_iterations is not None and self.iterations > self.max_total_iterations:
            what = f"its budget of {self.max_total_iterations} Newton iterations"
        else:
            return
        raise StaticsBudgetError(
            f"statics stopped at {what}: {self.iterations} Newton iterations in {elapsed:.3g} s had reached "
            f"{reached:.4g} of the load. The load may be near a buckling/snap-through limit."
        )


@dataclass
class StaticsResult:
    q: np.ndarray
    residual_norm: float
    iterations: int  # Newton iterations in total
    load_steps: int  # accepted load increments


def _newton(residual, K, q, load_factor, tol, max_iterations, max_step, budget, reached):
    """Newton iterations at one load factor on ``residual(q, λ, jacobian)`` (r and ∂r/∂q); returns (q,
    residual norm, iterations, converged)."""
    scale = 1.0
    for iteration in range(1, max_iterations + 1):
        budget.spend(reached)
        r, jac = residual(q, load_factor, True)
        if not np.all(np.isfinite(r)) or not np.all(np.isfinite(jac)):
            return q, np.inf, iteration, False
        if iteration == 1:
            scale = max(1.0, float(np.max(np.abs(K @ q))), float(np.max(np.abs(r))))
        try:
            step = np.linalg.solve(jac, -r)
        except np.linalg.LinAlgError:
            return q, np.inf, iteration, False
        biggest = float(np.max(np.abs(step)))
        if biggest > max_step:  # a trust bound keeps a bad first guess from throwing Newton far away
            step *= max_step / biggest
        q = q + step
        norm = float(np.max(np.abs(r)))
        if norm <= tol * scale and biggest <= 1e-9 * (1.0 + float(np.max(np.abs(q)))):
            r, _ = residual(q, load_factor, False)
            return q, float(np.max(np.abs(r))), iteration, True
    r, _ = residual(q, load_factor, False)
    norm = float(np.max(np.abs(r)))
    return q, norm, max_iterations, norm <= tol * scale


def solve_statics(
    model,
    tensions: np.ndarray,
    q0: np.ndarray | None = None,
    tol: float = 1e-10,
    max_iterations: int = 25,
    initial_load_step: float = 1.0,
    min_load_step: float = 1.0 / 1024,
    max_step: float | None = None,
    time_budget: float | None = None,
    max_total_iterations: int | None = None,
    wrenches=(),
) -> StaticsResult:
    """Equilibrium of ``model`` (a RodModel) under ``tensions`` and ``wrenches`` (point wrenches of this
    solve, beyond the model's own) by load-stepped Newton (module docstring).

    ``tol`` bounds the residual relative to max(1, |K q|∞); ``max_step`` bounds each Newton update of q
    (default: one radian of bending over the rod, expressed per unit length). ``time_budget`` (s of wall
    time) and ``max_total_iterations`` (Newton iterations over all load steps) bound the whole solve: past
    either, it raises ``StaticsBudgetError`` (checked before every Newton iteration, so the overrun is at
    most one iteration, well under a millisecond for the wrist).
    """
    budget = _Budget(time_budget, max_total_iterations)

    def residual(q: np.ndarray, load_factor: float, jacobian: bool):
        return model.equilibrium_residual(q, tensions, load_factor, jacobian, wrenches)

    q = np.zeros(model.n_dof) if q0 is None else model.check_q(q0, "q0").copy()
    max_step = max_step if max_step is not None else 1.0 / model.length
    reached, step, total_iterations, accepted = 0.0, float(initial_load_step), 0, 0
    last_norm = np.nan
    while reached < 1.0:
        target = min(1.0, reached + step)
        candidate, norm, iterations, converged = _newton(
            residual, model.K, q, target, tol, max_iterations, max_step, budget, reached
        )
        total_iterations += iterations
        last_norm = norm
        if converged:
            q, reached, accepted = candidate, target, accepted + 1
            step = min(2.0 * step, 1.0)
            continue
        step /= 2.0
        if step < min_load_step:
            raise StaticsConvergenceError(
                f"statics did not converge: Newton failed at load factor {target:.4g} after reaching "
                f"{reached:.4g} of the load (load step {2 * step:.3g} < minimum {min_load_step:.3g}); last "
                f"residual {last_norm:.3g}. The load may exceed a buckling/snap-through limit, or the basis "
                f"may be too poor for it; try a larger order, an initial guess q0 or more load steps."
            )
    return StaticsResult(q, last_norm, total_iterations, accepted)


def equilibrium_residual(
    model, q: np.ndarray, tensions: np.ndarray, load_factor: float, jacobian: bool, pairs
):
    """r(q) = K q − λ (B(q) τ + F(q)) of ``model`` (a built RodModel) at a validated q, F with the point
    wrenches of ``pairs`` (``RodModel.point_wrenches``), and if ``jacobian`` its analytic Jacobian

        ∂r/∂q = K − λ (∂(Bτ)/∂q + ∂F/∂q),  ∂F/∂q = Σ_n (∂J_nᵀ/∂q) W_n + J_nᵀ ∂W_n/∂q,

    with ∂J/∂q_k = J̇ along e_k (``kinematics``), ∂W/∂q of gravity M_n [0; hat(Rᵀg) J_ω] and of the point
    wrenches ``loads.PointWrench.section_wrench_derivative``; (r, None) without it."""
    g, J, dJ = model._poses_and_jacobians(q, np.eye(model.n_dof) if jacobian else None)  # dJ[k] = ∂J/∂q_k
    strain = model.gauss_strain(q)
    B = model.tendon_set.actuation_matrix(strain)
    W, n, massive = model.external_wrenches(g), model.n_dof, model.massive
    F = model._add_point_wrenches(g, J, generalized_force(J[massive], W), pairs)
    residual = model.K @ q - load_factor * (B @ tensions + F)
    if not jacobian:
        return residual, None
    dF = (dJ[:, massive].reshape(n, -1, n).transpose(0, 2, 1) @ W.reshape(-1)).T
    accel_derivative = np.zeros((len(massive), 6, n))
    Rtg = model.gravity @ g[massive, :3, :3]  # Rᵀ g per node
    accel_derivative[:, 3:] = se3.hat3(Rtg) @ J[massive, :3]
    JM = (model.node_inertia @ J[massive]).reshape(-1, n)
    dF += JM.T @ accel_derivative.reshape(-1, n)
    for wrench, node in pairs:
        Wp = wrench.section_wrench(g[node])
        dF += (dJ[:, node].transpose(0, 2, 1) @ Wp).T
        dF += J[node].T @ wrench.section_wrench_derivative(g[node], J[node])
    dB = model.tendon_set.tension_stiffness(strain, tensions) if model.n_tendons else 0.0
    return residual, model.K - load_factor * (dB + dF)
