"""Tendon tension allocation: tendons only pull, and the motors bound how hard.

The computed-torque law asks for a generalised force τ (eq. 20); the tendons must produce it through the
actuation matrix, B(q) T ≈ τ, with T_min ≤ T ≤ T_max (T_min a pretension that keeps every tendon taut,
T_max = motor torque / spool radius). With more tendons than actuated directions the solution is made
unique by a small pull toward the pretension:

    T = argmin ‖W (B T − τ)‖² + λ² ‖T − T_min‖²   subject to   T_min ≤ T ≤ T_max,

a bounded linear least-squares problem, solved by an active set (``bounded_least_squares``: a handful of
tendons, so a few 4×4 solves, not a general solver's set-up at every control tick). λ is tiny relative to
‖W B‖, so when τ is reachable it is met to solver precision; when it is not, the residual is reported.
W (default I) says which residual matters: the controller passes W = A K⁻¹, the static tip-angle error
that a residual generalised force causes, because the tendons cannot produce every strain mode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def bounded_least_squares(
    matrix: np.ndarray,
    target: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    start: tuple[np.ndarray, np.ndarray] | None = None,
    max_iterations: int = 50,
) -> tuple[np.ndarray, np.ndarray]:
    """x = argmin ‖A x − b‖² subject to lower ≤ x ≤ upper, for A of full column rank: a primal active set
    (Lawson & Hanson's method with two-sided bounds, as in Stark & Parker's BVLS).

    Returns (x, bound): bound is −1 / +1 where x is held at its lower / upper bound, 0 where it is free. The
    free variables are solved for with the others at their bounds; a solution outside the box is walked back
    from the last feasible point to the first bound it crosses, which fixes that variable; at a solution
    inside it, the fixed variable whose multiplier (the gradient Aᵀ(A x − b) pointing out of the box) is
    wrong the most is freed. The problem is strictly convex, so where no multiplier is wrong is the unique
    minimum. ``start``, a previous (x, bound), is where the search begins: at a control rate the active set
    rarely changes between ticks, and one solve then confirms it.
    """
    A, b = np.asarray(matrix, dtype=float), np.asarray(target, dtype=float)
    if start is None:
        x = np.clip(np.linalg.lstsq(A, b, rcond=None)[0], lower, upper)
        bound = np.where(x <= lower, -1, np.where(x >= upper, 1, 0))
    else:
        bound = start[1].copy()
        x = np.where(bound < 0, lower, np.where(bound > 0, upper, np.clip(start[0], lower, upper)))
    tolerance = 1e-12 * max(1.0, float(np.max(np.abs(A.T @ b))))
    for _ in range(max_iterations):
        free = bound == 0
        trial = x.copy()
        if free.any():
            trial[free] = np.linalg.lstsq(A[:, free], b - A[:, ~free] @ x[~free], rcond=None)[0]
        below, above = free & (trial < lower), free & (trial > upper)
        if below.any() or above.any():
            # From x toward the trial point, up to the first bound crossed; that variable is then fixed there.
            step = trial - x
            room = np.full(len(x), np.inf)
            room[below] = (lower[below] - x[below]) / step[below]
            room[above] = (upper[above] - x[above]) / step[above]
            blocking = int(np.argmin(room))
            x = np.clip(x + max(0.0, min(1.0, room[blocking])) * step, lower, upper)
            bound[blocking] = -1 if below[blocking] else 1
            x[blocking] = lower[blocking] if below[blocking] else upper[blocking]
            continue
        x = trial
        # A variable held at a bound where −gradient points back into the box should be free.
        gradient = A.T @ (A @ x - b)
        wrong = np.where(bound < 0, -gradient, np.where(bound > 0, gradient, 0.0))
        worst = int(np.argmax(wrong))
        if wrong[worst] <= tolerance:
            return x, bound
        bound[worst] = 0
    # Not seen on the wrist's problems (1-3 iterations); a general solver rather than a wrong answer.
    from scipy.optimize import lsq_linear

    x = lsq_linear(A, b, bounds=(lower, upper), method="bvls", lsq_solver="exact").x
    return x, np.where(x <= lower, -1, np.where(x >= upper, 1, 0))


@dataclass(frozen=True)
class Allocation:
    tensions: np.ndarray  # N, (n_tendons,)
    residual: np.ndarray  # B T − τ, (n_dof,)
    saturated: np.ndarray  # bool per tendon: at T_min or T_max


class TensionAllocator:
    """Bounded allocation of a generalised force to tendon tensions."""

    def __init__(self, minimum: np.ndarray, maximum: np.ndarray, regularisation: float = 1e-4) -> None:
        self.minimum = np.asarray(minimum, dtype=float)
        self.maximum = np.asarray(maximum, dtype=float)
        if self.minimum.shape != self.maximum.shape or self.minimum.ndim != 1:
            raise ValueError(
                "minimum and maximum tensions must be 1-D arrays of the same length (one per tendon)"
            )
        if np.any(self.minimum < 0.0) or np.any(self.maximum <= self.minimum):
            raise ValueError(
                f"need 0 <= T_min < T_max for every tendon, got T_min={self.minimum}, T_max={self.maximum}"
            )
        if regularisation < 0.0:
            raise ValueError(f"regularisation must be >= 0, got {regularisation}")
        self.regularisation = regularisation
        self._last: tuple[np.ndarray, np.ndarray] | None = None  # the previous solution: the next one's start

    def allocate(
        self, actuation: np.ndarray, generalized_force: np.ndarray, residual_weight: np.ndarray | None = None
    ) -> Allocation:
        """Tensions for B = ``actuation`` (n × n_tendons), τ = ``generalized_force`` (n,), W (m × n)."""
        B = np.asarray(actuation, dtype=float)
        tau = np.asarray(generalized_force, dtype=float)
        n_tendons = len(self.minimum)
        if B.shape != (len(tau), n_tendons):
            raise ValueError(f"actuation matrix must be {len(tau)} × {n_tendons}, got {B.shape}")
        W = np.eye(len(tau)) if residual_weight is None else np.asarray(residual_weight, dtype=float)
        if W.ndim != 2 or W.shape[1] != len(tau):
            raise ValueError(f"residual weight must have {len(tau)} columns, got shape {W.shape}")
        WB = W @ B
        weight = self.regularisation * max(np.linalg.norm(WB), 1e-12)
        A = np.vstack([WB, weight * np.eye(n_tendons)])
        b = np.concatenate([W @ tau, weight * self.minimum])
        solution = bounded_least_squares(A, b, self.minimum, self.maximum, start=self._last)
        self._last = solution
        tensions = np.clip(solution[0], self.minimum, self.maximum)
        tolerance = 1e-9 * np.maximum(1.0, self.maximum)
        saturated = (tensions <= self.minimum + tolerance) | (tensions >= self.maximum - tolerance)
        return Allocation(tensions=tensions, residual=B @ tensions - tau, saturated=saturated)
