"""Forward dynamics of the rod: M q̈ = B τ + F − (C + D) q̇ − K q (eq. 12) integrated in time.

Two integrators:

* ``ImplicitIntegrator``: the one-leg θ-method, fixed step, for real-time use (the simulated rig,
  controller evaluation). With v_θ = (1 − θ) v_n + θ v_{n+1}, q_θ = q_n + θ h v_θ and the damping velocity
  v_d = (1 − θ_d) v_n + θ_d v_{n+1} it solves

      G(v_θ) = M(q_θ)(v_θ − v_n) − θ h [B(q_θ) τ(q_θ) + F(q_θ) − C v_θ − D v_d − K q_θ] = 0

  by Newton's method with the Jacobian ∂G/∂v_θ ≈ M + θh C + θ_d h D + (θh)² (∂r/∂q + Σ k_t b_t b_tᵀ)
  (r the statics residual, analytic; the sum over taut elastic tendons, below), kept over steps (modified
  Newton) and refreshed after ``jacobian_every`` steps, when a step needed more than ``slow_iterations``
  iterations, or at once when it fails to converge: only the speed, never the solution, depends on it; then
  q_{n+1} = q_n + h v_θ, v_{n+1} = v_n + (v_θ − v_n)/θ. Newton starts from v_θ − v_n extrapolated from the
  last two steps, and stops when the update is below ``tol`` (relative to 1 + |v|).

  θ = 1/2, the default, is the implicit midpoint rule for everything conservative (elastic, gravity,
  tendon, inertial forces): second order and symplectic, so without damping the energy error stays bounded
  and does not drift (an undamped wrist released from a bend keeps its energy to ~1e-5 over 5 s at a 5 ms
  step). θ > 1/2 damps every mode numerically at first-order cost, and not by little where it matters:
  θ = 0.6 takes 12 % of an undamped wrist's energy per second at a 5 ms step (16 % at 10 ms), a mode-1
  damping ratio of ~4e-3 that no wrist description asked for. So the plant's damping is the physical one,
  D = t_d K from ``model.damping_time``, taken at θ_d = 0.55 of the step (the default): at θ_d = 1/2 the
  stiff, overdamped modes of a Kelvin–Voigt rod ring in the velocities (amplification → −1: −0.96 per 5 ms
  step for the default wrist's stiffest mode, ω ≈ 650 rad/s, ω t_d ≈ 32; with t_d = 0.1 s a 2nd-order strain
  rate still rings at 0.14 /s after 3 s of 10 ms steps), at θ_d = 0.55 it is → −0.82 (gone within ~20
  steps), while the slow
  modes keep their physical damping (mode 1 of the default wrist, 2.3 Hz, ζ ≈ 0.37: decay per 5 ms step
  0.97384 against the exact 0.97374). θ_d = 1 would stop the ringing at once but, being first order,
  misplaces the overdamped modes' slow relaxation (tip-angle errors of 0.6° after tension steps at 5 ms,
  against 0.05° at θ_d = 0.55 and 0.01° at 1/2). Without damping θ_d does nothing.

  Elastic tendons (``ElasticTendons``, the plant's tendons driven by motors): tendon t with stiffness
  k_t > 0 carries τ_t = min(max(k_t (l_t(q) − l0_t), 0), τmax_t); over a step it carries the discrete
  gradient of its spring energy between l_t(q_n) and l_t(q_{n+1}), inside the Newton iterations
  (implicitly, with the tendon stiffness k_t b_t b_tᵀ, b_t = −∂l_t/∂q, in the Jacobian). The stiffest
  springs of the rig (4 tendons at 3 kN/m outweigh the spring stack in bending) taken at the start of the
  step instead would lag by a step and feed energy in: an undamped wrist on its tendons diverged within
  0.2 s, and the damped default one lost a fifth of its physical damping at 5 ms.

* ``simulate``: scipy's ``solve_ivp`` (Radau by default) on the first-order system with the same analytic
  Jacobian blocks, for accurate offline runs with error control.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from . import compiled, kernels_arrays

Tensions = Callable[[float], np.ndarray] | np.ndarray | list | tuple | None


def _tension_function(model, tensions: Tensions) -> Callable[[float], np.ndarray]:
    if callable(tensions):
        return lambda t: model.check_tensions(tensions(t))
    fixed = model.check_tensions(tensions)
    return lambda t: fixed


class IntegrationError(RuntimeError):
    """The implicit step did not converge (the step is too large for the motion, or the state blew up)."""


@dataclass(frozen=True)
class ElasticTendons:
    """Tendons that are springs: tendon t with ``stiffness[t]`` k_t > 0 (N/m) carries
    τ_t = min(max(k_t e_t, 0), max_tension[t]) at the stretch e_t = l_t(q) − rest_length[t]; a tendon with
    k_t = 0 carries the tension given to ``ImplicitIntegrator.step``.

    That law is the derivative of the spring energy V(e) (``energy``: 0 slack, ½ k e² taut, growing at
    max_tension per metre beyond, where a stalled motor gives way). Over a step the integrator applies the
    discrete gradient (V(e_{n+1}) − V(e_n)) / (e_{n+1} − e_n) (``step_tensions``): the tendon's energy
    changes by exactly its tension times the change of its length, also when it goes slack or taut within
    the step (the tension at the midpoint would not: a kink there makes the midpoint rule gain or lose a few
    % of the swing's energy at each slackening)."""

    stiffness: np.ndarray  # N/m per tendon, 0 = not elastic
    rest_length: np.ndarray  # m per tendon: the length at which it goes slack
    max_tension: np.ndarray  # N per tendon: where it saturates (a stalled motor)

    def tensions(self, lengths: np.ndarray, given: np.ndarray) -> np.ndarray:
        """The tension law at the tendon ``lengths``; ``given`` for the tendons that are not elastic."""
        elastic = self.stiffness > 0.0
        law = np.clip(self.stiffness * (lengths - self.rest_length), 0.0, self.max_tension)
        return np.where(elastic, law, given)

    def energies(self, lengths: np.ndarray) -> np.ndarray:
        """V_t(e_t) (J) per tendon, 0 for the ones that are not elastic."""
        elastic = self.stiffness > 0.0
        k = np.where(elastic, self.stiffness, 1.0)
        e = np.where(elastic, np.asarray(lengths, dtype=float) - self.rest_length, 0.0)
        e_s = self.max_tension / k
        taut = 0.5 * k * np.minimum(e, e_s) ** 2 + self.max_tension * np.maximum(e - e_s, 0.0)
        return np.where(e > 0.0, taut, 0.0)

    def energy(self, lengths: np.ndarray) -> float:
        """Σ V_t(e_t) (J) over the elastic tendons."""
        return float(np.sum(self.energies(lengths)))

    def step_tensions(self, start: np.ndarray, end: np.ndarray, given: np.ndarray) -> np.ndarray:
        """The discrete-gradient tensions between the tendon lengths ``start`` and ``end`` of a step."""
        de = np.asarray(end, dtype=float) - np.asarray(start, dtype=float)
        mean = 0.5 * (np.asarray(start) + np.asarray(end)) - self.rest_length
        apart = np.abs(de) > 1e-12 * (1.0 + np.abs(np.asarray(start) - self.rest_length))
        gradient = (self.energies(end) - self.energies(start)) / np.where(apart, de, 1.0)
        law = np.clip(np.where(apart, gradient, self.stiffness * mean), 0.0, self.max_tension)
        return np.where(self.stiffness > 0.0, law, given)

    def taut_stiffness(self, lengths: np.ndarray) -> np.ndarray:
        """dτ/dl per tendon: k_t where the tendon is elastic, taut and below its saturation, else 0."""
        law = self.stiffness * (lengths - self.rest_length)
        return np.where((self.stiffness > 0.0) & (law > 0.0) & (law < self.max_tension), self.stiffness, 0.0)


class ImplicitIntegrator:
    """Fixed-step one-leg θ-method integrator of a ``RodModel`` (module docstring)."""

    def __init__(
        self,
        model,
        dt: float = 0.005,
        theta: float = 0.5,
        tol: float = 1e-5,
        max_iterations: int = 8,
        jacobian_every: int = 100,
        slow_iterations: int = 3,
        theta_damping: float = 0.55,
    ) -> None:
        if not (np.isfinite(dt) and dt > 0.0):
            raise ValueError(f"integrator step dt must be > 0 s, got {dt}")
        if not 0.5 <= theta <= 1.0:
            raise ValueError(f"integrator theta must lie in [0.5, 1] (A-stable), got {theta}")
        if not 0.5 <= theta_damping <= 1.0:
            raise ValueError(f"integrator theta_damping must lie in [0.5, 1], got {theta_damping}")
        self.theta = float(theta)
        self.theta_damping = float(theta_damping)
        self.last_tensions = None  # the tensions at q_θ of the last step (elastic tendons included)
        self.jacobian_every = max(1, int(jacobian_every))
        self.slow_iterations = int(slow_iterations)
        self._slow = False  # the last step needed more than slow_iterations iterations
        self._jacobian = None
        self._jacobian_key = None
        self._jacobian_age = 0
        self._last_increment = None  # v_θ − v_n of the previous step
        self._previous_increment = None  # and of the one before: a linear extrapolation predicts the next
        self.model = model
        self._workspace = None  # this integrator's own (``workspace.Workspace``): the model is shared
        self.dt = float(dt)
        self.tol = tol
        self.max_iterations = max_iterations

    def use_model(self, model) -> None:
        """Go on integrating ``model`` (the same rod carrying other loads, e.g. ``WristModel.with_payload``);
        the Jacobian kept for the other one is dropped, so the next step makes a fresh one."""
        self.model, self._jacobian = model, None

    def step(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        tensions,
        dt: float | None = None,
        elastic: ElasticTendons | None = None,
    ):
        """One step of length ``dt`` (default ``self.dt``) with constant ``tensions`` (those of the
        ``elastic`` tendons, if any, follow q instead); returns (q, q̇)."""
        model, h = self.model, self.dt if dt is None else float(dt)
        return self._advance(
            model.check_q(q), model.check_q(qd, "qd"), model.check_tensions(tensions), h, elastic
        )

    def _advance(self, q: np.ndarray, qd: np.ndarray, tensions: np.ndarray, h: float, elastic=None):
        """``step`` for validated inputs."""
        fresh = (
            self._jacobian is None
            or self._jacobian_key != h
            or self._jacobian_age >= self.jacobian_every
            or self._slow
        )
        result = self._solve(q, qd, tensions, h, fresh, elastic)
        if result is None and not fresh:  # the kept Jacobian was too stale: retry with a fresh one
            result = self._solve(q, qd, tensions, h, True, elastic)
        if result is None:
            raise IntegrationError(
                f"implicit step of {h} s did not converge in {self.max_iterations} iterations; "
                "use a smaller step"
            )
        self._jacobian_age += 1
        return result

    def _solve(self, q, qd, tensions, h, fresh, elastic=None):
        """Newton iterations for v_θ; None when they do not converge (or diverge)."""
        model, th = self.model, self.theta * h
        damping_extra = self.theta_damping / self.theta - 1.0  # D v_d = D (v_θ + extra (v_θ − v_n))
        v_t = qd + self._predicted_increment(qd)
        n_tendons = len(tensions)
        if elastic is None:
            stiffness = rest_length = limit = np.zeros(n_tendons)
        else:
            stiffness = np.ascontiguousarray(elastic.stiffness, dtype=float)
            rest_length = np.ascontiguousarray(elastic.rest_length, dtype=float)
            limit = np.ascontiguousarray(elastic.max_tension, dtype=float)
        compiled_path = model.compiled_now() and not model.wrenches
        start_lengths = None if elastic is None or (compiled_path and not fresh) else model.tendon_lengths(q)
        if fresh:
            q_t = q + th * v_t
            applied = tensions
            if elastic is not None:
                lengths = model.tendon_lengths(q_t)
                applied = elastic.step_tensions(start_lengths, model.tendon_lengths(q + h * v_t), tensions)
            dyn = model.dynamics(q_t, v_t, applied)
            _, dr_dq = model.equilibrium_residual(q_t, applied)
            if elastic is not None:  # the tendons' own stiffness: k_t b_t b_tᵀ for the taut ones
                dr_dq = dr_dq + (dyn.B * elastic.taut_stiffness(lengths)) @ dyn.B.T
            self._jacobian = np.linalg.inv(
                dyn.M + th * dyn.C + self.theta_damping * h * dyn.D + th * th * dr_dq
            )
            self._jacobian_key, self._jacobian_age = h, 0
        if compiled_path:  # the whole iteration in the compiled kernel
            applied = tensions.copy()
            step = kernels_arrays.pack_step(
                q=q,
                qd=qd,
                v_t=v_t,
                tensions=applied,
                stiffness=stiffness,
                rest_length=rest_length,
                max_tension=limit,
                jacobian_inverse=self._jacobian,
                th=th,
                h=h,
                damping_extra=damping_extra,
                tol=self.tol,
                max_iterations=self.max_iterations,
            )
            workspace = self._workspace_for(model)
            iterations = compiled.theta_newton(step, model.kernel_arrays, workspace.g, workspace.J)
            if iterations > self.max_iterations:
                return None
            self._slow = iterations > self.slow_iterations
            self._remember(v_t - qd)
            self.last_tensions = applied
            return q + h * v_t, qd + (v_t - qd) / self.theta
        for iteration in range(self.max_iterations):
            q_t = q + th * v_t
            if elastic is not None:
                applied = elastic.step_tensions(start_lengths, model.tendon_lengths(q + h * v_t), tensions)
            else:
                applied = tensions
            # G = M (v_θ − v_n) − θh [Bτ + F − C v_θ − D v_d − K q_θ]
            #   = θh · ID(q_θ, v_θ, (v_θ − v_n)/θh) + θh · extra · D (v_θ − v_n)
            G = th * model.inverse_dynamics_unchecked(
                q_t, v_t, (v_t - qd) / th, applied, self._workspace_for(model)
            )
            if damping_extra:
                G = G + th * damping_extra * (model.D @ (v_t - qd))
            delta = -self._jacobian @ G
            v_t = v_t + delta
            if not np.all(np.isfinite(v_t)):
                return None
            if np.max(np.abs(delta)) <= self.tol * (1.0 + np.max(np.abs(v_t))):
                self._slow = iteration + 1 > self.slow_iterations
                self._remember(v_t - qd)
                self.last_tensions = applied
                return q + h * v_t, qd + (v_t - qd) / self.theta
        return None

    def _workspace_for(self, model):
        """This integrator's workspace, made (again) when it does not fit the model (built, or changed)."""
        if self._workspace is None or not self._workspace.fits(model):
            self._workspace = model.workspace()
        return self._workspace

    def _predicted_increment(self, qd: np.ndarray) -> np.ndarray:
        last, previous = self._last_increment, self._previous_increment
        if last is None or last.shape != qd.shape:
            return np.zeros_like(qd)
        if previous is None:
            return last.copy()
        return 2.0 * last - previous

    def _remember(self, increment: np.ndarray) -> None:
        self._previous_increment, self._last_increment = self._last_increment, increment

    def run(self, q0, qd0, duration: float, tensions: Tensions = None):
        """Integrate over ``duration`` s with tensions constant or a callable of t (held at each midpoint).

        Returns (t, q, q̇) arrays of the steps, including the initial state.
        """
        tension_at = _tension_function(self.model, tensions)
        n_steps = int(np.ceil(duration / self.dt - 1e-9))
        q, qd = self.model.check_q(q0, "q0").copy(), self.model.check_q(qd0, "qd0").copy()
        times, qs, qds = [0.0], [q], [qd]
        for k in range(n_steps):
            q, qd = self._advance(q, qd, tension_at((k + 0.5) * self.dt), self.dt)
            times.append((k + 1) * self.dt)
            qs.append(q)
            qds.append(qd)
        return np.array(times), np.array(qs), np.array(qds)


@dataclass
class Trajectory:
    t: np.ndarray  # (m,) s
    q: np.ndarray  # (m, n)
    qd: np.ndarray  # (m, n)
    n_rhs: int  # right-hand-side evaluations


def simulate(
    model,
    duration: float,
    q0=None,
    qd0=None,
    tensions: Tensions = None,
    method: str = "Radau",
    rtol: float = 1e-6,
    atol: float = 1e-9,
    t_eval=None,
) -> Trajectory:
    """Integrate eq. 12 with ``scipy.integrate.solve_ivp`` (Radau/BDF get the analytic Jacobian blocks

        ∂q̈/∂q ≈ −M⁻¹ ∂r/∂q,  ∂q̈/∂q̇ ≈ −M⁻¹ (C + D),

    which neglect the derivatives of M and C: enough for the Newton iterations of an implicit method)."""
    n = model.n_dof
    q0 = np.zeros(n) if q0 is None else model.check_q(q0, "q0")
    qd0 = np.zeros(n) if qd0 is None else model.check_q(qd0, "qd0")
    tension_at = _tension_function(model, tensions)
    count = [0]

    def rhs(t, x):
        count[0] += 1
        q, qd = x[:n], x[n:]
        dyn = model.dynamics(q, qd, tension_at(t))
        return np.concatenate([qd, dyn.acceleration(q, qd)])

    def jac(t, x):
        q, qd = x[:n], x[n:]
        tau = tension_at(t)
        dyn = model.dynamics(q, qd, tau)
        _, dr_dq = model.equilibrium_residual(q, tau)
        out = np.zeros((2 * n, 2 * n))
        out[:n, n:] = np.eye(n)
        out[n:, :n] = -np.linalg.solve(dyn.M, dr_dq)
        out[n:, n:] = -np.linalg.solve(dyn.M, dyn.C + dyn.D)
        return out

    implicit = method in ("Radau", "BDF", "LSODA")
    solution = solve_ivp(
        rhs,
        (0.0, float(duration)),
        np.concatenate([q0, qd0]),
        method=method,
        rtol=rtol,
        atol=atol,
        t_eval=t_eval,
        **({"jac": jac} if implicit else {}),
    )
    if not solution.success:
        raise RuntimeError(f"forward dynamics failed ({method}): {solution.message}")
    return Trajectory(solution.t, solution.y[:n].T, solution.y[n:].T, count[0])
