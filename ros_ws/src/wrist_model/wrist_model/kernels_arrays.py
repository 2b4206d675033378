"""What the numba kernels take, packed by name: a model's constant arrays (one ``RodArrays``, built once per
model) and a θ-method step's state and settings (one ``ThetaStep`` per step).

A model hands the kernels all its constant arrays (grid, inertia, Gauss points, tendons, K, D) as one
argument, built by keyword here and read by field name in the kernels (``rod.h``, ``rod.K``), so no list of
twenty positional arguments has to be kept in the same order in two places; the integrator hands the Newton
kernel its step the same way. (se3's coefficient tables, the same for every model, are compiled into the
kernels: ``kernels_se3``.)

It crosses into numba as a plain tuple (``pack``) and becomes a ``RodArrays`` again on the kernel's first
line (``RodArrays(*packed)``, free at run time): numba types a plain tuple of arrays in C but a namedtuple
in Python, about 1 µs more per call on the integrator's hot path. This module imports no numba, so the
numpy path can build it too.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .kinematics import _MAGNUS_C


class TendonArrays(NamedTuple):
    """The strain basis and the tendons' geometry at the Gauss points (G points, nt tendons, n DOF): all that
    ``kernels_rod.tendon_lengths`` needs, so it unboxes only these at a call."""

    Phi_g: np.ndarray  # (G, 6, n) Φ at the Gauss points
    xi_g: np.ndarray  # (G, 6) ε* at the Gauss points
    w_g: np.ndarray  # (G,) Gauss weights, m
    A_t: np.ndarray  # (nt, G, 3, 6) A = [−d̂, I₃] of each tendon: its tangent is u = A ε + d′
    A_Phi: np.ndarray  # (nt, G, 3, n) A Φ
    d_prime: np.ndarray  # (nt, G, 3) d′(X), 1 (m/m)


class RodArrays(NamedTuple):
    """A model's constant arrays (K intervals, N = K + 1 nodes, n DOF)."""

    h: np.ndarray  # (K,) interval lengths, m
    Phi_zanna: np.ndarray  # (K, 2, 6, n) the strain basis Φ at the two Zanna points of each interval
    xi_star_zanna: np.ndarray  # (K, 2, 6) the reference strain ε* there
    magnus_c: float  # √3/12, the coefficient of the commutator in the 4th-order Magnus step
    massive: np.ndarray  # (nm,) indices of the nodes with inertia
    node_inertia: np.ndarray  # (nm, 6, 6) their lumped spatial inertia, kg and kg·m² (rod and bodies)
    gravity: np.ndarray  # (3,) m/s² in the base frame
    tendons: tuple  # a TendonArrays as a plain tuple (unpacked in a kernel by TendonArrays(*rod.tendons))
    K: np.ndarray  # (n, n) stiffness, generalised units
    D: np.ndarray  # (n, n) damping, = t_d K


class ThetaStep(NamedTuple):
    """One step of the θ-method's Newton iterations (``kernels_newton.theta_newton``; n DOF, nt tendons)."""

    q: np.ndarray  # (n,) q_n
    qd: np.ndarray  # (n,) v_n
    v_t: np.ndarray  # (n,) v_θ: the starting guess, overwritten with the solution
    tensions: np.ndarray  # (nt,) N: the given ones, the elastic tendons' overwritten with their step tension
    stiffness: np.ndarray  # (nt,) N/m of the elastic tendons, 0 for the others
    rest_length: np.ndarray  # (nt,) m where each elastic tendon goes slack
    max_tension: np.ndarray  # (nt,) N where it saturates
    jacobian_inverse: np.ndarray  # (n, n) the kept inverse of the Jacobian ∂G/∂v_θ (``integrators``)
    th: float  # θh, s
    h: float  # the step, s
    damping_extra: float  # θ_d / θ − 1
    tol: float  # on the update, relative to 1 + |v_θ|
    max_iterations: int


def pack_step(
    *,
    q,
    qd,
    v_t,
    tensions,
    stiffness,
    rest_length,
    max_tension,
    jacobian_inverse,
    th,
    h,
    damping_extra,
    tol,
    max_iterations,
) -> tuple:
    """The plain tuple ``theta_newton`` takes, ``tuple(ThetaStep(...))``, from its fields by keyword (a test
    holds the two orders equal; this is a sixth of the cost of building the ThetaStep, on every step)."""
    return (
        q, qd, v_t, tensions, stiffness, rest_length, max_tension, jacobian_inverse, th, h, damping_extra, tol,
        max_iterations,
    )  # fmt: skip


def _plain(arrays: tuple) -> tuple:
    """Each array a C-contiguous, writeable copy: the kernels' own (the model's arrays are read-only, a type
    the kernels are not compiled for)."""
    return tuple(np.array(value, order="C") if isinstance(value, np.ndarray) else value for value in arrays)


def pack(*, grid, tendon_set, massive, node_inertia, gravity, K, D) -> tuple:
    """The plain tuple the kernels take, from a ``kinematics.RodGrid``, a ``tendons.TendonSet`` on its
    Gauss points and the model's lumped inertia, gravity, K and D (keywords only). Every array C-contiguous,
    the one layout the kernels are compiled for (another would compile a new specialisation, for seconds,
    at run time). ``RodArrays(*pack(...)).tendons`` is what ``tendon_lengths`` takes."""
    gauss = grid.gauss
    tendons = TendonArrays(
        Phi_g=grid.Phi[gauss],
        xi_g=grid.xi_star[gauss],
        w_g=tendon_set.weights,
        A_t=tendon_set.A,
        A_Phi=tendon_set.A_Phi,
        d_prime=tendon_set.d_prime,
    )
    arrays = RodArrays(
        h=grid.h,
        Phi_zanna=grid.Phi_zanna,
        xi_star_zanna=grid.xi_star_zanna,
        magnus_c=float(_MAGNUS_C),
        massive=massive,
        node_inertia=node_inertia,
        gravity=gravity,
        tendons=_plain(tendons),
        K=K,
        D=D,
    )
    return _plain(arrays)


def with_inertia(packed: tuple, massive: np.ndarray, node_inertia: np.ndarray) -> tuple:
    """``packed`` with other lumped inertia (a model carrying other bodies), every other array shared."""
    return tuple(RodArrays(*packed)._replace(massive=np.array(massive), node_inertia=np.array(node_inertia)))
