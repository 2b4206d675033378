"""External loads: gravity, rigid bodies attached at stations, point wrenches (paper eq. 17).

A body's spatial inertia about its section origin, in the section frame, for twists [ω; v]
(kinetic energy ½ ηᵀ M η with the centre of mass at c):

    M_b = [[I_c − m ĉ ĉ, m ĉ], [−m ĉ, m I₃]].

Gravity acts on a node of inertia M_n as the wrench M_n [0; Rᵀ g] (the uniform field is the acceleration
[0; Rᵀ g] of the section origin); a dead point wrench is fixed in the base frame, W = [Rᵀ m; Rᵀ f], a follower
one is fixed in the section frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import se3


@dataclass
class RigidBody:
    """A rigid body welded to the section at ``s`` (disc, hand, payload)."""

    s: float
    mass: float  # kg
    inertia: np.ndarray  # 3×3 about the centre of mass, section frame, kg·m²
    com_offset: np.ndarray  # centre of mass in the section frame, m
    name: str = ""

    def __post_init__(self) -> None:
        self.inertia = np.asarray(self.inertia, dtype=float)
        if self.inertia.shape == (3,):
            self.inertia = np.diag(self.inertia)
        self.com_offset = np.asarray(self.com_offset, dtype=float).reshape(3)
        if not (np.isfinite(self.mass) and self.mass >= 0.0):
            raise ValueError(f"body {self.name!r}: mass must be finite and >= 0 kg, got {self.mass}")
        if self.inertia.shape != (3, 3) or not np.all(np.isfinite(self.inertia)):
            raise ValueError(f"body {self.name!r}: inertia must be a finite 3x3 matrix or 3 principal values")
        if np.min(np.linalg.eigvalsh((self.inertia + self.inertia.T) / 2)) < -1e-15:
            raise ValueError(f"body {self.name!r}: inertia must be positive semi-definite")

    def spatial_inertia(self) -> np.ndarray:
        """M_b (6×6) about the section origin (module docstring)."""
        c_hat = se3.hat3(self.com_offset)
        M = np.zeros((6, 6))
        M[:3, :3] = self.inertia - self.mass * c_hat @ c_hat
        M[:3, 3:] = self.mass * c_hat
        M[3:, :3] = -self.mass * c_hat
        M[3:, 3:] = self.mass * np.eye(3)
        return M


@dataclass
class PointWrench:
    """A concentrated force (N) and moment (N·m) at ``s``: dead (base frame) or follower (section frame)."""

    s: float
    force: np.ndarray
    moment: np.ndarray
    follower: bool = False

    def __post_init__(self) -> None:
        self.force = np.asarray(self.force, dtype=float).reshape(3)
        self.moment = np.asarray(self.moment, dtype=float).reshape(3)
        if not (np.all(np.isfinite(self.force)) and np.all(np.isfinite(self.moment))):
            raise ValueError("point wrench force and moment must be finite")

    def section_wrench(self, g: np.ndarray) -> np.ndarray:
        """W = [m; f] in the section frame at pose ``g``."""
        if self.follower:
            return np.concatenate([self.moment, self.force])
        Rt = g[:3, :3].T
        return np.concatenate([Rt @ self.moment, Rt @ self.force])

    def section_wrench_derivative(self, g: np.ndarray, J: np.ndarray) -> np.ndarray:
        """∂W/∂q (6×n): zero for a follower, [hat(Rᵀm) J_ω; hat(Rᵀf) J_ω] for a dead load."""
        if self.follower:
            return np.zeros((6, J.shape[1]))
        Rt = g[:3, :3].T
        J_omega = J[:3]
        return np.vstack([se3.hat3(Rt @ self.moment) @ J_omega, se3.hat3(Rt @ self.force) @ J_omega])


def gravity_accelerations(g: np.ndarray, gravity: np.ndarray) -> np.ndarray:
    """[0; Rᵀ g] at every node, (N, 6)."""
    out = np.zeros((g.shape[0], 6))
    out[:, 3:] = np.einsum("nji,j->ni", g[:, :3, :3], gravity)
    return out


def wrench_nodes(grid, wrenches) -> tuple:
    """(wrench, node index) of each of ``wrenches`` on a ``kinematics.RodGrid``; ValueError for one that is
    not a ``PointWrench`` or not at a node."""
    out = []
    for wrench in wrenches:
        if not isinstance(wrench, PointWrench):
            raise ValueError(f"wrenches must be loads.PointWrench values, got {wrench!r}")
        try:
            out.append((wrench, grid.node_index(wrench.s)))
        except KeyError:
            raise ValueError(
                f"a point wrench at s = {wrench.s} needs a node of the grid there: add_station({wrench.s}) when "
                f"describing the model (nodes at s = {np.round(grid.s, 6).tolist()})"
            ) from None
    return tuple(out)
