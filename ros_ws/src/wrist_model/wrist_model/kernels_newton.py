"""numba kernel of the θ-method's Newton iterations (``integrators.ImplicitIntegrator``), with the elastic
tendons' discrete-gradient tension (``integrators.ElasticTendons``). Imported only where numba is.
"""

from __future__ import annotations

import numpy as np

from .kernels_arrays import RodArrays, ThetaStep
from .kernels_rod import inverse_dynamics, tendon_lengths
from .kernels_se3 import jit


@jit
def spring_energy(k, limit, e):
    """Energy of a tendon spring of stiffness k (N/m) at stretch e (m), J: 0 when slack, ½ k e² up to the
    tension ``limit`` (N), then growing at ``limit`` per metre (``integrators.ElasticTendons.energy``)."""
    if e <= 0.0:
        return 0.0
    e_s = limit / k
    if e <= e_s:
        return 0.5 * k * e * e
    return 0.5 * limit * e_s + limit * (e - e_s)


@jit
def spring_tension(k, limit, e0, e1):
    """The discrete gradient (V(e1) − V(e0)) / (e1 − e0) of ``spring_energy``, N; its derivative
    min(max(k ē, 0), limit) at the mean stretch when e1 ≈ e0 (``integrators.ElasticTendons``)."""
    if abs(e1 - e0) > 1e-12 * (1.0 + abs(e0)):
        gradient = (spring_energy(k, limit, e1) - spring_energy(k, limit, e0)) / (e1 - e0)
        return min(max(gradient, 0.0), limit)  # (it lies there; round-off aside)
    return min(max(k * 0.5 * (e0 + e1), 0.0), limit)


@jit
def theta_newton(packed_step, packed, g, J):
    """Newton iterations of the θ-method for v_θ, in place (``integrators``): with q_θ = q_n + θh v_θ,

        G(v_θ) = θh [ID(q_θ, v_θ, (v_θ − v_n)/θh) + damping_extra · D (v_θ − v_n)] = 0,
        v_θ ← v_θ − jacobian_inverse · G(v_θ),

    ID the inverse dynamics (``kernels_rod.inverse_dynamics``), th = θh, h the step (s); the step's arrays
    and settings come packed by name (``kernels_arrays.pack_step``), the model's too (``packed``), then the
    g, J workspace. Returns the iterations used (max_iterations + 1 when they did not converge or
    diverged). Tendon t with stiffness[t] > 0 is an elastic one: its tension over the step, the discrete
    gradient of its spring energy between q_n and q_{n+1} = q_n + h v_θ (``spring_tension``), is written
    into ``tensions`` (the others' stay as given)."""
    step = ThetaStep(*packed_step)
    q, qd, v_t, tensions = step.q, step.qd, step.v_t, step.tensions
    stiffness, rest_length, max_tension = step.stiffness, step.rest_length, step.max_tension
    jacobian_inverse, th, h, damping_extra = step.jacobian_inverse, step.th, step.h, step.damping_extra
    tol, max_iterations = step.tol, step.max_iterations
    rod = RodArrays(*packed)
    D, tendons = rod.D, rod.tendons
    n = q.shape[0]
    out, q_t, a = np.zeros(n), np.zeros(n), np.zeros(n)
    n_tendons = tensions.shape[0]
    start_lengths, lengths = np.zeros(n_tendons), np.zeros(n_tendons)
    elastic = False
    for t in range(n_tendons):
        elastic = elastic or stiffness[t] > 0.0
    if elastic:
        tendon_lengths(q, tendons, start_lengths)
    for iteration in range(max_iterations):
        for i in range(n):
            q_t[i] = q[i] + h * v_t[i]  # q_{n+1} first, for the tendon lengths at the step's end
        if elastic:
            tendon_lengths(q_t, tendons, lengths)
            for t in range(n_tendons):
                if stiffness[t] > 0.0:
                    tensions[t] = spring_tension(
                        stiffness[t],
                        max_tension[t],
                        start_lengths[t] - rest_length[t],
                        lengths[t] - rest_length[t],
                    )
        for i in range(n):
            q_t[i] = q[i] + th * v_t[i]
            a[i] = (v_t[i] - qd[i]) / th
        inverse_dynamics(q_t, v_t, a, tensions, packed, g, J, out)
        if damping_extra != 0.0:  # D (v_θ + damping_extra (v_θ − v_n)) in place of D v_θ
            for i in range(n):
                acc = 0.0
                for c in range(n):
                    acc += D[i, c] * (v_t[c] - qd[c])
                out[i] += damping_extra * acc
        biggest, scale = 0.0, 0.0
        for i in range(n):
            delta = 0.0
            for c in range(n):
                delta -= jacobian_inverse[i, c] * out[c]
            delta *= th
            v_t[i] += delta
            biggest = max(biggest, abs(delta))
            scale = max(scale, abs(v_t[i]))
        if not np.isfinite(biggest):
            return max_iterations + 1
        if biggest <= tol * (1.0 + scale):
            return iteration + 1
    return max_iterations + 1
