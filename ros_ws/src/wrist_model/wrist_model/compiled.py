"""Compiled (numba) evaluation of the hot paths: g, J and J̇ at every node in one pass, M, C, F, B, the
inverse dynamics, the θ-method's Newton iterations and the tendon lengths.

The same formulas as ``kinematics.forward_kinematics``, ``kinematics.jacobian_dot``, ``dynamics`` and
``tendons`` (see there for the equations), written as loops over the intervals so that the sequential
recursion costs no Python overhead; the coefficient tables of ``se3`` are passed in, so both paths share the
closed forms and series. numba is an optional dependency; the numpy functions remain the reference and the
fallback, and the tests check that both agree.

**One numerics path per process.** ``path()`` is "numba" or "numpy", decided once, before the process's
first model evaluation (``RodModel`` asks for it when it is first built), and never changed afterwards:

* ``WRIST_MODEL_COMPILED=0`` in the environment: "numpy" (numba is then not even imported);
* numba not importable: "numpy";
* otherwise every kernel is loaded from numba's on-disk cache, or compiled into it, for the argument types
  the models use (``exercise_kernels``), synchronously in the calling thread: "numba" if that works; if it
  raises, one warning naming the error is logged and the process uses "numpy" for its whole life.

``make setup`` fills the cache (``python -m wrist_model.warm_kernels``), so that in a node this costs the
cache load (about a second) instead of a compilation (tens of seconds; more on a busy machine).
"""

from __future__ import annotations

import logging
import os
import threading
import time
from dataclasses import dataclass

import numpy as np

logger = logging.getLogger(__name__)

# WRIST_MODEL_COMPILED=0 keeps numba out of the process entirely.
DISABLED = os.environ.get("WRIST_MODEL_COMPILED", "1") == "0"
numba = None
_import_error = ""
if not DISABLED:
    try:
        import numba
    except ImportError as error:  # pragma: no cover - exercised where numba is not installed
        _import_error = f"{type(error).__name__}: {error}"

# The kernels exist (numba imported); whether the process uses them is ``path()``.
AVAILABLE = numba is not None
KERNELS = ("kinematics", "assemble", "inverse_dynamics", "theta_newton", "tendon_lengths")


@dataclass(frozen=True)
class Decision:
    """How the process's numerics path was decided."""

    path: str  # "numba" or "numpy"
    reason: str  # why, in a few words (for logs)
    seconds: float = 0.0  # time spent loading or compiling the kernels
    loaded: int = 0  # kernel specialisations loaded from the on-disk cache
    compiled: int = 0  # kernel specialisations compiled (and written to the cache)
    cache_path: str = ""  # where numba keeps the cache of this module


_decision: Decision | None = None
_decision_lock = threading.Lock()


def path() -> str:
    """The process's numerics path, "numba" or "numpy": decided at the first call, fixed afterwards."""
    return decision().path


def decision() -> Decision:
    """The process's ``Decision`` (made at the first call, in the calling thread; see the module docstring)."""
    global _decision
    if _decision is None:
        with _decision_lock:
            if _decision is None:
                _decision = _decide()
    return _decision


def describe() -> str:
    """The path in force and why, in a few words, for a node's start-up log."""
    d = decision()
    if d.path == "numba":
        return f"numba ({d.reason} in {d.seconds:.1f} s)"
    return f"numpy ({d.reason})"


def _decide() -> Decision:
    if DISABLED:
        return Decision("numpy", "WRIST_MODEL_COMPILED=0")
    if not AVAILABLE:
        return Decision("numpy", f"numba is not importable: {_import_error}")
    started = time.perf_counter()
    try:
        exercise_kernels()
    # Whatever numba, LLVM or its cache raise while compiling or loading must not take the model down:
    # the numpy path gives the same results. It is said once, loudly, and the whole process stays on numpy.
    except Exception as error:
        logger.warning(
            "wrist_model: the numba kernels failed to compile, so this process uses the numpy path: %s: %s",
            type(error).__name__,
            error,
        )
        logger.debug("wrist_model: the kernels' compile failure", exc_info=True)
        reason = f"the numba kernels failed to compile: {type(error).__name__}"
        return Decision("numpy", reason, time.perf_counter() - started)
    seconds = time.perf_counter() - started
    stats = [globals()[name].stats for name in KERNELS]
    loaded = sum(sum(s.cache_hits.values()) for s in stats)
    compiled = sum(sum(s.cache_misses.values()) for s in stats)
    cache_path = stats[0].cache_path
    how = "compiled" if compiled else "loaded from the on-disk cache"
    logger.info("wrist_model: numba kernels %s in %.1f s (%s)", how, seconds, cache_path)
    return Decision("numba", f"kernels {how}", seconds, loaded, compiled, cache_path)


def exercise_kernels() -> None:
    """Call every kernel once through ``RodModel`` with a small rod, so that each is compiled (or loaded
    from the cache) for the argument types the models pass. Raises what numba raises."""
    from .integrators import ImplicitIntegrator
    from .rod import RodModel

    rod = RodModel(
        length=0.1,
        EI=0.1,
        GJ=0.1,
        EA=10.0,
        GA=10.0,
        rho_A=0.1,
        rho_J=1e-5,
        strains=("kx", "ky", "nz"),
        order=1,
        damping_time=0.01,
    )
    rod.use_compiled = True  # this rod goes through the kernels without asking path() (being decided)
    rod.add_tendon((0.01, 0.0))
    rod.add_body(1.0, 0.1, (1e-4, 1e-4, 1e-4), (0.0, 0.0, 0.01))
    q = np.full(rod.n_dof, 0.1)
    rod.dynamics(q, q, [1.0])  # kinematics (one rate direction), assemble
    rod.equilibrium_residual(q, np.array([1.0]))  # kinematics (n_dof directions)
    rod.inverse_dynamics(q, q, q, [1.0])  # inverse_dynamics
    rod.tendon_lengths(q)  # tendon_lengths
    ImplicitIntegrator(rod, 0.01).step(q, q, [1.0])  # theta_newton


if AVAILABLE:
    _jit = numba.njit(cache=True, fastmath=False, nogil=True)

    @_jit
    def _mm(A, B):
        """A @ B for small matrices without a BLAS call (its overhead dominates at 6×6)."""
        rows, inner, cols = A.shape[0], A.shape[1], B.shape[1]
        out = np.zeros((rows, cols))
        for i in range(rows):
            for k in range(inner):
                a = A[i, k]
                if a != 0.0:
                    for j in range(cols):
                        out[i, j] += a * B[k, j]
        return out

    @_jit
    def _mv(A, x):
        rows, inner = A.shape[0], A.shape[1]
        out = np.zeros(rows)
        for i in range(rows):
            acc = 0.0
            for k in range(inner):
                acc += A[i, k] * x[k]
            out[i] = acc
        return out

    @_jit
    def _coefficients(theta, below, closed, series, powers, out):
        n_functions = out.shape[0]
        if theta < below:
            t2 = theta * theta
            # below 0.2 rad six terms already reach round-off (the seventh is < 0.04^6/12! relative)
            terms = 6 if theta < 0.2 else series.shape[0]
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

    @_jit
    def _ad(xi, out):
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

    @_jit
    def _step(Omega, coef, G, Ad_inv):
        """exp(Ω̂) into G (4×4) and Ad_{exp(−Ω)} into Ad_inv (6×6), without temporaries."""
        a, b, c = coef[0], coef[1], coef[2]
        w0, w1, w2, v0, v1, v2 = Omega[0], Omega[1], Omega[2], Omega[3], Omega[4], Omega[5]
        # ω̂² = ω ωᵀ − |ω|² I
        ww = w0 * w0 + w1 * w1 + w2 * w2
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
        for r in range(6):
            for col in range(6):
                Ad_inv[r, col] = 0.0
        for r in range(3):
            for col in range(3):
                Rt = G[col, r]
                Ad_inv[r, col] = Rt
                Ad_inv[3 + r, 3 + col] = Rt
                acc = 0.0  # −Rᵀ p̂
                for m in range(3):
                    acc += G[m, r] * P[m][col]
                Ad_inv[3 + r, col] = -acc

    @_jit
    def _mm_acc(A, B, out, scale):
        """out += scale · A @ B (small matrices, in place, no BLAS)."""
        rows, inner, cols = A.shape[0], A.shape[1], B.shape[1]
        for i in range(rows):
            for k in range(inner):
                a = A[i, k]
                if a != 0.0:
                    a *= scale
                    for j in range(cols):
                        out[i, j] += a * B[k, j]

    @_jit
    def _mv_to(A, x, out):
        for i in range(A.shape[0]):
            acc = 0.0
            for k in range(A.shape[1]):
                acc += A[i, k] * x[k]
            out[i] = acc

    @_jit
    def kinematics(q, directions, h, Phi_zanna, xi_star_zanna, magnus_c, below, tables, g, J, J_dot):
        """Fill g (N,4,4), J (N,6,n) and, for each row of ``directions`` (m,n), J̇ (m,N,6,n)."""
        (
            exp_closed,
            exp_series,
            exp_powers,
            tan_closed,
            tan_series,
            tan_powers,
            rate_closed,
            rate_series,
            rate_powers,
        ) = tables
        n_intervals = h.shape[0]
        n = q.shape[0]
        m = directions.shape[0]
        g[0] = np.eye(4)
        J[0] = 0.0
        J_dot[:, 0] = 0.0
        ad1, ad2, A, Ad_dot = np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6))
        A2, A3, A4, T = np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6))
        D2, D3, D4, T_dot = np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6))
        adx1, adx2, ad_TOd = np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6))
        G, Ad_inv = np.zeros((4, 4)), np.zeros((6, 6))
        Omega_q, S, AdJ = np.zeros((6, n)), np.zeros((6, n)), np.zeros((6, n))
        Oqd, Q = np.zeros((6, n)), np.zeros((6, n))
        xi1, xi2, Omega, Od, TOd = np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6)
        x1, x2 = np.zeros(6), np.zeros(6)
        exp_coef, tan_coef, rate_coef = np.zeros(3), np.zeros(4), np.zeros(4)
        for k in range(n_intervals):
            hk = h[k]
            c2 = magnus_c * hk * hk
            P1, P2 = Phi_zanna[k, 0], Phi_zanna[k, 1]
            _mv_to(P1, q, xi1)
            _mv_to(P2, q, xi2)
            xi1 += xi_star_zanna[k, 0]
            xi2 += xi_star_zanna[k, 1]
            _ad(xi1, ad1)
            _ad(xi2, ad2)
            _mv_to(ad1, xi2, Omega)
            for r in range(6):
                Omega[r] = 0.5 * hk * (xi1[r] + xi2[r]) + c2 * Omega[r]
                for c in range(n):
                    Omega_q[r, c] = 0.5 * hk * (P1[r, c] + P2[r, c])
            _mm_acc(ad1, P2, Omega_q, c2)
            _mm_acc(ad2, P1, Omega_q, -c2)
            theta = np.sqrt(Omega[0] ** 2 + Omega[1] ** 2 + Omega[2] ** 2)
            _coefficients(theta, below, exp_closed, exp_series, exp_powers, exp_coef)
            _coefficients(theta, below, tan_closed, tan_series, tan_powers, tan_coef)
            _ad(Omega, A)
            A2[:] = 0.0
            _mm_acc(A, A, A2, 1.0)
            A3[:] = 0.0
            _mm_acc(A2, A, A3, 1.0)
            A4[:] = 0.0
            _mm_acc(A3, A, A4, 1.0)
            for r in range(6):
                for c in range(6):
                    T[r, c] = (
                        tan_coef[0] * A[r, c]
                        + tan_coef[1] * A2[r, c]
                        + tan_coef[2] * A3[r, c]
                        + tan_coef[3] * A4[r, c]
                    )
                T[r, r] += 1.0
            S[:] = 0.0
            _mm_acc(T, Omega_q, S, 1.0)
            _step(Omega, exp_coef, G, Ad_inv)
            g[k + 1] = 0.0
            _mm_acc(g[k], G, g[k + 1], 1.0)
            AdJ[:] = 0.0
            _mm_acc(Ad_inv, J[k], AdJ, 1.0)
            J[k + 1] = AdJ + S
            if m == 0:
                continue
            _coefficients(theta, below, rate_closed, rate_series, rate_powers, rate_coef)
            for i in range(m):
                qd = directions[i]
                _mv_to(Omega_q, qd, Od)
                _mv_to(P1, qd, x1)
                _mv_to(P2, qd, x2)
                _ad(x1, adx1)
                _ad(x2, adx2)
                Oqd[:] = 0.0
                _mm_acc(adx1, P2, Oqd, c2)
                _mm_acc(adx2, P1, Oqd, -c2)
                w_wd = Omega[0] * Od[0] + Omega[1] * Od[1] + Omega[2] * Od[2]
                _ad(Od, Ad_dot)
                D2[:] = 0.0
                _mm_acc(Ad_dot, A, D2, 1.0)
                _mm_acc(A, Ad_dot, D2, 1.0)
                D3[:] = 0.0
                _mm_acc(D2, A, D3, 1.0)
                _mm_acc(A2, Ad_dot, D3, 1.0)
                D4[:] = 0.0
                _mm_acc(D3, A, D4, 1.0)
                _mm_acc(A3, Ad_dot, D4, 1.0)
                for r in range(6):
                    for c in range(6):
                        T_dot[r, c] = (
                            w_wd
                            * (
                                rate_coef[0] * A[r, c]
                                + rate_coef[1] * A2[r, c]
                                + rate_coef[2] * A3[r, c]
                                + rate_coef[3] * A4[r, c]
                            )
                            + tan_coef[0] * Ad_dot[r, c]
                            + tan_coef[1] * D2[r, c]
                            + tan_coef[2] * D3[r, c]
                            + tan_coef[3] * D4[r, c]
                        )
                _mv_to(T, Od, TOd)
                _ad(TOd, ad_TOd)
                Q[:] = 0.0
                _mm_acc(T_dot, Omega_q, Q, 1.0)
                _mm_acc(T, Oqd, Q, 1.0)
                _mm_acc(ad_TOd, AdJ, Q, -1.0)
                _mm_acc(Ad_inv, J_dot[i, k], Q, 1.0)
                J_dot[i, k + 1] = Q
        return n


if AVAILABLE:

    @_jit
    def assemble(
        q,
        qd,
        J,
        J_dot,
        g,
        massive,
        node_inertia,
        gravity,
        Phi_g,
        xi_g,
        w_g,
        A_t,
        A_Phi,
        d_prime,
        M,
        C,
        F,
        B,
        lengths,
    ):
        """M, C, F (gravity) and B, l(q) (tendons): the sums of ``dynamics`` and ``tendons`` as loops."""
        n = q.shape[0]
        M[:] = 0.0
        C[:] = 0.0
        F[:] = 0.0
        eta = np.zeros(6)
        ad_eta = np.zeros((6, 6))
        MJ = np.zeros((6, n))
        inner = np.zeros((6, n))
        adJ = np.zeros((6, n))
        accel = np.zeros(6)
        for index in range(massive.shape[0]):
            node = massive[index]
            Jn, Mn = J[node], node_inertia[index]
            _mv_to(Jn, qd, eta)
            _ad(eta, ad_eta)
            MJ[:] = 0.0
            _mm_acc(Mn, Jn, MJ, 1.0)
            # inner = M J̇ + coad_η M J + M ad_η J, coad_η = −ad_ηᵀ
            inner[:] = 0.0
            _mm_acc(Mn, J_dot[node], inner, 1.0)
            for r in range(6):
                for k in range(6):
                    a = ad_eta[k, r]
                    if a != 0.0:
                        for c in range(n):
                            inner[r, c] -= a * MJ[k, c]
            adJ[:] = 0.0
            _mm_acc(ad_eta, Jn, adJ, 1.0)
            _mm_acc(Mn, adJ, inner, 1.0)
            for i in range(n):
                for r in range(6):
                    jri = Jn[r, i]
                    if jri != 0.0:
                        for c in range(n):
                            M[i, c] += jri * MJ[r, c]
                            C[i, c] += jri * inner[r, c]
            # gravity: W = M_n [0; Rᵀ g]
            for r in range(3):
                accel[r] = 0.0
                accel[3 + r] = (
                    g[node, 0, r] * gravity[0] + g[node, 1, r] * gravity[1] + g[node, 2, r] * gravity[2]
                )
            for r in range(6):
                w = 0.0
                for k in range(3, 6):
                    w += Mn[r, k] * accel[k]
                if w != 0.0:
                    for i in range(n):
                        F[i] += Jn[r, i] * w
        # tendons: u = A ε + d', t = u/|u|, B = −Σ w (AΦ)ᵀ t, l = Σ w |u|
        n_gauss = w_g.shape[0]
        strain = np.zeros((n_gauss, 6))
        for k in range(n_gauss):
            _mv_to(Phi_g[k], q, strain[k])
            strain[k] += xi_g[k]
        u = np.zeros(3)
        for t in range(A_t.shape[0]):
            total = 0.0
            for i in range(n):
                B[i, t] = 0.0
            for k in range(n_gauss):
                _mv_to(A_t[t, k], strain[k], u)
                u += d_prime[t, k]
                norm = np.sqrt(u[0] ** 2 + u[1] ** 2 + u[2] ** 2)
                total += w_g[k] * norm
                scale = -w_g[k] / norm
                for r in range(3):
                    ur = scale * u[r]
                    for i in range(n):
                        B[i, t] += A_Phi[t, k, r, i] * ur
            lengths[t] = total


if AVAILABLE:

    @_jit
    def inverse_dynamics(
        q,
        qd,
        qdd,
        tensions,
        h,
        Phi_zanna,
        xi_star_zanna,
        magnus_c,
        below,
        tables,
        massive,
        node_inertia,
        gravity,
        Phi_g,
        xi_g,
        w_g,
        A_t,
        A_Phi,
        d_prime,
        K,
        D,
        g,
        J,
        out,
    ):
        """out = M q̈ + C q̇ + D q̇ + K q − B τ − F_gravity, with J̇ q̇ by its vector recursion

            (J̇q̇)_k = Ad_{exp(−Ω_k)} (J̇q̇)_{k−1} − ad_{T Ω̇} (Ad_{exp(−Ω_k)} η_{k−1}) + Ṫ Ω̇ + T Ω̇_q q̇,

        where Ṫ Ω̇ needs only matrix–vector products (d(ad_Ω) Ω̇ = ad_Ω̇ Ω̇ = 0) and Ω̇_q q̇ = 2c h² ad_ξ̇₁ ξ̇₂."""
        (
            exp_closed,
            exp_series,
            exp_powers,
            tan_closed,
            tan_series,
            tan_powers,
            rate_closed,
            rate_series,
            rate_powers,
        ) = tables
        n = q.shape[0]
        n_nodes = h.shape[0] + 1
        g[0] = np.eye(4)
        J[0] = 0.0
        Jdv = np.zeros((n_nodes, 6))  # J̇ q̇ at the nodes
        ad1, ad2, A, Ad_dot = np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6))
        P_prev, P_next = np.zeros((6, n)), np.zeros((6, n))
        G, Ad_inv = np.zeros((4, 4)), np.zeros((6, 6))
        Omega_q, S, AdJ = np.zeros((6, n)), np.zeros((6, n)), np.zeros((6, n))
        xi1, xi2, Omega, Od, TOd, x1, x2 = (
            np.zeros(6),
            np.zeros(6),
            np.zeros(6),
            np.zeros(6),
            np.zeros(6),
            np.zeros(6),
            np.zeros(6),
        )
        y1, y2, y3, z, tmp, eta_prev = (
            np.zeros(6),
            np.zeros(6),
            np.zeros(6),
            np.zeros(6),
            np.zeros(6),
            np.zeros(6),
        )
        exp_coef, tan_coef, rate_coef = np.zeros(3), np.zeros(4), np.zeros(4)
        TdOd, a1, a2, a3, b1, b2, b3 = (
            np.zeros(6),
            np.zeros(6),
            np.zeros(6),
            np.zeros(6),
            np.zeros(6),
            np.zeros(6),
            np.zeros(6),
        )
        for k in range(n_nodes - 1):
            hk = h[k]
            c2 = magnus_c * hk * hk
            P1, P2 = Phi_zanna[k, 0], Phi_zanna[k, 1]
            _mv_to(P1, q, xi1)
            _mv_to(P2, q, xi2)
            xi1 += xi_star_zanna[k, 0]
            xi2 += xi_star_zanna[k, 1]
            _ad(xi1, ad1)
            _ad(xi2, ad2)
            _mv_to(ad1, xi2, Omega)
            for r in range(6):
                Omega[r] = 0.5 * hk * (xi1[r] + xi2[r]) + c2 * Omega[r]
                for c in range(n):
                    Omega_q[r, c] = 0.5 * hk * (P1[r, c] + P2[r, c])
            _mm_acc(ad1, P2, Omega_q, c2)
            _mm_acc(ad2, P1, Omega_q, -c2)
            theta = np.sqrt(Omega[0] ** 2 + Omega[1] ** 2 + Omega[2] ** 2)
            _coefficients(theta, below, exp_closed, exp_series, exp_powers, exp_coef)
            _coefficients(theta, below, tan_closed, tan_series, tan_powers, tan_coef)
            _coefficients(theta, below, rate_closed, rate_series, rate_powers, rate_coef)
            _ad(Omega, A)
            # S = T Ω_q = Σ_k t_k ad^k Ω_q by a chain of sparse products (T itself is never formed)
            S[:] = Omega_q
            P_prev[:] = Omega_q
            for power in range(4):
                P_next[:] = 0.0
                _mm_acc(A, P_prev, P_next, 1.0)
                for r in range(6):
                    for c in range(n):
                        S[r, c] += tan_coef[power] * P_next[r, c]
                P_prev[:] = P_next
            _step(Omega, exp_coef, G, Ad_inv)
            g[k + 1] = 0.0
            _mm_acc(g[k], G, g[k + 1], 1.0)
            AdJ[:] = 0.0
            _mm_acc(Ad_inv, J[k], AdJ, 1.0)
            for r in range(6):
                for c in range(n):
                    J[k + 1, r, c] = AdJ[r, c] + S[r, c]
            # vector rates
            _mv_to(Omega_q, qd, Od)
            _mv_to(P1, qd, x1)
            _mv_to(P2, qd, x2)
            _ad(x1, Ad_dot)
            _mv_to(Ad_dot, x2, z)
            z *= 2.0 * c2  # Ω̇_q q̇
            w_wd = Omega[0] * Od[0] + Omega[1] * Od[1] + Omega[2] * Od[2]
            _ad(Od, Ad_dot)
            _mv_to(A, Od, y1)
            _mv_to(A, y1, y2)
            _mv_to(A, y2, y3)
            # Ṫ Ω̇ = w·ẇ Σ r_k A^k Ω̇ + t₂ Ȧ A Ω̇ + t₃ (Ȧ A² + A Ȧ A) Ω̇ + t₄ (Ȧ A³ + A Ȧ A² + A² Ȧ A) Ω̇
            _mv_to(A, y3, tmp)  # A⁴ Ω̇
            for r in range(6):
                TdOd[r] = w_wd * (
                    rate_coef[0] * y1[r] + rate_coef[1] * y2[r] + rate_coef[2] * y3[r] + rate_coef[3] * tmp[r]
                )
            _mv_to(Ad_dot, y1, a1)  # Ȧ A Ω̇
            _mv_to(Ad_dot, y2, a2)  # Ȧ A² Ω̇
            _mv_to(Ad_dot, y3, a3)  # Ȧ A³ Ω̇
            _mv_to(A, a1, b1)  # A Ȧ A Ω̇
            _mv_to(A, a2, b2)  # A Ȧ A² Ω̇
            _mv_to(A, b1, b3)  # A² Ȧ A Ω̇
            for r in range(6):
                TdOd[r] += (
                    tan_coef[1] * a1[r]
                    + tan_coef[2] * (a2[r] + b1[r])
                    + tan_coef[3] * (a3[r] + b2[r] + b3[r])
                )
            _mv_to(A, y3, tmp)  # T Ω̇ = Ω̇ + Σ t_k A^k Ω̇
            for r in range(6):
                TOd[r] = (
                    Od[r]
                    + tan_coef[0] * y1[r]
                    + tan_coef[1] * y2[r]
                    + tan_coef[2] * y3[r]
                    + tan_coef[3] * tmp[r]
                )
            _ad(TOd, Ad_dot)
            _mv_to(J[k], qd, tmp)
            _mv_to(Ad_inv, tmp, eta_prev)  # Ad_{exp(−Ω)} η_{k−1}
            _mv_to(Ad_inv, Jdv[k], tmp)
            for r in range(6):
                Jdv[k + 1, r] = tmp[r] + TdOd[r]
            _mv_to(Ad_dot, eta_prev, tmp)
            Jdv[k + 1] -= tmp
            a1[:] = z  # T (Ω̇_q q̇) through the same chain
            b1[:] = z
            for power in range(4):
                _mv_to(A, b1, b2)
                for r in range(6):
                    b1[r] = b2[r]
                    a1[r] += tan_coef[power] * b2[r]
            Jdv[k + 1] += a1
        # assembly: out = Σ Jᵀ (M_n (J q̈ + J̇ q̇) + coad_η M_n η − M_n a_g) + D q̇ + K q − B τ
        for i in range(n):
            acc = 0.0
            for c in range(n):
                acc += D[i, c] * qd[c] + K[i, c] * q[c]
            out[i] = acc
        eta, accel, wrench, Meta, ad_eta = (
            np.zeros(6),
            np.zeros(6),
            np.zeros(6),
            np.zeros(6),
            np.zeros((6, 6)),
        )
        for index in range(massive.shape[0]):
            node = massive[index]
            Jn, Mn = J[node], node_inertia[index]
            _mv_to(Jn, qd, eta)
            _mv_to(Jn, qdd, accel)
            accel += Jdv[node]
            for r in range(3):  # minus the gravity acceleration [0; Rᵀ g]
                accel[3 + r] -= (
                    g[node, 0, r] * gravity[0] + g[node, 1, r] * gravity[1] + g[node, 2, r] * gravity[2]
                )
            _mv_to(Mn, accel, wrench)
            _mv_to(Mn, eta, Meta)
            _ad(eta, ad_eta)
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
        n_gauss = w_g.shape[0]
        strain = np.zeros((n_gauss, 6))
        for k in range(n_gauss):
            _mv_to(Phi_g[k], q, strain[k])
            strain[k] += xi_g[k]
        u = np.zeros(3)
        for t in range(A_t.shape[0]):
            for k in range(n_gauss):
                _mv_to(A_t[t, k], strain[k], u)
                u += d_prime[t, k]
                norm = np.sqrt(u[0] ** 2 + u[1] ** 2 + u[2] ** 2)
                scale = w_g[k] * tensions[t] / norm  # −B τ = + Σ w τ (AΦ)ᵀ t
                for r in range(3):
                    ur = scale * u[r]
                    for i in range(n):
                        out[i] += A_Phi[t, k, r, i] * ur


if AVAILABLE:

    @_jit
    def theta_newton(
        q,
        qd,
        v_t,
        tensions,
        stiffness,
        rest_length,
        max_tension,
        jacobian_inverse,
        th,
        step,
        damping_extra,
        tol,
        max_iterations,
        h,
        Phi_zanna,
        xi_star_zanna,
        magnus_c,
        below,
        tables,
        massive,
        node_inertia,
        gravity,
        Phi_g,
        xi_g,
        w_g,
        A_t,
        A_Phi,
        d_prime,
        K,
        D,
        g,
        J,
    ):
        """Newton iterations of the θ-method (``integrators``) for v_θ, in place; returns the iterations used
        (max_iterations + 1 when they did not converge). Tendon t with stiffness[t] > 0 is an elastic one
        (``integrators.ElasticTendons``): its tension over the step, the discrete gradient of its spring
        energy between q_n and q_{n+1} = q_n + step v_θ (``_spring_tension``), is written into ``tensions``
        (the others' stay as given); the damping force is taken at v_θ + damping_extra (v_θ − v_n)."""
        n = q.shape[0]
        out = np.zeros(n)
        q_t = np.zeros(n)
        a = np.zeros(n)
        n_tendons = tensions.shape[0]
        start_lengths = np.zeros(n_tendons)
        lengths = np.zeros(n_tendons)
        elastic = False
        for t in range(n_tendons):
            elastic = elastic or stiffness[t] > 0.0
        if elastic:
            tendon_lengths(q, Phi_g, xi_g, w_g, A_t, d_prime, start_lengths)
        for iteration in range(max_iterations):
            for i in range(n):
                q_t[i] = q[i] + step * v_t[i]  # q_{n+1} first, for the tendon lengths at the step's end
            if elastic:
                tendon_lengths(q_t, Phi_g, xi_g, w_g, A_t, d_prime, lengths)
                for t in range(n_tendons):
                    if stiffness[t] > 0.0:
                        tensions[t] = _spring_tension(
                            stiffness[t],
                            max_tension[t],
                            start_lengths[t] - rest_length[t],
                            lengths[t] - rest_length[t],
                        )
            for i in range(n):
                q_t[i] = q[i] + th * v_t[i]
                a[i] = (v_t[i] - qd[i]) / th
            inverse_dynamics(
                q_t,
                v_t,
                a,
                tensions,
                h,
                Phi_zanna,
                xi_star_zanna,
                magnus_c,
                below,
                tables,
                massive,
                node_inertia,
                gravity,
                Phi_g,
                xi_g,
                w_g,
                A_t,
                A_Phi,
                d_prime,
                K,
                D,
                g,
                J,
                out,
            )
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


if AVAILABLE:

    @_jit
    def _spring_energy(k, limit, e):
        """Energy of a tendon spring of stiffness k at stretch e: 0 when slack, ½ k e² up to the tension
        ``limit``, then growing at ``limit`` per metre (``integrators.ElasticTendons.energy``)."""
        if e <= 0.0:
            return 0.0
        e_s = limit / k
        if e <= e_s:
            return 0.5 * k * e * e
        return 0.5 * limit * e_s + limit * (e - e_s)

    @_jit
    def _spring_tension(k, limit, e0, e1):
        """The discrete gradient (V(e1) − V(e0)) / (e1 − e0) of ``_spring_energy``; its derivative
        min(max(k ē, 0), limit) at the mean stretch when e1 ≈ e0 (``integrators.ElasticTendons``)."""
        if abs(e1 - e0) > 1e-12 * (1.0 + abs(e0)):
            gradient = (_spring_energy(k, limit, e1) - _spring_energy(k, limit, e0)) / (e1 - e0)
            return min(max(gradient, 0.0), limit)  # (it lies there; round-off aside)
        return min(max(k * 0.5 * (e0 + e1), 0.0), limit)

    @_jit
    def tendon_lengths(q, Phi_g, xi_g, w_g, A_t, d_prime, out):
        """l = Σ_g w_g |A ε_g + d'| per tendon (``tendons.TendonSet.lengths``)."""
        strain = np.zeros(6)
        u = np.zeros(3)
        out[:] = 0.0
        for k in range(w_g.shape[0]):
            _mv_to(Phi_g[k], q, strain)
            strain += xi_g[k]
            for t in range(A_t.shape[0]):
                _mv_to(A_t[t, k], strain, u)
                u += d_prime[t, k]
                out[t] += w_g[k] * np.sqrt(u[0] ** 2 + u[1] ** 2 + u[2] ** 2)


def tables() -> tuple:
    """The se3 coefficient tables in the order ``kinematics`` takes them."""
    from . import se3

    out = []
    for table in (se3._EXP, se3._TAN, se3._TAN_RATE):
        out += [np.ascontiguousarray(table.closed), np.ascontiguousarray(table.series), table.powers.copy()]
    return tuple(out)
