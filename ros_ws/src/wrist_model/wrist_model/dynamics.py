"""Generalised dynamics of the rod (paper eqs. 12–17, DESIGN.md §4)

    M(q) q̈ + C(q, q̇) q̇ + D q̇ + K q = B(q) τ + F(q, q̇),

with the integrals over X evaluated by Gauss quadrature on the grid's nodes, rigid bodies folded into the
node inertias M_n = w M_s(X) + Σ M_b (kg, kg·m, kg·m² blocks):

    M = Σ_n J_nᵀ M_n J_n                                    (eq. 13)
    C = Σ_n J_nᵀ (M_n J̇_n + coad_η M_n J_n + M_n ad_η J_n)   (eq. 14 plus M_n ad_η J_n, which leaves C q̇
                                                            unchanged as ad_η η = 0 and makes Ṁ − 2C skew)
    K = Σ_g w_g Φᵀ Σ Φ,  D = Σ_g w_g Φᵀ Υ Φ                  (eq. 15, Kelvin–Voigt damping)
    F = Σ_n J_nᵀ M_n [0; Rᵀ g] + Σ_p J_pᵀ W_p                (eq. 17: gravity, point wrenches)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import se3


@dataclass
class Dynamics:
    """The terms of the equation of motion at one (q, q̇, τ); every field a numpy array."""

    M: np.ndarray  # (n, n) generalised mass, SPD
    C: np.ndarray  # (n, n) Coriolis/centrifugal matrix
    K: np.ndarray  # (n, n) generalised stiffness
    D: np.ndarray  # (n, n) generalised damping
    B: np.ndarray  # (n, n_tendons) actuation matrix
    F: np.ndarray  # (n,) generalised external force (gravity, bodies, point wrenches)
    tendon_lengths: np.ndarray  # (n_tendons,) m
    tip_pose: np.ndarray  # (4, 4)
    tensions: np.ndarray  # (n_tendons,) N, the τ of this evaluation

    def acceleration(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """q̈ = M⁻¹ (B τ + F − C q̇ − D q̇ − K q)."""
        rhs = self.B @ self.tensions + self.F - (self.C + self.D) @ qd - self.K @ q
        return np.linalg.solve(self.M, rhs)


def mass_matrix(J: np.ndarray, node_inertia: np.ndarray) -> np.ndarray:
    """M = Σ_n J_nᵀ M_n J_n over the (massive) nodes given."""
    n = J.shape[-1]
    MJ = node_inertia @ J
    return J.reshape(-1, n).T @ MJ.reshape(-1, n)


def coriolis_matrix(J: np.ndarray, J_dot: np.ndarray, qd: np.ndarray, node_inertia: np.ndarray) -> np.ndarray:
    """C = Σ_n J_nᵀ (M_n J̇_n + coad_η M_n J_n + M_n ad_η J_n), η_n = J_n q̇."""
    n = J.shape[-1]
    eta = J @ qd
    MJ = node_inertia @ J
    inner = node_inertia @ (J_dot + se3.ad(eta) @ J) + se3.coad(eta) @ MJ
    return J.reshape(-1, n).T @ inner.reshape(-1, n)


def generalized_force(J: np.ndarray, wrenches: np.ndarray) -> np.ndarray:
    """Σ_n J_nᵀ W_n for section wrenches W (N, 6)."""
    return np.einsum("nai,na->i", J, wrenches)


def kinetic_energy(M: np.ndarray, qd: np.ndarray) -> float:
    """½ q̇ᵀ M q̇ (J)."""
    return 0.5 * float(qd @ M @ qd)


def mechanical_energy(
    g: np.ndarray,
    J: np.ndarray,
    massive: np.ndarray,
    node_inertia: np.ndarray,
    gravity: np.ndarray,
    K: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    point_wrenches=(),
) -> float:
    """½ q̇ᵀ M q̇ + ½ qᵀ K q − Σ_n m_n g·p_n − Σ f·p (J): kinetic, elastic, gravity (p_n the centre of mass of
    node n's inertia, from its m ĉ block) and the potential of the dead point forces without moment among
    ``point_wrenches`` ((wrench, node) pairs); ``g``, ``J`` at every node, ``node_inertia`` at the massive
    ones. Constant along a motion without damping and actuation."""
    J_m, g_m = J[massive], g[massive]
    mass = node_inertia[:, 3, 3]
    com = np.zeros((len(mass), 3))
    nz = mass > 0
    c_hat = node_inertia[nz, :3, 3:] / mass[nz, None, None]
    com[nz] = np.stack([c_hat[:, 2, 1], c_hat[:, 0, 2], c_hat[:, 1, 0]], axis=-1)
    p_com = g_m[:, :3, 3] + np.einsum("nij,nj->ni", g_m[:, :3, :3], com)
    potential = -float(np.sum(mass * (p_com @ gravity)))
    for wrench, node in point_wrenches:
        if not wrench.follower and not np.any(wrench.moment):
            potential -= float(wrench.force @ g[node][:3, 3])
    return kinetic_energy(mass_matrix(J_m, node_inertia), qd) + 0.5 * float(q @ K @ q) + potential
