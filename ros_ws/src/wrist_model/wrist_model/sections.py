"""A rod model's constant arrays at its grid nodes (part of Pinocchio's Model, computed once per model): the
section properties, their stiffness and inertia per unit length, and the inertia lumped at the nodes with the
rigid bodies folded in. Nothing here changes once computed (``freeze``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from typing import NamedTuple

import numpy as np

from .kinematics import RodGrid
from .loads import RigidBody

Property = float | Sequence[float] | Callable[[np.ndarray], np.ndarray]
PAIRED = ("EI", "GA")  # the properties given per bending / shear axis, as an (x, y) pair


def evaluate(value: Property, s: np.ndarray, name: str) -> np.ndarray:
    """A section property at s: a constant, an (x, y) pair for ``PAIRED`` ones, or a callable of s; (N,) or
    (N, 2). ValueError naming it if it is not finite and >= 0."""
    pair = name in PAIRED
    out = np.asarray(value(s) if callable(value) else value, dtype=float)
    shape = (len(s), 2) if pair else (len(s),)
    if pair and out.shape in ((), (len(s),)):
        out = np.stack([np.broadcast_to(out, (len(s),))] * 2, axis=-1)
    out = np.broadcast_to(out, shape).copy()
    if not np.all(np.isfinite(out)) or np.any(out < 0.0):
        raise ValueError(f"section property {name} must be finite and >= 0, got {value}")
    return out


def stiffness(section: dict, s: np.ndarray) -> np.ndarray:
    """Σ = diag(EIx, EIy, GJ, GAx, GAy, EA) at s, (N, 6) (N·m², N)."""
    EI, GA = evaluate(section["EI"], s, "EI"), evaluate(section["GA"], s, "GA")
    GJ, EA = evaluate(section["GJ"], s, "GJ"), evaluate(section["EA"], s, "EA")
    return np.column_stack([EI[:, 0], EI[:, 1], GJ, GA[:, 0], GA[:, 1], EA])


def rod_inertia(section: dict, grid: RodGrid) -> np.ndarray:
    """The rod's own inertia lumped at the nodes, (N, 6, 6): the quadrature weight (m) times the section
    inertia per unit length diag(ρJ/2, ρJ/2, ρJ, ρA, ρA, ρA) (kg·m, kg/m)."""
    rho_A = evaluate(section["rho_A"], grid.s, "rho_A")
    rho_J = evaluate(section["rho_J"], grid.s, "rho_J")
    inertia = np.column_stack([rho_J / 2, rho_J / 2, rho_J, rho_A, rho_A, rho_A])
    node_inertia = np.zeros((grid.n_nodes, 6, 6))
    node_inertia[:, range(6), range(6)] = grid.weights[:, None] * inertia
    return node_inertia


class LumpedInertia(NamedTuple):
    """The rod's inertia with its rigid bodies at the nodes (read-only arrays)."""

    all_nodes: np.ndarray  # (N, 6, 6) every node's spatial inertia, kg and kg·m²
    massive: np.ndarray  # (nm,) indices of the nodes with any
    node_inertia: np.ndarray  # (nm, 6, 6) theirs

    @classmethod
    def of(cls, grid: RodGrid, start: np.ndarray, bodies: Iterable[RigidBody]) -> LumpedInertia:
        """``start`` (N, 6, 6: ``rod_inertia``, or a lumped inertia with bodies already in) plus each body's
        spatial inertia at its node, in the bodies' order; a body off the grid's nodes raises KeyError naming
        its s."""
        node_inertia = start.copy()
        for body in bodies:
            node_inertia[grid.node_index(body.s)] += body.spatial_inertia()
        massive = np.flatnonzero(np.abs(node_inertia).sum(axis=(1, 2)) > 0.0)
        return cls(*freeze(node_inertia, massive, node_inertia[massive]))


def freeze(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """The arrays, made read-only in place: a model's constants, shared by every caller and every model
    derived from it (``RodModel.with_bodies``), cannot be written through any of them."""
    for array in arrays:
        array.flags.writeable = False
    return arrays
