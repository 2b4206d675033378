"""``RodModel``: a clamped Cosserat rod in the GVS parametrisation (DESIGN.md §4 public API).

Shaped like Pinocchio's Model/Data. The model is described (section, tendons, bodies, constant point
wrenches, stations) and then built, once, at its first evaluation: grid, basis values, section matrices, K,
D, the kernels' packed arrays. From then on it is immutable (its arrays read-only, ``add_*`` refused), so any
number of callers and threads may share it. What an evaluation writes lives in a ``Workspace`` (Data), one
per caller: ``workspace()`` makes one, and a call given none makes its own. Loads belong to the calls that
use them: tensions and point wrenches (``wrenches=``) are arguments; a body the rod carries only sometimes
(a payload) makes a derived model, ``with_bodies``, that shares every other array with this one.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence

import numpy as np

from . import compiled, kernels_arrays, sections
from .basis import StrainBasis
from .dynamics import Dynamics, coriolis_matrix, generalized_force, mass_matrix, mechanical_energy
from .kinematics import Kinematics, RodGrid, forward_kinematics, jacobian_dot, pose_at
from .loads import PointWrench, RigidBody, gravity_accelerations, wrench_nodes
from .sections import LumpedInertia, Property, freeze
from .tendons import Offset, Tendon, TendonSet
from .workspace import Workspace


def _ready(array, length: int) -> bool:
    """Whether ``array`` is already what the kernels take: a finite, C-contiguous, writeable float64 vector
    of ``length`` (a NaN or inf makes the sum non-finite)."""
    return (
        type(array) is np.ndarray
        and array.dtype == np.float64
        and array.shape == (length,)
        and array.flags.carray
        and bool(np.isfinite(array.sum()))
    )


class RodModel:
    """A rod clamped at s = 0 (the base frame), strain ε(s) = Φ(s) q + ε* (DESIGN.md §4 gives the arguments).

    ``damping_time`` t_d (s) sets Kelvin–Voigt damping Υ = t_d Σ (viscosity proportional to the moduli),
    hence D = t_d K. ``n_gauss`` is the number of Gauss points (default 2·max order + 4).
    The hot paths run compiled (``wrist_model.compiled``) when the process's numerics path is "numba":
    ``use_compiled`` None (the default) follows ``compiled.path()``, decided once per process at the first
    model build and fixed afterwards (numba if its kernels load or compile, numpy otherwise or with
    WRIST_MODEL_COMPILED=0). True (the kernels, compiling them on first use) and False (numpy) are explicit
    choices for one model, for comparisons and benchmarks. Both paths give the same results to round-off.
    """

    use_compiled: bool | None = None

    def compiled_now(self) -> bool:
        """Whether this evaluation goes through the compiled kernels (see the class docstring)."""
        if self.use_compiled is None:
            return compiled.path() == "numba"
        return bool(self.use_compiled) and compiled.AVAILABLE

    def __init__(
        self,
        length: float,
        EI: Property,
        GJ: Property,
        EA: Property,
        GA: Property,
        rho_A: Property,
        rho_J: Property,
        strains: Sequence[str] = ("kx", "ky"),
        order: int | Mapping[str, int] = 2,
        basis: str = "legendre",
        gravity: Sequence[float] = (0.0, 0.0, -9.81),
        reference_strain=(0.0, 0.0, 0.0, 0.0, 0.0, 1.0),
        damping_time: float = 0.0,
        n_gauss: int | None = None,
    ) -> None:
        if not (np.isfinite(length) and length > 0.0):
            raise ValueError(f"length must be a finite length > 0 m, got {length}")
        if not (np.isfinite(damping_time) and damping_time >= 0.0):
            raise ValueError(f"damping_time must be >= 0 s, got {damping_time}")
        self.length = float(length)
        self.basis = StrainBasis(strains, order, basis)
        self.section = {"EI": EI, "GJ": GJ, "EA": EA, "GA": GA, "rho_A": rho_A, "rho_J": rho_J}
        for name, value in self.section.items():
            sections.evaluate(value, np.array([0.0, 0.5, 1.0]), name)
        self.gravity = np.array(gravity, dtype=float).reshape(3)  # its own copy: frozen when built
        if not np.all(np.isfinite(self.gravity)):
            raise ValueError(f"gravity must be a finite 3-vector in m/s², got {gravity}")
        self.reference_strain = reference_strain
        self.damping_time = float(damping_time)
        self.n_gauss = int(n_gauss) if n_gauss is not None else 2 * max(self.basis.orders.values()) + 4
        self.tendons: Sequence[Tendon] = []
        self.bodies: Sequence[RigidBody] = []
        self.wrenches: Sequence[PointWrench] = []  # constant ones, part of the model (like gravity)
        self.extra_stations: set[float] = set()
        self._built = False

    @classmethod
    def uniform(cls, **kwargs) -> RodModel:
        """A rod of uniform section (DESIGN.md §4); any property may still be a callable of s."""
        return cls(**kwargs)

    # -- describing (before the first evaluation) -------------------------------------------------------
    @property
    def n_dof(self) -> int:
        return self.basis.n_dof

    @property
    def n_tendons(self) -> int:
        return len(self.tendons)

    def add_tendon(self, offset: Offset, name: str = "") -> int:
        """A tendon anchored at the tip at ``offset`` (dx, dy) m in the cross-section (or a callable of s)."""
        self._describing("add_tendon")
        self.tendons.append(Tendon(offset, name or f"tendon_{len(self.tendons) + 1}"))
        return len(self.tendons) - 1

    def add_body(self, s: float, mass: float, inertia, com_offset=(0.0, 0.0, 0.0), name: str = "") -> int:
        """A rigid body welded at ``s``: mass kg, inertia about its centre of mass (3×3 or 3 values) kg·m²."""
        self._describing("add_body")
        self._check_s(s)
        self.bodies.append(RigidBody(float(s), float(mass), inertia, com_offset, name))
        return len(self.bodies) - 1

    def add_point_wrench(
        self, s: float, force=(0.0, 0.0, 0.0), moment=(0.0, 0.0, 0.0), follower: bool = False
    ) -> int:
        """A constant point force (N) and moment (N·m) at ``s``, part of the model (a load of one call is
        an argument instead: ``wrenches=``); dead (base frame) unless ``follower``. ``s`` becomes a node."""
        self._describing("add_point_wrench")
        self._check_s(s)
        self.wrenches.append(PointWrench(float(s), force, moment, follower))
        return len(self.wrenches) - 1

    def add_station(self, s: float) -> None:
        """Make ``s`` a node of the grid: ``pose`` there needs no extra Magnus step, and a point wrench of a
        call (``wrenches=``) or a body of a derived model (``with_bodies``) may act there."""
        self._describing("add_station")
        self._check_s(s)
        self.extra_stations.add(float(s))

    def _describing(self, what: str) -> None:
        if self._built:
            raise RuntimeError(
                f"{what}: this rod model is built (it has been evaluated) and immutable, shared by whoever "
                "holds it; describe a new RodModel, or pass the load to the call (wrenches=) or derive a "
                "model that carries a body (with_bodies)"
            )

    @staticmethod
    def _check_s(s: float) -> None:
        if not (np.isfinite(s) and 0.0 <= s <= 1.0):
            raise ValueError(f"s is the normalised arc length and must lie in [0, 1], got {s}")

    def _build(self) -> None:
        stations = sorted({b.s for b in self.bodies} | {w.s for w in self.wrenches} | self.extra_stations)
        grid = RodGrid(self.length, self.basis, self.n_gauss, tuple(stations), self.reference_strain)
        gauss = grid.gauss
        Phi_g, w_g = grid.Phi[gauss], grid.weights[gauss]
        stiffness = sections.stiffness(self.section, grid.s)
        self.K = np.einsum("g,gan,ga,gam->nm", w_g, Phi_g, stiffness[gauss], Phi_g)
        self.D = self.damping_time * self.K
        self.tendons, self.bodies, self.wrenches = map(tuple, (self.tendons, self.bodies, self.wrenches))
        self.extra_stations = frozenset(self.extra_stations)
        self.tendon_set = TendonSet(list(self.tendons), grid.s[gauss], w_g, Phi_g, self.length)
        self._wrench_nodes = tuple((w, grid.node_index(w.s)) for w in self.wrenches)
        self._gauss_Phi, self._gauss_xi_star = Phi_g, grid.xi_star[gauss]
        self.grid = grid
        self._rod_inertia = sections.rod_inertia(self.section, grid)
        inertia = LumpedInertia.of(grid, self._rod_inertia, self.bodies)
        self._described = (self.bodies, inertia.all_nodes)  # what ``with_bodies`` adds to when it can
        self.kernel_arrays = kernels_arrays.pack(
            grid=grid,
            tendon_set=self.tendon_set,
            massive=inertia.massive,
            node_inertia=inertia.node_inertia,
            gravity=self.gravity,
            K=self.K,
            D=self.D,
        )  # private copies: the kernels' arrays, read by them only
        self._kernel_tendons = kernels_arrays.RodArrays(*self.kernel_arrays).tendons
        self.node_inertia_all, self.massive, self.node_inertia = inertia
        ts = self.tendon_set
        freeze(self.K, self.D, self.gravity, self._gauss_Phi, self._gauss_xi_star, self._rod_inertia)
        freeze(grid.s, grid.weights, grid.h, grid.Phi, grid.Phi_zanna, grid.xi_star, grid.xi_star_zanna)
        freeze(grid.gauss, ts.weights, ts.Phi, ts.d, ts.d_prime, ts.d_hat, ts.A, ts.A_Phi)
        self._built = True
        if self.use_compiled is None:
            compiled.path()  # the process's numerics path, decided before the first evaluation

    def ensure_built(self) -> None:
        if not self._built:
            self._build()

    def workspace(self) -> Workspace:
        """A new ``Workspace`` for this model (Pinocchio's ``model.createData()``): one per caller."""
        self.ensure_built()
        return Workspace(self.grid.n_nodes, self.n_dof)

    def with_bodies(self, bodies: Sequence[RigidBody]) -> RodModel:
        """A model of the same rod carrying ``bodies`` in place of this one's (each at a node of the grid:
        a body's station, a constant wrench's, ``add_station``'s, the base or the tip). It shares every other
        array with this model, so it costs the lumped inertia of the bodies it adds only; this one is unchanged."""
        self.ensure_built()
        bodies = tuple(bodies)
        start, added = self._rod_inertia, bodies
        described, lumped = self._described
        if len(bodies) >= len(described) and all(a is b for a, b in zip(described, bodies, strict=False)):
            start, added = lumped, bodies[len(described) :]  # the same sums, in the same order, done already
        try:
            inertia = LumpedInertia.of(self.grid, start, added)
        except KeyError as error:
            raise ValueError(f"with_bodies: {error.args[0]}") from None
        derived = copy.copy(self)
        derived.bodies = bodies
        derived.node_inertia_all, derived.massive, derived.node_inertia = inertia
        derived.kernel_arrays = kernels_arrays.with_inertia(
            self.kernel_arrays, inertia.massive, inertia.node_inertia
        )
        return derived

    # -- evaluation -------------------------------------------------------------------------------------
    def check_q(self, q, name: str = "q") -> np.ndarray:
        """``q`` as a finite float vector of length n_dof, or ValueError naming what is wrong.

        The vector is C-contiguous and writeable (a copy if ``q`` is not): the one array type the compiled
        kernels are compiled and cached for (a strided or read-only view would compile a new
        specialisation, for seconds, in the middle of a run)."""
        self.ensure_built()
        if _ready(q, self.n_dof):
            return q  # the common case, checked cheaply
        q = np.array(q, dtype=float).reshape(-1)
        if q.shape != (self.n_dof,):
            raise ValueError(f"{name} must have length n_dof = {self.n_dof}, got {q.shape[0]}")
        if not np.all(np.isfinite(q)):
            raise ValueError(f"{name} must be finite, got {q}")
        return q

    def check_tensions(self, tensions) -> np.ndarray:
        """``tensions`` as a finite, non-negative vector with one value per tendon (C-contiguous and
        writeable, as ``check_q``), or ValueError."""
        if _ready(tensions, self.n_tendons) and (self.n_tendons == 0 or tensions.min() >= 0.0):
            return tensions
        tensions = np.array([] if tensions is None else tensions, dtype=float).reshape(-1)
        if tensions.shape != (self.n_tendons,):
            raise ValueError(
                f"tensions must have one value per tendon ({self.n_tendons}), got {tensions.shape[0]}"
            )
        if not np.all(np.isfinite(tensions)):
            raise ValueError(f"tensions must be finite, got {tensions}")
        if np.any(tensions < 0.0):
            raise ValueError(f"tensions must be >= 0 N (tendons only pull), got {tensions}")
        return tensions

    def point_wrenches(self, wrenches: Sequence[PointWrench] = ()) -> tuple:
        """(wrench, node index) of the model's constant point wrenches and then of ``wrenches``, a call's
        own; ValueError for one that is not a ``loads.PointWrench`` at a node of the grid."""
        self.ensure_built()
        if not wrenches:
            return self._wrench_nodes
        return self._wrench_nodes + wrench_nodes(self.grid, wrenches)

    def kinematics(self, q) -> Kinematics:
        """Poses and Jacobians at every grid node (``self.grid.s``)."""
        self.ensure_built()
        return forward_kinematics(self.grid, self.check_q(q))

    def _poses_and_jacobians(self, q: np.ndarray, directions: np.ndarray | None = None):
        """(g, J, J̇ for each row of ``directions`` or None) at every node, compiled when possible."""
        grid = self.grid
        if self.compiled_now():
            n = self.n_dof
            rates = np.zeros((0, n)) if directions is None else np.ascontiguousarray(directions, dtype=float)
            g = np.empty((grid.n_nodes, 4, 4))
            J = np.empty((grid.n_nodes, 6, n))
            J_dot = np.empty((rates.shape[0], grid.n_nodes, 6, n))
            compiled.kinematics(q, rates, self.kernel_arrays, g, J, J_dot)
            return g, J, (J_dot if directions is not None else None)
        kin = forward_kinematics(grid, q)
        J_dot = jacobian_dot(grid, kin, directions) if directions is not None else None
        return kin.g, kin.J, J_dot

    def gauss_strain(self, q: np.ndarray) -> np.ndarray:
        """ε at the Gauss points, (G, 6)."""
        self.ensure_built()
        return self._gauss_Phi @ q + self._gauss_xi_star

    def pose(self, q, s: float = 1.0) -> np.ndarray:
        """4×4 pose of the section at ``s`` in the base frame (one extra Magnus step off the grid nodes)."""
        self._check_s(s)
        q = self.check_q(q)
        g, _, _ = self._poses_and_jacobians(q)
        return pose_at(self.grid, g, q, s)

    def tendon_lengths(self, q) -> np.ndarray:
        """l(q) per tendon (m)."""
        q = self.check_q(q)
        ts = self.tendon_set
        if self.compiled_now():
            out = np.empty(ts.n)
            compiled.tendon_lengths(q, self._kernel_tendons, out)
            return out
        return ts.lengths(self.gauss_strain(q))

    def actuation_matrix(self, q) -> np.ndarray:
        """B(q) = −(∂l/∂q)ᵀ (n_dof × n_tendons)."""
        q = self.check_q(q)
        return self.tendon_set.actuation_matrix(self.gauss_strain(q))

    def external_wrenches(self, g: np.ndarray) -> np.ndarray:
        """Section wrenches at the massive nodes from gravity, (n_massive, 6), for node poses ``g``."""
        return (self.node_inertia @ gravity_accelerations(g[self.massive], self.gravity)[..., None])[..., 0]

    def external_force(
        self, g: np.ndarray, J: np.ndarray, wrenches: Sequence[PointWrench] = ()
    ) -> np.ndarray:
        """F(q): gravity on the rod and bodies plus point wrenches (eq. 17), for node poses and Jacobians."""
        F = generalized_force(J[self.massive], self.external_wrenches(g))
        return self._add_point_wrenches(g, J, F, self.point_wrenches(wrenches))

    @staticmethod
    def _add_point_wrenches(
        g: np.ndarray, J: np.ndarray, F: np.ndarray, pairs, sign: float = 1.0
    ) -> np.ndarray:
        """F ± Σ J(s_i)ᵀ W_i of the point wrenches (``point_wrenches`` pairs;
        ``loads.PointWrench.section_wrench``), in place: what the compiled kernels leave out of F."""
        for wrench, node in pairs:
            F += sign * (J[node].T @ wrench.section_wrench(g[node]))
        return F

    def dynamics(self, q, qd=None, tensions=None, wrenches: Sequence[PointWrench] = ()) -> Dynamics:
        """M, C, K, D, B, F (and tendon lengths, tip pose) at (q, q̇, τ) (eq. 12), with the model's constant
        point wrenches and ``wrenches`` in F."""
        q = self.check_q(q)
        qd = np.zeros(self.n_dof) if qd is None else self.check_q(qd, "qd")
        return self._dynamics(q, qd, self.check_tensions(tensions), self.point_wrenches(wrenches))

    def _dynamics(self, q: np.ndarray, qd: np.ndarray, tensions: np.ndarray, pairs) -> Dynamics:
        """``dynamics`` for validated inputs and the (wrench, node) ``pairs`` of ``point_wrenches``."""
        if self.compiled_now():
            return self._dynamics_compiled(q, qd, tensions, pairs)
        g, J_all, J_dot = self._poses_and_jacobians(q, qd[None])
        J = J_all[self.massive]
        J_dot = J_dot[0, self.massive]
        strain = self.gauss_strain(q)
        F = generalized_force(J, self.external_wrenches(g))
        return Dynamics(
            M=mass_matrix(J, self.node_inertia),
            C=coriolis_matrix(J, J_dot, qd, self.node_inertia),
            K=self.K,
            D=self.D,
            B=self.tendon_set.actuation_matrix(strain),
            F=self._add_point_wrenches(g, J_all, F, pairs),
            tendon_lengths=self.tendon_set.lengths(strain),
            tip_pose=g[-1].copy(),
            tensions=tensions,
        )

    def _dynamics_compiled(self, q: np.ndarray, qd: np.ndarray, tensions: np.ndarray, pairs) -> Dynamics:
        n, n_nodes, n_tendons = self.n_dof, self.grid.n_nodes, self.n_tendons
        g, J, J_dot = np.empty((n_nodes, 4, 4)), np.empty((n_nodes, 6, n)), np.empty((1, n_nodes, 6, n))
        M, C, F = np.empty((n, n)), np.empty((n, n)), np.empty(n)
        B, lengths = np.empty((n, n_tendons)), np.empty(n_tendons)
        compiled.assemble(q, qd, self.kernel_arrays, g, J, J_dot, M, C, F, B, lengths)
        self._add_point_wrenches(g, J, F, pairs)
        return Dynamics(M, C, self.K, self.D, B, F, lengths, g[-1].copy(), tensions)

    def inverse_dynamics(
        self,
        q,
        qd,
        qdd,
        tensions=None,
        wrenches: Sequence[PointWrench] = (),
        workspace: Workspace | None = None,
    ) -> np.ndarray:
        """M q̈ + C q̇ + D q̇ + K q − B τ − F, the residual of eq. 12 (zero along a motion of the model)."""
        q, qd, qdd = self.check_q(q), self.check_q(qd, "qd"), self.check_q(qdd, "qdd")
        tensions = self.check_tensions(tensions)
        return self.inverse_dynamics_unchecked(q, qd, qdd, tensions, workspace, self.point_wrenches(wrenches))

    def inverse_dynamics_unchecked(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        qdd: np.ndarray,
        tensions: np.ndarray,
        workspace: Workspace | None = None,
        pairs: tuple | None = None,
    ) -> np.ndarray:
        """``inverse_dynamics`` for inputs the caller has validated (float64 vectors of the right lengths):
        the integrators' inner loop, where the checks would cost as much as the evaluation. The kernel
        writes the poses and Jacobians into ``workspace`` (a new one if None); ``pairs`` are the point
        wrenches (``point_wrenches``; None: the model's own)."""
        pairs = self._wrench_nodes if pairs is None else pairs
        if workspace is not None:
            workspace.check(self)
        if not self.compiled_now():
            dyn = self._dynamics(q, qd, tensions, pairs)
            return dyn.M @ qdd + (dyn.C + dyn.D) @ qd + dyn.K @ q - dyn.B @ tensions - dyn.F
        workspace = self.workspace() if workspace is None else workspace
        out = np.empty(self.basis.n_dof)
        compiled.inverse_dynamics(q, qd, qdd, tensions, self.kernel_arrays, workspace.g, workspace.J, out)
        # the kernel left the poses and Jacobians of this q in the workspace
        return self._add_point_wrenches(workspace.g, workspace.J, out, pairs, -1.0)

    def energy(self, q, qd, wrenches: Sequence[PointWrench] = ()) -> float:
        """Total mechanical energy ½q̇ᵀMq̇ + ½qᵀKq − Σ m g·p_com − Σ f·p of the dead point forces (J); constant
        without damping and actuation."""
        q, qd = self.check_q(q), self.check_q(qd, "qd")
        kin = self.kinematics(q)
        pairs = self.point_wrenches(wrenches)
        return mechanical_energy(
            kin.g, kin.J, self.massive, self.node_inertia, self.gravity, self.K, q, qd, pairs
        )

    # -- statics ----------------------------------------------------------------------------------------
    def equilibrium_residual(
        self,
        q,
        tensions,
        load_factor: float = 1.0,
        jacobian: bool = True,
        wrenches: Sequence[PointWrench] = (),
    ):
        """r(q) = K q − λ (B(q) τ + F(q)) and, if asked, its analytic Jacobian ∂r/∂q
        (``statics.equilibrium_residual``), with the model's point wrenches and ``wrenches`` in F."""
        from .statics import equilibrium_residual

        q = self.check_q(q)
        return equilibrium_residual(self, q, tensions, load_factor, jacobian, self.point_wrenches(wrenches))

    def statics(self, tensions=None, q0=None, wrenches: Sequence[PointWrench] = (), **options) -> np.ndarray:
        """Equilibrium q under tensions, gravity, bodies, the model's point wrenches and ``wrenches``
        (``statics.solve_statics``; ``options`` are its tolerances and budgets)."""
        from .statics import solve_statics

        self.ensure_built()
        return solve_statics(self, self.check_tensions(tensions), q0, wrenches=wrenches, **options).q
