"""Forward kinematics of the GVS rod by 4th-order Zanna/Magnus collocation (paper eqs. 5, 8; SoRoSim).

The rod X ∈ [0, L] is cut at its nodes: the base, the Gauss–Legendre quadrature points, the named stations
(discs, tip) and the tip. Over each interval [X_{k−1}, X_k] of length h the Magnus expansion of g' = g ξ̂ is
truncated at 4th order with two Zanna collocation points X_{k−1} + h(1/2 ∓ √3/6):

    Ω_k = h/2 (ξ₁ + ξ₂) + (√3 h²/12) ad_ξ₁ ξ₂,          g_k = g_{k−1} exp(Ω̂_k).

Differentiating gives the Jacobians J(X) (η = J q̇, body twist of the section) recursively,

    J_k = Ad_{exp(−Ω_k)} J_{k−1} + T(Ω_k) Ω_k,q,   Ω_k,q = h/2 (Φ₁ + Φ₂) + (√3 h²/12)(ad_ξ₁ Φ₂ − ad_ξ₂ Φ₁),

and its time derivative J̇ (SoRoSim's variable_expmap_gTgTgd):

    J̇_k = Ad_{exp(−Ω_k)} J̇_{k−1} − ad_{T Ω̇_k} Ad_{exp(−Ω_k)} J_{k−1} + Ṫ Ω_k,q + T Ω̇_k,q.

Because J̇ is linear in q̇, evaluating it at q̇ = e_i gives ∂J/∂q_i, which the statics Jacobian uses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import se3
from .basis import StrainBasis

_ZANNA = np.array([0.5 - np.sqrt(3.0) / 6.0, 0.5 + np.sqrt(3.0) / 6.0])
_MAGNUS_C = np.sqrt(3.0) / 12.0


class RodGrid:
    """The constant part of the kinematics (Pinocchio's Model): nodes, weights, basis values, ε*.

    ``reference_strain`` is a 6-vector or a callable of s returning (N, 6); nodes closer than 1e-12 merge.
    """

    def __init__(
        self,
        length: float,
        basis: StrainBasis,
        n_gauss: int,
        stations: tuple[float, ...] = (),
        reference_strain=(0.0, 0.0, 0.0, 0.0, 0.0, 1.0),
    ) -> None:
        if not length > 0.0:
            raise ValueError(f"rod length must be > 0 m, got {length}")
        if n_gauss < 1:
            raise ValueError(f"n_gauss must be >= 1, got {n_gauss}")
        self.length = float(length)
        self.basis = basis
        self.n_dof = basis.n_dof
        gauss_x, gauss_w = np.polynomial.legendre.leggauss(n_gauss)
        gauss_s, gauss_w = (gauss_x + 1.0) / 2.0, gauss_w / 2.0
        extra = np.array([0.0, 1.0, *stations], dtype=float)
        if np.any((extra < 0.0) | (extra > 1.0)):
            raise ValueError(f"stations must lie in [0, 1] (normalised arc length), got {stations}")
        s_all = np.concatenate([gauss_s, extra])
        w_all = np.concatenate([gauss_w, np.zeros(len(extra))])
        order = np.argsort(s_all, kind="stable")
        s_sorted, w_sorted = s_all[order], w_all[order]
        keep_s, keep_w = [s_sorted[0]], [w_sorted[0]]
        for s_value, w_value in zip(s_sorted[1:], w_sorted[1:], strict=True):
            if s_value - keep_s[-1] < 1e-12:
                keep_w[-1] += w_value
            else:
                keep_s.append(s_value)
                keep_w.append(w_value)
        self.s = np.array(keep_s)  # normalised arc length of the nodes, s[0] = 0, s[-1] = 1
        self.weights = np.array(keep_w) * self.length  # quadrature weights in metres (0 off the Gauss points)
        self.n_nodes = len(self.s)
        self.h = np.diff(self.s) * self.length  # interval lengths, m
        zanna_s = self.s[:-1, None] + np.diff(self.s)[:, None] * _ZANNA[None, :]
        self.Phi = basis(self.s)  # (N, 6, n)
        self.Phi_zanna = basis(zanna_s.ravel()).reshape(len(self.h), 2, 6, self.n_dof)
        self._reference_strain = reference_strain
        self.xi_star = self.reference_strain_at(self.s)
        self.xi_star_zanna = self.reference_strain_at(zanna_s.ravel()).reshape(len(self.h), 2, 6)
        self.gauss = self.weights > 0.0

    def reference_strain_at(self, s: np.ndarray) -> np.ndarray:
        """ε*(s) as (N, 6)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if callable(self._reference_strain):
            values = np.asarray(self._reference_strain(s), dtype=float).reshape(len(s), 6)
        else:
            values = np.broadcast_to(np.asarray(self._reference_strain, dtype=float), (len(s), 6)).copy()
        return values

    def node_index(self, s: float) -> int:
        """Index of the node at ``s`` (which must be a station, the base or the tip)."""
        i = int(np.argmin(np.abs(self.s - s)))
        if abs(self.s[i] - s) > 1e-9:
            raise KeyError(f"s = {s} is not a node of the grid; add it as a station")
        return i


@dataclass
class Kinematics:
    """Kinematic state at every node (Pinocchio's Data): poses, Jacobians and the Magnus terms."""

    g: np.ndarray  # (N, 4, 4) pose of each node in the base frame
    J: np.ndarray  # (N, 6, n) body Jacobian, η = J q̇
    Omega: np.ndarray  # (N−1, 6) Magnus exponent per interval
    Omega_q: np.ndarray  # (N−1, 6, n) ∂Ω/∂q
    T: np.ndarray  # (N−1, 6, 6) tangent operators
    powers: tuple  # (ad_Ω, …, ad_Ω⁴, θ, t_k(θ)) per interval, reused by J̇
    S: np.ndarray  # (N−1, 6, n) T Ω_q, the new part of J over each interval
    Ad_g: np.ndarray  # (N, 6, 6) Ad of every node pose
    Ad_g_inv: np.ndarray  # (N, 6, 6) its inverse


def strain_at_nodes(grid: RodGrid, q: np.ndarray) -> np.ndarray:
    """ε at the nodes, (N, 6) (paper eq. 11)."""
    return grid.Phi @ q + grid.xi_star


def _transport(kin_Ad_g: np.ndarray, kin_Ad_g_inv: np.ndarray, increments: np.ndarray) -> np.ndarray:
    """Solve X_k = Ad_{exp(−Ω_k)} X_{k−1} + P_k, X_0 = 0, for all k at once.

    With Ad_{exp(−Ω_k)} = Ad_{g_k}⁻¹ Ad_{g_{k−1}}, X_k = Ad_{g_k}⁻¹ Σ_{j≤k} Ad_{g_j} P_j: a cumulative sum
    in the base frame instead of a sequential loop. ``increments`` (..., N−1, 6, n) -> (..., N, 6, n).
    """
    in_base = np.cumsum(kin_Ad_g[1:] @ increments, axis=-3)
    out = np.zeros((*increments.shape[:-3], increments.shape[-3] + 1, *increments.shape[-2:]))
    out[..., 1:, :, :] = kin_Ad_g_inv[1:] @ in_base
    return out


def forward_kinematics(grid: RodGrid, q: np.ndarray) -> Kinematics:
    """Poses g(X) and Jacobians J(X) at every node by the Zanna/Magnus recursion (module docstring)."""
    q = np.asarray(q, dtype=float)
    h = grid.h[:, None]
    Pz = grid.Phi_zanna
    xi = Pz @ q + grid.xi_star_zanna  # (K, 2, 6)
    ad12 = se3.ad(xi)
    ad1, ad2 = ad12[:, 0], ad12[:, 1]
    h2c = (_MAGNUS_C * grid.h**2)[:, None]
    Omega = h / 2.0 * (xi[:, 0] + xi[:, 1]) + h2c * (ad1 @ xi[:, 1, :, None])[..., 0]
    Omega_q = (h / 2.0)[..., None] * (Pz[:, 0] + Pz[:, 1]) + h2c[..., None] * (
        ad1 @ Pz[:, 1] - ad2 @ Pz[:, 0]
    )
    steps = se3.exp_se3(Omega)
    T, powers = se3.tangent_se3_powers(Omega)
    S = T @ Omega_q
    g = np.empty((grid.n_nodes, 4, 4))
    g[0] = np.eye(4)
    for k in range(grid.n_nodes - 1):
        g[k + 1] = g[k] @ steps[k]
    Ad_g, Ad_g_inv = se3.Ad(g), se3.Ad_inv(g)
    J = _transport(Ad_g, Ad_g_inv, S)
    return Kinematics(g, J, Omega, Omega_q, T, powers, S, Ad_g, Ad_g_inv)


def jacobian_dot(grid: RodGrid, kin: Kinematics, qd: np.ndarray) -> np.ndarray:
    """J̇ at every node for each rate vector in ``qd`` (m, n) (or (n,)): array (m, N, 6, n) (or (N, 6, n))."""
    qd = np.asarray(qd, dtype=float)
    single = qd.ndim == 1
    qd = np.atleast_2d(qd)
    Pz = grid.Phi_zanna
    h2c = (_MAGNUS_C * grid.h**2)[None, :, None, None]
    xi_dot = Pz[None] @ qd[:, None, None, :, None]  # (m, K, 2, 6, 1)
    ad_xi_dot = se3.ad(xi_dot[..., 0])  # (m, K, 2, 6, 6)
    Omega_dot = (kin.Omega_q[None] @ qd[:, None, :, None])[..., 0]  # (m, K, 6)
    Omega_q_dot = h2c * (ad_xi_dot[:, :, 0] @ Pz[None, :, 1] - ad_xi_dot[:, :, 1] @ Pz[None, :, 0])
    T_dot = se3.tangent_se3_dot(kin.Omega, Omega_dot, kin.powers)
    T_Omega_dot = (kin.T[None] @ Omega_dot[..., None])[..., 0]
    AdJ_prev = kin.J[1:] - kin.S  # Ad_{exp(−Ω_k)} J_{k−1}
    Q = -se3.ad(T_Omega_dot) @ AdJ_prev[None] + T_dot @ kin.Omega_q[None] + kin.T[None] @ Omega_q_dot
    Jd = _transport(kin.Ad_g, kin.Ad_g_inv, Q)
    return Jd[0] if single else Jd


def pose_at(grid: RodGrid, g: np.ndarray, q: np.ndarray, s: float) -> np.ndarray:
    """4×4 pose of the section at ``s`` from the node poses ``g`` at q: a node's own (a copy) at a node, else
    g_k exp(Ω̂) of one more Magnus step (module docstring) from the node k before s."""
    k = min(int(np.searchsorted(grid.s, s, side="right") - 1), grid.n_nodes - 1)
    if abs(grid.s[k] - s) < 1e-12:
        return g[k].copy()
    q = np.asarray(q, dtype=float)
    h = (s - grid.s[k]) * grid.length
    zanna_s = grid.s[k] + (s - grid.s[k]) * _ZANNA
    xi = grid.basis(zanna_s) @ q + grid.reference_strain_at(zanna_s)
    Omega = h / 2 * (xi[0] + xi[1]) + _MAGNUS_C * h**2 * se3.ad(xi[0]) @ xi[1]
    return g[k] @ se3.exp_se3(Omega)
