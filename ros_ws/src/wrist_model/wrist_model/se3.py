"""SE(3)/se(3) algebra for the Cosserat rod (paper eqs. 1–8), batched over leading axes.

Twists and strains are ordered angular first, ξ = [ω; v] (paper eqs. 4 and 7), wrenches [m; f].
Names follow SoRoSim where it helps a cross-check: ``ad`` (dinamico_adj), ``coad`` (dinamico_coadj,
= −adᵀ), ``Ad`` (dinamico_Adjoint), ``exp_se3`` (variable_expmap_g), ``tangent_se3`` (variable_Texpmap).

The closed-form coefficients of the exponential and of its tangent operator lose digits to
cancellation near zero angle; below ``_SERIES_BELOW`` rad they are evaluated from their Taylor series
in θ², built once here from the series of sin and cos, so every function is smooth and exact to
round-off at any angle, including exactly zero.
"""

from __future__ import annotations

from math import factorial

import numpy as np

_SERIES_BELOW = 0.7  # rad: the series below, the closed forms above (both accurate to ~1e-15 there)
_SERIES_TERMS = 14  # terms in θ²; the truncation error at θ = 0.7 is far below round-off

# Each coefficient function is f(θ) = N(θ)/(scale θ^power) with N a combination of the "atoms" below.
_ATOMS = (
    "one",
    "t",
    "sin",
    "cos",
    "tsin",
    "tcos",
    "ttsin",
    "ttcos",
)  # 1, θ, sin, cos, θ sin, θ cos, θ² sin, θ² cos
# θ·d(atom)/dθ in the same atoms (for f'(θ)/θ = (θ N' − p N)/(scale θ^(p+2)))
_THETA_DERIVATIVE = {
    "one": {},
    "t": {"t": 1.0},
    "sin": {"tcos": 1.0},
    "cos": {"tsin": -1.0},
    "tsin": {"tsin": 1.0, "ttcos": 1.0},
    "tcos": {"tcos": 1.0, "ttsin": -1.0},
}


def _atom_series(kind: str, degree: int) -> np.ndarray:
    """Taylor coefficients in θ of one atom up to ``degree``."""
    c = np.zeros(degree + 1)
    shift = {"one": 0, "t": 1, "sin": 0, "cos": 0, "tsin": 1, "tcos": 1, "ttsin": 2, "ttcos": 2}[kind]
    base = "sin" if kind in ("sin", "tsin", "ttsin") else "cos" if kind in ("cos", "tcos", "ttcos") else kind
    if base == "one":
        c[shift] = 1.0
        return c
    if base == "t":
        c[1] = 1.0
        return c
    for n in range(degree):
        power = (2 * n + 1 if base == "sin" else 2 * n) + shift
        if power <= degree:
            c[power] = (-1) ** n / factorial(power - shift)
    return c


class _CoefficientTable:
    """Several even coefficient functions f_j(θ) = N_j(θ)/(scale_j θ^p_j), evaluated together.

    Closed forms above ``_SERIES_BELOW``, their Taylor series in θ² below (so no cancellation near zero);
    ``derivative=True`` tabulates f_j'(θ)/θ = 2 df_j/d(θ²) instead, needed for the rate of the tangent map.
    """

    def __init__(
        self, functions: list[tuple[dict[str, float], int, float]], derivative: bool = False
    ) -> None:
        degree = 2 * _SERIES_TERMS + 14
        closed = np.zeros((len(_ATOMS), len(functions)))
        series = np.zeros((_SERIES_TERMS, len(functions)))
        powers = np.zeros(len(functions))
        for j, (terms, power, scale) in enumerate(functions):
            if derivative:  # θ N' − p N over θ^(p+2)
                numerator: dict[str, float] = {}
                for atom, a in terms.items():
                    for d_atom, b in _THETA_DERIVATIVE[atom].items():
                        numerator[d_atom] = numerator.get(d_atom, 0.0) + a * b
                    numerator[atom] = numerator.get(atom, 0.0) - power * a
                power = power + 2
            else:
                numerator = dict(terms)
            for atom, a in numerator.items():
                closed[_ATOMS.index(atom), j] = a / scale
            poly = sum(a * _atom_series(atom, degree) for atom, a in numerator.items()) / scale
            if np.max(np.abs(poly[:power])) > 1e-13 or np.max(np.abs(poly[power + 1 :: 2])) > 1e-13:
                raise ValueError("coefficient function is not smooth and even in θ")
            series[:, j] = poly[power::2][:_SERIES_TERMS]
            powers[j] = power
        self.closed, self.series, self.powers = closed, series, powers

    def __call__(self, theta: np.ndarray) -> np.ndarray:
        """Values (..., n_functions) at the angles ``theta`` (...)."""
        theta = np.asarray(theta, dtype=float)
        flat = theta.reshape(-1)
        values = np.vander(flat * flat, _SERIES_TERMS, increasing=True) @ self.series
        large = flat >= _SERIES_BELOW
        if np.any(large):
            t = flat[large]
            s, c = np.sin(t), np.cos(t)
            atoms = np.stack([np.ones_like(t), t, s, c, t * s, t * c, t * t * s, t * t * c], axis=-1)
            values[large] = (atoms @ self.closed) / t[:, None] ** self.powers
        return values.reshape(*theta.shape, -1)


# exp(ω̂) = I + a ω̂ + b ω̂², V = I + b ω̂ + c ω̂² (Murray, Li & Sastry; Lynch & Park eq. 3.88):
# a = sin θ/θ, b = (1 − cos θ)/θ², c = (θ − sin θ)/θ³
_EXP = _CoefficientTable(
    [({"sin": 1.0}, 1, 1.0), ({"one": 1.0, "cos": -1.0}, 2, 1.0), ({"t": 1.0, "sin": -1.0}, 3, 1.0)]
)
# T(Ω) = Σ_k (−ad_Ω)^k/(k+1)! = I + Σ_{k=1..4} t_k(θ) ad_Ω^k (Selig; SoRoSim variable_Texpmap)
_TANGENT_FUNCTIONS = [
    ({"one": -4.0, "cos": 4.0, "tsin": 1.0}, 2, 2.0),
    ({"t": 4.0, "sin": -5.0, "tcos": 1.0}, 3, 2.0),
    ({"one": -2.0, "cos": 2.0, "tsin": 1.0}, 4, 2.0),
    ({"t": 2.0, "sin": -3.0, "tcos": 1.0}, 5, 2.0),
]
_TAN = _CoefficientTable(_TANGENT_FUNCTIONS)
_TAN_RATE = _CoefficientTable(_TANGENT_FUNCTIONS, derivative=True)

# flat positions and sources for the skew and adjoint matrices (filled with one fancy assignment each)
_HAT_POS = np.array([1, 2, 3, 5, 6, 7])
_HAT_SRC = np.array([2, 1, 2, 0, 1, 0])
_HAT_SIGN = np.array([-1.0, 1.0, 1.0, -1.0, -1.0, 1.0])
_AD_POS = np.concatenate(
    [
        r * 6 + c
        for r, c in [
            (_HAT_POS // 3, _HAT_POS % 3),
            (_HAT_POS // 3 + 3, _HAT_POS % 3 + 3),
            (_HAT_POS // 3 + 3, _HAT_POS % 3),
        ]
    ]
)
_AD_SRC = np.concatenate([_HAT_SRC, _HAT_SRC, _HAT_SRC + 3])
_AD_SIGN = np.concatenate([_HAT_SIGN] * 3)


def _signed_scatter(x, positions, sources, signs, size: int) -> np.ndarray:
    """size × size matrices, batched over the leading axes of ``x``, holding ±x[sources] at the flat
    ``positions`` (with ``signs``) and 0 elsewhere: the skew-symmetric and adjoint maps below."""
    x = np.asarray(x, dtype=float)
    out = np.zeros((*x.shape[:-1], size * size))
    out[..., positions] = x[..., sources] * signs
    return out.reshape(*x.shape[:-1], size, size)


def hat3(w: np.ndarray) -> np.ndarray:
    """Skew matrix ŵ with ŵ x = w × x, batched over leading axes of ``w`` (..., 3) -> (..., 3, 3)."""
    return _signed_scatter(w, _HAT_POS, _HAT_SRC, _HAT_SIGN, 3)


def hat(xi: np.ndarray) -> np.ndarray:
    """Twist ξ = [ω; v] (..., 6) to its 4×4 matrix ξ̂ = [[ω̂, v], [0, 0]] ∈ se(3) (paper eqs. 3, 6)."""
    xi = np.asarray(xi, dtype=float)
    out = np.zeros((*xi.shape[:-1], 4, 4))
    out[..., :3, :3] = hat3(xi[..., :3])
    out[..., :3, 3] = xi[..., 3:]
    return out


def vee(xi_hat: np.ndarray) -> np.ndarray:
    """Inverse of ``hat``: (..., 4, 4) -> (..., 6)."""
    m = np.asarray(xi_hat, dtype=float)
    w = np.stack([m[..., 2, 1], m[..., 0, 2], m[..., 1, 0]], axis=-1)
    return np.concatenate([w, m[..., :3, 3]], axis=-1)


def ad(xi: np.ndarray) -> np.ndarray:
    """Adjoint of the Lie algebra, ad_ξ = [[ω̂, 0], [v̂, ω̂]] (6×6), so that ad_ξ η = [ξ, η]."""
    return _signed_scatter(xi, _AD_POS, _AD_SRC, _AD_SIGN, 6)


def coad(xi: np.ndarray) -> np.ndarray:
    """Co-adjoint in SoRoSim's convention, coad_ξ = −ad_ξᵀ = [[ω̂, v̂], [0, ω̂]].

    The body Newton–Euler equation then reads M η̇ + coad_η M η = W (the Coriolis term of eq. 14).
    """
    return -np.swapaxes(ad(xi), -1, -2)


def Ad(g: np.ndarray) -> np.ndarray:
    """Adjoint of the group, Ad_g = [[R, 0], [p̂ R, R]], mapping twists from the frame g to its parent."""
    g = np.asarray(g, dtype=float)
    R, p = g[..., :3, :3], g[..., :3, 3]
    out = np.zeros((*g.shape[:-2], 6, 6))
    out[..., :3, :3] = R
    out[..., 3:, 3:] = R
    out[..., 3:, :3] = hat3(p) @ R
    return out


def Ad_inv(g: np.ndarray) -> np.ndarray:
    """Ad_{g⁻¹} = [[Rᵀ, 0], [−Rᵀ p̂, Rᵀ]] without inverting g."""
    g = np.asarray(g, dtype=float)
    Rt = np.swapaxes(g[..., :3, :3], -1, -2)
    p = g[..., :3, 3]
    out = np.zeros((*g.shape[:-2], 6, 6))
    out[..., :3, :3] = Rt
    out[..., 3:, 3:] = Rt
    out[..., 3:, :3] = -Rt @ hat3(p)
    return out


def inverse(g: np.ndarray) -> np.ndarray:
    """g⁻¹ = [[Rᵀ, −Rᵀ p], [0, 1]]."""
    g = np.asarray(g, dtype=float)
    out = np.zeros_like(g)
    Rt = np.swapaxes(g[..., :3, :3], -1, -2)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, g[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def exp_se3(Omega: np.ndarray) -> np.ndarray:
    """Closed-form exponential exp(Ω̂) ∈ SE(3) of Ω = [ω; v] (paper eq. 8), batched: (..., 6) -> (..., 4, 4).

    R = I + (sin θ/θ) ω̂ + ((1 − cos θ)/θ²) ω̂², p = (I + ((1 − cos θ)/θ²) ω̂ + ((θ − sin θ)/θ³) ω̂²) v, θ = |ω|.
    """
    Omega = np.asarray(Omega, dtype=float)
    w, v = Omega[..., :3], Omega[..., 3:]
    coefficients = _EXP(np.sqrt(np.einsum("...i,...i->...", w, w)))[..., None, None]
    a, b, c = coefficients[..., 0, :, :], coefficients[..., 1, :, :], coefficients[..., 2, :, :]
    W = hat3(w)
    W2 = W @ W
    eye = np.eye(3)
    out = np.zeros((*Omega.shape[:-1], 4, 4))
    out[..., :3, :3] = eye + a * W + b * W2
    out[..., :3, 3] = np.einsum("...ij,...j->...i", eye + b * W + c * W2, v)
    out[..., 3, 3] = 1.0
    return out


def log_so3(R: np.ndarray) -> np.ndarray:
    """Rotation vector ω with exp(ω̂) = R, |ω| ≤ π (used for the wrist angles, DESIGN.md §2)."""
    R = np.asarray(R, dtype=float)
    cos_theta = np.clip((np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    theta = np.arccos(cos_theta)
    axis_sin = 0.5 * np.stack(
        [R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1
    )
    if np.ndim(theta) == 0 and theta > np.pi - 1e-6:
        # near π the antisymmetric part vanishes: take the axis from the symmetric part
        B = (R + np.eye(3)) / 2.0
        k = int(np.argmax(np.diag(B)))
        axis = B[:, k] / np.sqrt(B[k, k])
        return axis * theta
    return axis_sin / _EXP(np.asarray(theta))[..., 0:1]


def tangent_se3(Omega: np.ndarray) -> np.ndarray:
    """Tangent operator T(Ω) with exp(Ω̂)⁻¹ d exp(Ω̂) = (T(Ω) dΩ)^, batched (..., 6) -> (..., 6, 6).

    T(Ω) = Σ_k (−ad_Ω)^k/(k+1)! = I + Σ_{k=1..4} t_k(θ) ad_Ω^k, with
    t₁ = −(4 − 4cos θ − θ sin θ)/(2θ²), t₂ = (4θ − 5 sin θ + θ cos θ)/(2θ³),
    t₃ = −(2 − 2cos θ − θ sin θ)/(2θ⁴), t₄ = (2θ − 3 sin θ + θ cos θ)/(2θ⁵).
    """
    T, _ = tangent_se3_powers(Omega)
    return T


def tangent_se3_powers(Omega: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
    """T(Ω) and what ``tangent_se3_dot`` reuses: (ad_Ω, ad_Ω², ad_Ω³, ad_Ω⁴, θ, t_k(θ))."""
    Omega = np.asarray(Omega, dtype=float)
    theta = np.sqrt(np.einsum("...i,...i->...", Omega[..., :3], Omega[..., :3]))
    t = _TAN(theta)[..., None, None]
    A = ad(Omega)
    A2 = A @ A
    A3 = A2 @ A
    A4 = A3 @ A
    T = np.eye(6) + t[..., 0, :, :] * A + t[..., 1, :, :] * A2 + t[..., 2, :, :] * A3 + t[..., 3, :, :] * A4
    return T, (A, A2, A3, A4, theta, t)


def tangent_se3_dot(Omega: np.ndarray, Omega_dot: np.ndarray, powers: tuple | None = None) -> np.ndarray:
    """Time derivative Ṫ of the tangent operator along Ω̇ (needed for J̇ and hence C, SoRoSim's TΩd).

    Ṫ = Σ_k [ (t_k'(θ)/θ)(ω·ω̇) ad_Ω^k + t_k d(ad_Ω^k) ], d(ad^k) = d(ad^{k−1}) ad + ad^{k−1} ad_Ω̇.
    ``Omega`` (..., 6) and ``Omega_dot`` (..., 6) broadcast against each other.
    """
    Omega = np.asarray(Omega, dtype=float)
    Omega_dot = np.asarray(Omega_dot, dtype=float)
    if powers is None:
        _, powers = tangent_se3_powers(Omega)
    A, A2, A3, A4, theta, t = powers
    rate = (
        _TAN_RATE(theta)[..., None, None]
        * np.einsum("...i,...i->...", Omega[..., :3], Omega_dot[..., :3])[..., None, None, None]
    )
    Ad_ = ad(Omega_dot)
    D2 = Ad_ @ A + A @ Ad_
    D3 = D2 @ A + A2 @ Ad_
    D4 = D3 @ A + A3 @ Ad_
    return (
        rate[..., 0, :, :] * A
        + rate[..., 1, :, :] * A2
        + rate[..., 2, :, :] * A3
        + rate[..., 3, :, :] * A4
        + t[..., 0, :, :] * Ad_
        + t[..., 1, :, :] * D2
        + t[..., 2, :, :] * D3
        + t[..., 3, :, :] * D4
    )
