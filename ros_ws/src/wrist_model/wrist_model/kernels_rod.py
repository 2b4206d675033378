"""numba kernels of a rod model: the kinematics (g, J, J̇ at every node), the dynamics' matrices, the inverse
dynamics and the tendon lengths, in one pass over the intervals each.

The formulas are those of ``kinematics.forward_kinematics``, ``kinematics.jacobian_dot``, ``dynamics``,
``loads`` and ``tendons`` (the equations are in their docstrings), from the building blocks of
``kernels_se3``. Every kernel takes the model's constant arrays as one argument, ``packed``
(``kernels_arrays.pack``), and unpacks it by name on its first line; the arrays a loop reads are taken out
of it before the loop (reading a field of it in a loop costs a reference count each time, some µs over a
pass of the rod). Imported only where numba is.
"""

from __future__ import annotations

import numpy as np

from .kernels_arrays import RodArrays, TendonArrays
from .kernels_se3 import (
    EXP_TABLE,
    RATE_TABLE,
    SERIES_BELOW,
    TAN_TABLE,
    ad,
    advance,
    coefficients,
    helper,
    jit,
    magnus_interval,
    mm_acc,
    mv,
    tangent,
    tangent_dot,
)


@helper
def gravity_in_section(g, node, gravity, r):
    """Component r of Rᵀ g at a node, the gravity acceleration in the section frame
    (``loads.gravity_accelerations``)."""
    return g[node, 0, r] * gravity[0] + g[node, 1, r] * gravity[1] + g[node, 2, r] * gravity[2]


@helper
def gauss_strains(Phi_g, xi_g, q):
    """ε = Φ q + ε* at the Gauss points, (G, 6) (paper eq. 11)."""
    strain = np.zeros((xi_g.shape[0], 6))
    for k in range(xi_g.shape[0]):
        mv(Phi_g[k], q, strain[k])
        strain[k] += xi_g[k]
    return strain


@helper
def tendon_tangent(A, d_prime, strain, u):
    """u = A ε + d′ of a tendon at a Gauss point (A (3, 6), d′ (3,), ε (6,)) into u (3,); returns |u|
    (``tendons.TendonSet.tangents``)."""
    mv(A, strain, u)
    u += d_prime
    return np.sqrt(u[0] ** 2 + u[1] ** 2 + u[2] ** 2)


@helper
def add_tendon_force(A_Phi, u, scale, out):
    """out += scale (A Φ)ᵀ u for a tendon at a Gauss point (A Φ (3, n)): with scale = ∓w/|u|, that point's
    share of ±∂l/∂q = ∓(column t of B) (``tendons.TendonSet.actuation_matrix``)."""
    for r in range(3):
        ur = scale * u[r]
        for i in range(out.shape[0]):
            out[i] += A_Phi[r, i] * ur


@jit
def kinematics(q, directions, packed, g, J, J_dot):
    """g (N, 4, 4), J (N, 6, n) and, for each row q̇ of ``directions`` (m, n), J̇ (m, N, 6, n) along q̇:

        J_k = Ad_{exp(−Ω_k)} J_{k−1} + T Ω_k,q,
        J̇_k = Ad_{exp(−Ω_k)} J̇_{k−1} − ad_{T Ω̇_k} Ad_{exp(−Ω_k)} J_{k−1} + Ṫ Ω_k,q + T Ω̇_k,q,

    with Ω̇_k = Ω_k,q q̇ and Ω̇_k,q = c h² (ad_{Φ₁q̇} Φ₂ − ad_{Φ₂q̇} Φ₁) (``kinematics``, module docstring)."""
    rod = RodArrays(*packed)
    h, magnus_c, Phi_zanna, xi_star_zanna = rod.h, rod.magnus_c, rod.Phi_zanna, rod.xi_star_zanna
    n, m = q.shape[0], directions.shape[0]
    g[0] = np.eye(4)
    J[0] = 0.0
    J_dot[:, 0] = 0.0
    ad1, ad2, A, A_dot = np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6))
    A2, A3, A4, T = np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6))
    D2, D3, D4, T_dot = np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6))
    adx1, adx2, ad_TOd = np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6))
    G, Ad_inv = np.zeros((4, 4)), np.zeros((6, 6))
    Omega_q, S, AdJ = np.zeros((6, n)), np.zeros((6, n)), np.zeros((6, n))
    Oqd, Q = np.zeros((6, n)), np.zeros((6, n))
    xi1, xi2, Omega, Od = np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6)
    TOd, x1, x2 = np.zeros(6), np.zeros(6), np.zeros(6)
    exp_coef, tan_coef, rate_coef = np.zeros(3), np.zeros(4), np.zeros(4)
    for k in range(h.shape[0]):
        c2, theta = magnus_interval(
            h[k], magnus_c, Phi_zanna[k], xi_star_zanna[k], q, Omega, Omega_q, xi1, xi2, ad1, ad2
        )
        coefficients(theta, SERIES_BELOW, TAN_TABLE, tan_coef)
        tangent(Omega, tan_coef, A, A2, A3, A4, T)
        S[:] = 0.0
        mm_acc(T, Omega_q, S, 1.0)
        coefficients(theta, SERIES_BELOW, EXP_TABLE, exp_coef)
        advance(k, Omega, exp_coef, S, g, J, G, Ad_inv, AdJ)
        if m == 0:
            continue
        coefficients(theta, SERIES_BELOW, RATE_TABLE, rate_coef)
        P1, P2 = Phi_zanna[k, 0], Phi_zanna[k, 1]
        for i in range(m):
            qd = directions[i]
            mv(Omega_q, qd, Od)
            mv(P1, qd, x1)
            mv(P2, qd, x2)
            ad(x1, adx1)
            ad(x2, adx2)
            Oqd[:] = 0.0
            mm_acc(adx1, P2, Oqd, c2)
            mm_acc(adx2, P1, Oqd, -c2)
            ad(Od, A_dot)
            w_wd = Omega[0] * Od[0] + Omega[1] * Od[1] + Omega[2] * Od[2]
            tangent_dot(A, A2, A3, A4, A_dot, w_wd, tan_coef, rate_coef, D2, D3, D4, T_dot)
            mv(T, Od, TOd)
            ad(TOd, ad_TOd)
            Q[:] = 0.0
            mm_acc(T_dot, Omega_q, Q, 1.0)
            mm_acc(T, Oqd, Q, 1.0)
            mm_acc(ad_TOd, AdJ, Q, -1.0)
            mm_acc(Ad_inv, J_dot[i, k], Q, 1.0)
            J_dot[i, k + 1] = Q


@jit
def tendon_lengths(q, packed_tendons, out):
    """l = Σ_g w_g |A ε_g + d′| per tendon, m (``tendons.TendonSet.lengths``); ``packed_tendons`` is the
    ``tendons`` of the packed RodArrays."""
    tendons = TendonArrays(*packed_tendons)
    w_g, A_t, d_prime = tendons.w_g, tendons.A_t, tendons.d_prime
    strain = gauss_strains(tendons.Phi_g, tendons.xi_g, q)
    u = np.zeros(3)
    out[:] = 0.0
    for t in range(A_t.shape[0]):
        for k in range(w_g.shape[0]):
            out[t] += w_g[k] * tendon_tangent(A_t[t, k], d_prime[t, k], strain[k], u)


@jit
def assemble(q, qd, packed, g, J, J_dot, M, C, F, B, lengths):
    """g, J and J̇ along q̇ (``kinematics``, into g, J and J_dot (1, N, 6, n)), then the sums of ``dynamics``
    and ``tendons`` over the nodes and Gauss points (F without the point wrenches):

        M = Σ Jᵀ M_n J,  C = Σ Jᵀ (M_n J̇ + coad_η M_n J + M_n ad_η J),  F = Σ Jᵀ M_n [0; Rᵀ g],
        B = −Σ_g w (AΦ)ᵀ u/|u|,  l = Σ_g w |u|,   η = J q̇, coad_η = −ad_ηᵀ."""
    kinematics(q, qd.reshape((1, q.shape[0])), packed, g, J, J_dot)
    rod = RodArrays(*packed)
    n = q.shape[0]
    M[:] = 0.0
    C[:] = 0.0
    F[:] = 0.0
    eta, accel, ad_eta = np.zeros(6), np.zeros(6), np.zeros((6, 6))
    MJ, inner, adJ = np.zeros((6, n)), np.zeros((6, n)), np.zeros((6, n))
    massive, node_inertia, gravity = rod.massive, rod.node_inertia, rod.gravity
    for index in range(massive.shape[0]):
        node = massive[index]
        Jn, Mn = J[node], node_inertia[index]
        mv(Jn, qd, eta)
        ad(eta, ad_eta)
        MJ[:] = 0.0
        mm_acc(Mn, Jn, MJ, 1.0)
        inner[:] = 0.0  # M J̇ + coad_η M J + M ad_η J
        mm_acc(Mn, J_dot[0, node], inner, 1.0)
        for r in range(6):
            for k in range(6):
                a = ad_eta[k, r]
                if a != 0.0:
                    for c in range(n):
                        inner[r, c] -= a * MJ[k, c]
        adJ[:] = 0.0
        mm_acc(ad_eta, Jn, adJ, 1.0)
        mm_acc(Mn, adJ, inner, 1.0)
        for i in range(n):
            for r in range(6):
                jri = Jn[r, i]
                if jri != 0.0:
                    for c in range(n):
                        M[i, c] += jri * MJ[r, c]
                        C[i, c] += jri * inner[r, c]
        for r in range(3):
            accel[r] = 0.0
            accel[3 + r] = gravity_in_section(g, node, gravity, r)
        for r in range(6):
            w = 0.0
            for k in range(3, 6):
                w += Mn[r, k] * accel[k]
            if w != 0.0:
                for i in range(n):
                    F[i] += Jn[r, i] * w
    tendons = TendonArrays(*rod.tendons)
    w_g, A_t, A_Phi, d_prime = tendons.w_g, tendons.A_t, tendons.A_Phi, tendons.d_prime
    strain = gauss_strains(tendons.Phi_g, tendons.xi_g, q)
    u = np.zeros(3)
    for t in range(A_t.shape[0]):
        total = 0.0
        B[:, t] = 0.0
        for k in range(w_g.shape[0]):
            norm = tendon_tangent(A_t[t, k], d_prime[t, k], strain[k], u)
            total += w_g[k] * norm
            add_tendon_force(A_Phi[t, k], u, -w_g[k] / norm, B[:, t])
        lengths[t] = total


@jit
def inverse_dynamics(q, qd, qdd, tensions, packed, g, J, out):
    """out = M q̈ + C q̇ + D q̇ + K q − B τ − F_gravity (eq. 12 without the point wrenches), g and J left in
    g and J, with J̇ q̇ by its vector recursion

        (J̇q̇)_k = Ad_{exp(−Ω_k)} (J̇q̇)_{k−1} − ad_{T Ω̇} (Ad_{exp(−Ω_k)} η_{k−1}) + Ṫ Ω̇ + T Ω̇_q q̇,

    where Ṫ Ω̇ needs only matrix–vector products (d(ad_Ω) Ω̇ = ad_Ω̇ Ω̇ = 0) and Ω̇_q q̇ = 2c h² ad_ξ̇₁ ξ̇₂;
    then out = Σ Jᵀ (M_n (J q̈ + J̇ q̇) + coad_η M_n η − M_n [0; Rᵀ g]) + D q̇ + K q − B τ."""
    rod = RodArrays(*packed)
    h, magnus_c, Phi_zanna, xi_star_zanna = rod.h, rod.magnus_c, rod.Phi_zanna, rod.xi_star_zanna
    n = q.shape[0]
    g[0] = np.eye(4)
    J[0] = 0.0
    Jdv = np.zeros((h.shape[0] + 1, 6))  # J̇ q̇ at the nodes
    ad1, ad2, A, A_dot = np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6))
    P_prev, P_next = np.zeros((6, n)), np.zeros((6, n))
    G, Ad_inv = np.zeros((4, 4)), np.zeros((6, 6))
    Omega_q, S, AdJ = np.zeros((6, n)), np.zeros((6, n)), np.zeros((6, n))
    xi1, xi2, Omega, Od, TOd = np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6)
    x1, x2, y1, y2, y3 = np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6)
    z, tmp, eta_prev, TdOd = np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6)
    a1, a2, a3, b1, b2, b3 = np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6)
    exp_coef, tan_coef, rate_coef = np.zeros(3), np.zeros(4), np.zeros(4)
    for k in range(h.shape[0]):
        c2, theta = magnus_interval(
            h[k], magnus_c, Phi_zanna[k], xi_star_zanna[k], q, Omega, Omega_q, xi1, xi2, ad1, ad2
        )
        coefficients(theta, SERIES_BELOW, EXP_TABLE, exp_coef)
        coefficients(theta, SERIES_BELOW, TAN_TABLE, tan_coef)
        coefficients(theta, SERIES_BELOW, RATE_TABLE, rate_coef)
        ad(Omega, A)
        # S = T Ω_q = Ω_q + Σ_k t_k ad^k Ω_q by a chain of sparse products (T itself is never formed)
        S[:] = Omega_q
        P_prev[:] = Omega_q
        for power in range(4):
            P_next[:] = 0.0
            mm_acc(A, P_prev, P_next, 1.0)
            for r in range(6):
                for c in range(n):
                    S[r, c] += tan_coef[power] * P_next[r, c]
            P_prev[:] = P_next
        advance(k, Omega, exp_coef, S, g, J, G, Ad_inv, AdJ)
        # vector rates
        mv(Omega_q, qd, Od)
        mv(Phi_zanna[k, 0], qd, x1)
        mv(Phi_zanna[k, 1], qd, x2)
        ad(x1, A_dot)
        mv(A_dot, x2, z)
        z *= 2.0 * c2  # Ω̇_q q̇
        w_wd = Omega[0] * Od[0] + Omega[1] * Od[1] + Omega[2] * Od[2]
        ad(Od, A_dot)
        mv(A, Od, y1)
        mv(A, y1, y2)
        mv(A, y2, y3)
        # Ṫ Ω̇ = w·ẇ Σ r_k A^k Ω̇ + t₂ Ȧ A Ω̇ + t₃ (Ȧ A² + A Ȧ A) Ω̇ + t₄ (Ȧ A³ + A Ȧ A² + A² Ȧ A) Ω̇
        mv(A, y3, tmp)  # A⁴ Ω̇
        for r in range(6):
            TdOd[r] = w_wd * (
                rate_coef[0] * y1[r] + rate_coef[1] * y2[r] + rate_coef[2] * y3[r] + rate_coef[3] * tmp[r]
            )
        mv(A_dot, y1, a1)  # Ȧ A Ω̇
        mv(A_dot, y2, a2)  # Ȧ A² Ω̇
        mv(A_dot, y3, a3)  # Ȧ A³ Ω̇
        mv(A, a1, b1)  # A Ȧ A Ω̇
        mv(A, a2, b2)  # A Ȧ A² Ω̇
        mv(A, b1, b3)  # A² Ȧ A Ω̇
        for r in range(6):
            TdOd[r] += (
                tan_coef[1] * a1[r] + tan_coef[2] * (a2[r] + b1[r]) + tan_coef[3] * (a3[r] + b2[r] + b3[r])
            )
        for r in range(6):  # T Ω̇ = Ω̇ + Σ t_k A^k Ω̇ (tmp still A⁴ Ω̇)
            TOd[r] = (
                Od[r] + tan_coef[0] * y1[r] + tan_coef[1] * y2[r] + tan_coef[2] * y3[r] + tan_coef[3] * tmp[r]
            )
        ad(TOd, A_dot)
        mv(J[k], qd, tmp)
        mv(Ad_inv, tmp, eta_prev)  # Ad_{exp(−Ω)} η_{k−1}
        mv(Ad_inv, Jdv[k], tmp)
        for r in range(6):
            Jdv[k + 1, r] = tmp[r] + TdOd[r]
        mv(A_dot, eta_prev, tmp)
        Jdv[k + 1] -= tmp
        a1[:] = z  # T (Ω̇_q q̇) through the same chain
        b1[:] = z
        for power in range(4):
            mv(A, b1, b2)
            for r in range(6):
                b1[r] = b2[r]
                a1[r] += tan_coef[power] * b2[r]
        Jdv[k + 1] += a1
    K, D = rod.K, rod.D
    for i in range(n):
        acc = 0.0
        for c in range(n):
            acc += D[i, c] * qd[c] + K[i, c] * q[c]
        out[i] = acc
    eta, accel, wrench, Meta, ad_eta = np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6), np.zeros((6, 6))
    massive, node_inertia, gravity = rod.massive, rod.node_inertia, rod.gravity
    for index in range(massive.shape[0]):
        node = massive[index]
        Jn, Mn = J[node], node_inertia[index]
        mv(Jn, qd, eta)
        mv(Jn, qdd, accel)
        accel += Jdv[node]
        for r in range(3):  # minus the gravity acceleration [0; Rᵀ g]
            accel[3 + r] -= gravity_in_section(g, node, gravity, r)
        mv(Mn, accel, wrench)
        mv(Mn, eta, Meta)
        ad(eta, ad_eta)
        for r in range(6):
            acc = 0.0
            for m in range(6):
                acc -= ad_eta[m, r] * Meta[m]  # coad_η = −ad_ηᵀ
            wrench[r] += acc
        for i in range(n):
            acc = 0.0
            for r in range(6):
                acc += Jn[r, i] * wrench[r]
            out[i] += acc
    tendons = TendonArrays(*rod.tendons)
    w_g, A_t, A_Phi, d_prime = tendons.w_g, tendons.A_t, tendons.A_Phi, tendons.d_prime
    strain = gauss_strains(tendons.Phi_g, tendons.xi_g, q)
    u = np.zeros(3)
    for t in range(A_t.shape[0]):  # −B τ = + Σ_g w τ (AΦ)ᵀ u/|u|
        for k in range(w_g.shape[0]):
            norm = tendon_tangent(A_t[t, k], d_prime[t, k], strain[k], u)
            add_tendon_force(A_Phi[t, k], u, w_g[k] * tensions[t] / norm, out)
