"""numba building blocks of the kernels: se3's coefficient functions, ad, exp and the tangent operator, small
matrix products, and the Magnus step over one interval of the rod.

Each is the formula of its numpy counterpart (``se3``, ``kinematics``; cited in each docstring), written as
loops that write into arrays the caller owns, so that a kernel's pass over the rod allocates nothing per
interval. The closed forms and series are se3's own coefficient tables (``SERIES_BELOW``, ``EXP_TABLE``, ...),
so both paths evaluate the same ones. Imported only where numba is (``compiled``).
"""

from __future__ import annotations

import numba
import numpy as np

from . import se3

jit = numba.njit(cache=True, fastmath=False, nogil=True)
# The helpers that give a kernel its structure (one call site or two each) are inlined into it by numba: a
# call that passes arrays costs their reference counting, some µs over a pass of the rod. The small ones
# (mv, mm_acc, ad, ...) stay calls, as inlining their many call sites would double the compile time.
helper = numba.njit(cache=True, fastmath=False, nogil=True, inline="always")

# Below 0.2 rad six terms of the series in θ² already reach round-off (the seventh is < 0.04⁶/12! relative),
# so the kernels stop there; from 0.2 rad to se3._SERIES_BELOW they take all of se3's terms.
SHORT_SERIES_BELOW = 0.2
SHORT_SERIES_TERMS = 6


def coefficient_table(table) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One of se3's coefficient tables as ``coefficients`` takes it: (closed, series, powers)."""
    return (np.ascontiguousarray(table.closed), np.ascontiguousarray(table.series), table.powers.copy())


# se3's switch and tables, which numba compiles into the kernels as constants (it treats globals so; the
# digest of ``compiled.KERNEL_SOURCES`` holds se3.py, so that a change there compiles them afresh): passed
# as arguments they would cost nine more arrays to unbox at every call.
SERIES_BELOW = se3._SERIES_BELOW  # rad
EXP_TABLE = coefficient_table(se3._EXP)  # a, b, c of exp(Ω̂)
TAN_TABLE = coefficient_table(se3._TAN)  # t₁..t₄ of the tangent operator T(Ω)
RATE_TABLE = coefficient_table(se3._TAN_RATE)  # t_k'(θ)/θ, for Ṫ


@jit
def coefficients(theta, below, table, out):
    """f_j(θ) of one of se3's coefficient tables into ``out``: f_j = N_j(θ)/θ^p_j from the closed-form atoms
    (1, θ, sin, cos, θ sin, θ cos, θ² sin, θ² cos) at θ ≥ ``below``, the Taylor series in θ² below
    (``se3._CoefficientTable``)."""
    closed, series, powers = table
    n_functions = out.shape[0]
    if theta < below:
        t2 = theta * theta
        terms = SHORT_SERIES_TERMS if theta < SHORT_SERIES_BELOW else series.shape[0]
        for j in range(n_functions):
            acc = 0.0
            for k in range(terms - 1, -1, -1):
                acc = acc * t2 + series[k, j]
            out[j] = acc
    else:
        s, c = np.sin(theta), np.cos(theta)
        atoms = (1.0, theta, s, c, theta * s, theta * c, theta * theta * s, theta * theta * c)
        for j in range(n_functions):
            acc = 0.0
            for a in range(8):
                acc += atoms[a] * closed[a, j]
            out[j] = acc / theta ** powers[j]


@jit
def ad(xi, out):
    """ad_ξ = [[ω̂, 0], [v̂, ω̂]] of ξ = [ω; v] into ``out`` (6×6) (``se3.ad``)."""
    out[:] = 0.0
    w0, w1, w2, v0, v1, v2 = xi[0], xi[1], xi[2], xi[3], xi[4], xi[5]
    for b in range(2):
        o = 3 * b
        out[o + 0, o + 1], out[o + 0, o + 2] = -w2, w1
        out[o + 1, o + 0], out[o + 1, o + 2] = w2, -w0
        out[o + 2, o + 0], out[o + 2, o + 1] = -w1, w0
    out[3, 1], out[3, 2] = -v2, v1
    out[4, 0], out[4, 2] = v2, -v0
    out[5, 0], out[5, 1] = -v1, v0


@jit
def mm_acc(A, B, out, scale):
    """out += scale · A @ B for small matrices, in place (a BLAS call's overhead dominates at 6×6)."""
    rows, inner, cols = A.shape[0], A.shape[1], B.shape[1]
    for i in range(rows):
        for k in range(inner):
            a = A[i, k]
            if a != 0.0:
                a *= scale
                for j in range(cols):
                    out[i, j] += a * B[k, j]


@jit
def mv(A, x, out):
    """out = A @ x."""
    for i in range(A.shape[0]):
        acc = 0.0
        for k in range(A.shape[1]):
            acc += A[i, k] * x[k]
        out[i] = acc


@jit
def exp_step(Omega, coef, G, Ad_inv):
    """exp(Ω̂) into G (4×4) and Ad_{exp(−Ω)} = [[Rᵀ, 0], [−Rᵀ p̂, Rᵀ]] into Ad_inv (6×6), from the exp
    coefficients a, b, c at θ = |ω| (``se3.exp_se3``): R = I + a ω̂ + b ω̂², p = (I + b ω̂ + c ω̂²) v."""
    a, b, c = coef[0], coef[1], coef[2]
    w0, w1, w2, v0, v1, v2 = Omega[0], Omega[1], Omega[2], Omega[3], Omega[4], Omega[5]
    ww = w0 * w0 + w1 * w1 + w2 * w2  # ω̂² = ω ωᵀ − |ω|² I
    W = ((0.0, -w2, w1), (w2, 0.0, -w0), (-w1, w0, 0.0))
    w = (w0, w1, w2)
    v = (v0, v1, v2)
    for r in range(3):
        p_r = 0.0
        for col in range(3):
            W2 = w[r] * w[col] - (ww if r == col else 0.0)
            eye = 1.0 if r == col else 0.0
            G[r, col] = eye + a * W[r][col] + b * W2
            p_r += (eye + b * W[r][col] + c * W2) * v[col]
        G[r, 3] = p_r
    G[3, 0], G[3, 1], G[3, 2], G[3, 3] = 0.0, 0.0, 0.0, 1.0
    p0, p1, p2 = G[0, 3], G[1, 3], G[2, 3]
    P = ((0.0, -p2, p1), (p2, 0.0, -p0), (-p1, p0, 0.0))
    Ad_inv[:] = 0.0
    for r in range(3):
        for col in range(3):
            Rt = G[col, r]
            Ad_inv[r, col] = Rt
            Ad_inv[3 + r, 3 + col] = Rt
            acc = 0.0  # −Rᵀ p̂
            for m in range(3):
                acc += G[m, r] * P[m][col]
            Ad_inv[3 + r, col] = -acc


@helper
def tangent(Omega, t, A, A2, A3, A4, T):
    """T(Ω) = I + Σ_{k=1..4} t_k ad_Ω^k into T, and the powers ad_Ω..ad_Ω⁴ into A..A4, from the tangent
    coefficients ``t`` at θ = |ω| (``se3.tangent_se3_powers``)."""
    ad(Omega, A)
    A2[:] = 0.0
    mm_acc(A, A, A2, 1.0)
    A3[:] = 0.0
    mm_acc(A2, A, A3, 1.0)
    A4[:] = 0.0
    mm_acc(A3, A, A4, 1.0)
    for r in range(6):
        for c in range(6):
            T[r, c] = t[0] * A[r, c] + t[1] * A2[r, c] + t[2] * A3[r, c] + t[3] * A4[r, c]
        T[r, r] += 1.0


@helper
def tangent_dot(A, A2, A3, A4, A_dot, w_wd, t, rate, D2, D3, D4, T_dot):
    """Ṫ along Ω̇ into T_dot (``se3.tangent_se3_dot``), for A_dot = ad_Ω̇ and w_wd = ω·ω̇:

        Ṫ = Σ_k [(t_k'(θ)/θ)(ω·ω̇) ad_Ω^k + t_k d(ad_Ω^k)],  d(ad^k) = d(ad^{k−1}) ad_Ω + ad_Ω^{k−1} ad_Ω̇,

    the d(ad^k) into D2..D4 (d(ad) = ad_Ω̇), ``rate`` the t_k'(θ)/θ."""
    D2[:] = 0.0
    mm_acc(A_dot, A, D2, 1.0)
    mm_acc(A, A_dot, D2, 1.0)
    D3[:] = 0.0
    mm_acc(D2, A, D3, 1.0)
    mm_acc(A2, A_dot, D3, 1.0)
    D4[:] = 0.0
    mm_acc(D3, A, D4, 1.0)
    mm_acc(A3, A_dot, D4, 1.0)
    for r in range(6):
        for c in range(6):
            T_dot[r, c] = (
                w_wd * (rate[0] * A[r, c] + rate[1] * A2[r, c] + rate[2] * A3[r, c] + rate[3] * A4[r, c])
                + t[0] * A_dot[r, c]
                + t[1] * D2[r, c]
                + t[2] * D3[r, c]
                + t[3] * D4[r, c]
            )


@helper
def magnus_interval(hk, magnus_c, Phi_k, xi_star_k, q, Omega, Omega_q, xi1, xi2, ad1, ad2):
    """The 4th-order Magnus exponent of an interval of length hk (m) and its q-derivative (``kinematics``,
    module docstring):

        Ω_k = h/2 (ξ₁ + ξ₂) + c h² ad_ξ₁ ξ₂,   Ω_k,q = h/2 (Φ₁ + Φ₂) + c h² (ad_ξ₁ Φ₂ − ad_ξ₂ Φ₁),

    ξ_i = Φ_i q + ε*_i at the two Zanna points (Phi_k (2, 6, n), xi_star_k (2, 6)), c = magnus_c = √3/12;
    into Omega (6,) and Omega_q (6, n), with the strains and their ad into xi1, xi2, ad1, ad2. Returns
    (c h², θ = |ω_k|) in (m², rad)."""
    c2 = magnus_c * hk * hk
    P1, P2 = Phi_k[0], Phi_k[1]
    mv(P1, q, xi1)
    mv(P2, q, xi2)
    xi1 += xi_star_k[0]
    xi2 += xi_star_k[1]
    ad(xi1, ad1)
    ad(xi2, ad2)
    mv(ad1, xi2, Omega)
    for r in range(6):
        Omega[r] = 0.5 * hk * (xi1[r] + xi2[r]) + c2 * Omega[r]
        for c in range(q.shape[0]):
            Omega_q[r, c] = 0.5 * hk * (P1[r, c] + P2[r, c])
    mm_acc(ad1, P2, Omega_q, c2)
    mm_acc(ad2, P1, Omega_q, -c2)
    return c2, np.sqrt(Omega[0] ** 2 + Omega[1] ** 2 + Omega[2] ** 2)


@helper
def advance(k, Omega, exp_coef, S, g, J, G, Ad_inv, AdJ):
    """Node k+1 from node k: g_{k+1} = g_k exp(Ω̂_k), J_{k+1} = Ad_{exp(−Ω_k)} J_k + S with S = T(Ω_k) Ω_k,q
    (``kinematics``); exp(Ω̂_k), Ad_{exp(−Ω_k)} and Ad_{exp(−Ω_k)} J_k are left in G, Ad_inv and AdJ."""
    exp_step(Omega, exp_coef, G, Ad_inv)
    g[k + 1] = 0.0
    mm_acc(g[k], G, g[k + 1], 1.0)
    AdJ[:] = 0.0
    mm_acc(Ad_inv, J[k], AdJ, 1.0)
    for r in range(6):
        for c in range(J.shape[2]):
            J[k + 1, r, c] = AdJ[r, c] + S[r, c]
