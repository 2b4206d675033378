"""``RodModel``: a clamped Cosserat rod in the GVS parametrisation (DESIGN.md §4 public API).

The model is built once (grid, basis values, section matrices, K and D: Pinocchio's Model) and evaluated
at any (q, q̇, τ). Adding a tendon, body or point wrench invalidates the built part, rebuilt on next use.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

from . import compiled, kernels_arrays, se3
from .basis import StrainBasis
from .dynamics import Dynamics, coriolis_matrix, generalized_force, kinetic_energy, mass_matrix
from .kinematics import _MAGNUS_C, _ZANNA, Kinematics, RodGrid, forward_kinematics, jacobian_dot
from .loads import PointWrench, RigidBody, gravity_accelerations
from .tendons import Offset, Tendon, TendonSet

Property = float | Sequence[float] | Callable[[np.ndarray], np.ndarray]


def _evaluate(value: Property, s: np.ndarray, name: str, pair: bool = False) -> np.ndarray:
    """A section property at s: a constant, an (x, y) pair if ``pair``, or a callable of s; (N,) or (N, 2)."""
    out = np.asarray(value(s) if callable(value) else value, dtype=float)
    shape = (len(s), 2) if pair else (len(s),)
    if pair and out.shape in ((), (len(s),)):
        out = np.stack([np.broadcast_to(out, (len(s),))] * 2, axis=-1)
    out = np.broadcast_to(out, shape).copy()
    if not np.all(np.isfinite(out)) or np.any(out < 0.0):
        raise ValueError(f"section property {name} must be finite and >= 0, got {value}")
    return out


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
            _evaluate(value, np.array([0.0, 0.5, 1.0]), name, pair=name in ("EI", "GA"))
        self.gravity = np.asarray(gravity, dtype=float).reshape(3)
        if not np.all(np.isfinite(self.gravity)):
            raise ValueError(f"gravity must be a finite 3-vector in m/s², got {gravity}")
        self.reference_strain = reference_strain
        self.damping_time = float(damping_time)
        self.n_gauss = int(n_gauss) if n_gauss is not None else 2 * max(self.basis.orders.values()) + 4
        self.tendons: list[Tendon] = []
        self.bodies: list[RigidBody] = []
        self.wrenches: list[PointWrench] = []
        self.extra_stations: set[float] = set()
        self._built = False

    @classmethod
    def uniform(cls, **kwargs) -> RodModel:
        """A rod of uniform section (DESIGN.md §4); any property may still be a callable of s."""
        return cls(**kwargs)

    # -- building ---------------------------------------------------------------------------------------
    @property
    def n_dof(self) -> int:
        return self.basis.n_dof

    @property
    def n_tendons(self) -> int:
        return len(self.tendons)

    def add_tendon(self, offset: Offset, name: str = "") -> int:
        """A tendon anchored at the tip at ``offset`` (dx, dy) m in the cross-section (or a callable of s)."""
        self.tendons.append(Tendon(offset, name or f"tendon_{len(self.tendons) + 1}"))
        self._built = False
        return len(self.tendons) - 1

    def add_body(self, s: float, mass: float, inertia, com_offset=(0.0, 0.0, 0.0), name: str = "") -> int:
        """A rigid body welded at ``s``: mass kg, inertia about its centre of mass (3×3 or 3 values) kg·m²."""
        self._check_s(s)
        self.bodies.append(RigidBody(float(s), float(mass), inertia, com_offset, name))
        self._built = False
        return len(self.bodies) - 1

    def add_point_wrench(
        self, s: float, force=(0.0, 0.0, 0.0), moment=(0.0, 0.0, 0.0), follower: bool = False
    ) -> int:
        """A point force (N) and moment (N·m) at ``s``; dead (base frame) unless ``follower``."""
        self._check_s(s)
        self.wrenches.append(PointWrench(float(s), force, moment, follower))
        self._built = False
        return len(self.wrenches) - 1

    def add_station(self, s: float) -> None:
        """Make ``s`` a node of the grid, so that ``pose`` there needs no extra Magnus step."""
        self._check_s(s)
        self.extra_stations.add(float(s))
        self._built = False

    @staticmethod
    def _check_s(s: float) -> None:
        if not (np.isfinite(s) and 0.0 <= s <= 1.0):
            raise ValueError(f"s is the normalised arc length and must lie in [0, 1], got {s}")

    def _build(self) -> None:
        stations = sorted({b.s for b in self.bodies} | {w.s for w in self.wrenches} | self.extra_stations)
        grid = RodGrid(self.length, self.basis, self.n_gauss, tuple(stations), self.reference_strain)
        s = grid.s
        EI = _evaluate(self.section["EI"], s, "EI", pair=True)
        GA = _evaluate(self.section["GA"], s, "GA", pair=True)
        stiffness = np.column_stack(
            [
                EI[:, 0],
                EI[:, 1],
                _evaluate(self.section["GJ"], s, "GJ"),
                GA[:, 0],
                GA[:, 1],
                _evaluate(self.section["EA"], s, "EA"),
            ]
        )  # Σ = diag(EIx, EIy, GJ, GAx, GAy, EA)
        rho_A = _evaluate(self.section["rho_A"], s, "rho_A")
        rho_J = _evaluate(self.section["rho_J"], s, "rho_J")
        inertia = np.column_stack([rho_J / 2, rho_J / 2, rho_J, rho_A, rho_A, rho_A])  # M_s per unit length
        node_inertia = np.zeros((grid.n_nodes, 6, 6))
        node_inertia[:, range(6), range(6)] = grid.weights[:, None] * inertia
        for body in self.bodies:
            node_inertia[grid.node_index(body.s)] += body.spatial_inertia()
        self.grid = grid
        self.node_inertia_all = node_inertia
        self.massive = np.flatnonzero(np.abs(node_inertia).sum(axis=(1, 2)) > 0.0)
        self.node_inertia = node_inertia[self.massive]
        gauss = grid.gauss
        Phi_g = grid.Phi[gauss]
        w_g = grid.weights[gauss]
        self.K = np.einsum("g,gan,ga,gam->nm", w_g, Phi_g, stiffness[gauss], Phi_g)
        self.D = self.damping_time * self.K
        self.tendon_set = TendonSet(self.tendons, s[gauss], w_g, Phi_g, self.length)
        self._wrench_nodes = [grid.node_index(w.s) for w in self.wrenches]
        self._gauss_Phi, self._gauss_xi_star = Phi_g, grid.xi_star[gauss]
        self._kernel_arrays = kernels_arrays.pack(
            grid=grid,
            tendon_set=self.tendon_set,
            massive=self.massive,
            node_inertia=self.node_inertia,
            gravity=self.gravity,
            K=self.K,
            D=self.D,
        )
        self._kernel_tendons = kernels_arrays.RodArrays(*self._kernel_arrays).tendons
        self._workspace = (np.empty((grid.n_nodes, 4, 4)), np.empty((grid.n_nodes, 6, self.n_dof)))  # g, J
        self._built = True
        if self.use_compiled is None:
            compiled.path()  # the process's numerics path, decided before the first evaluation

    def ensure_built(self) -> None:
        if not self._built:
            self._build()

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
            compiled.kinematics(q, rates, self._kernel_arrays, g, J, J_dot)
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
        grid = self.grid
        k = int(np.searchsorted(grid.s, s, side="right") - 1)
        k = min(k, grid.n_nodes - 1)
        if abs(grid.s[k] - s) < 1e-12:
            return g[k].copy()
        q = np.asarray(q, dtype=float)
        h = (s - grid.s[k]) * self.length
        zanna_s = grid.s[k] + (s - grid.s[k]) * _ZANNA
        xi = self.basis(zanna_s) @ q + grid.reference_strain_at(zanna_s)
        Omega = h / 2 * (xi[0] + xi[1]) + _MAGNUS_C * h**2 * se3.ad(xi[0]) @ xi[1]
        return g[k] @ se3.exp_se3(Omega)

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

    def external_force(self, g: np.ndarray, J: np.ndarray) -> np.ndarray:
        """F(q): gravity on the rod and bodies plus point wrenches (eq. 17), for node poses and Jacobians."""
        return self._add_point_wrenches(g, J, generalized_force(J[self.massive], self.external_wrenches(g)))

    def _add_point_wrenches(
        self, g: np.ndarray, J: np.ndarray, F: np.ndarray, sign: float = 1.0
    ) -> np.ndarray:
        """F ± Σ J(s_i)ᵀ W_i of the point wrenches (``loads.PointWrench.section_wrench``), in place: what the
        compiled kernels leave out of F."""
        for wrench, node in zip(self.wrenches, self._wrench_nodes, strict=True):
            F += sign * (J[node].T @ wrench.section_wrench(g[node]))
        return F

    def dynamics(self, q, qd=None, tensions=None) -> Dynamics:
        """M, C, K, D, B, F (and tendon lengths, tip pose) at (q, q̇, τ) (eq. 12)."""
        q = self.check_q(q)
        qd = np.zeros(self.n_dof) if qd is None else self.check_q(qd, "qd")
        tensions = self.check_tensions(tensions)
        if self.compiled_now():
            return self._dynamics_compiled(q, qd, tensions)
        g, J_all, J_dot = self._poses_and_jacobians(q, qd[None])
        J = J_all[self.massive]
        J_dot = J_dot[0, self.massive]
        strain = self.gauss_strain(q)
        return Dynamics(
            M=mass_matrix(J, self.node_inertia),
            C=coriolis_matrix(J, J_dot, qd, self.node_inertia),
            K=self.K,
            D=self.D,
            B=self.tendon_set.actuation_matrix(strain),
            F=self.external_force(g, J_all),
            tendon_lengths=self.tendon_set.lengths(strain),
            tip_pose=g[-1].copy(),
            tensions=tensions,
        )

    def _dynamics_compiled(self, q: np.ndarray, qd: np.ndarray, tensions: np.ndarray) -> Dynamics:
        n, n_nodes, n_tendons = self.n_dof, self.grid.n_nodes, self.n_tendons
        g, J, J_dot = np.empty((n_nodes, 4, 4)), np.empty((n_nodes, 6, n)), np.empty((1, n_nodes, 6, n))
        M, C, F = np.empty((n, n)), np.empty((n, n)), np.empty(n)
        B, lengths = np.empty((n, n_tendons)), np.empty(n_tendons)
        compiled.assemble(q, qd, self._kernel_arrays, g, J, J_dot, M, C, F, B, lengths)
        self._add_point_wrenches(g, J, F)
        return Dynamics(M, C, self.K, self.D, B, F, lengths, g[-1].copy(), tensions)

    def inverse_dynamics(self, q, qd, qdd, tensions=None) -> np.ndarray:
        """M q̈ + C q̇ + D q̇ + K q − B τ − F, the residual of eq. 12 (zero along a motion of the model)."""
        q, qd, qdd = self.check_q(q), self.check_q(qd, "qd"), self.check_q(qdd, "qdd")
        return self.inverse_dynamics_unchecked(q, qd, qdd, self.check_tensions(tensions))

    def compiled_arguments(self) -> tuple:
        """What every compiled kernel takes after its state arguments: the model's constant arrays
        (``kernels_arrays.pack``), then the g, J workspace the kernel fills."""
        self.ensure_built()
        return (self._kernel_arrays, *self._workspace)

    def inverse_dynamics_unchecked(
        self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, tensions: np.ndarray
    ) -> np.ndarray:
        """``inverse_dynamics`` for inputs the caller has validated (float64 vectors of the right lengths):
        the integrators' inner loop, where the checks would cost as much as the evaluation."""
        if not self.compiled_now():
            dyn = self.dynamics(q, qd, tensions)
            return dyn.M @ qdd + (dyn.C + dyn.D) @ qd + dyn.K @ q - dyn.B @ tensions - dyn.F
        out = np.empty(self.basis.n_dof)
        compiled.inverse_dynamics(q, qd, qdd, tensions, *self.compiled_arguments(), out)
        g, J = self._workspace  # the kernel left the poses and Jacobians of this q there
        return self._add_point_wrenches(g, J, out, -1.0)

    def energy(self, q, qd) -> float:
        """Total mechanical energy ½q̇ᵀMq̇ + ½qᵀKq − Σ m g·p_com (J); constant without damping and actuation."""
        q, qd = self.check_q(q), self.check_q(qd, "qd")
        kin = self.kinematics(q)
        J = kin.J[self.massive]
        g = kin.g[self.massive]
        mass = self.node_inertia[:, 3, 3]
        com = np.zeros((len(mass), 3))
        nz = mass > 0
        c_hat = self.node_inertia[nz, :3, 3:] / mass[nz, None, None]
        com[nz] = np.stack([c_hat[:, 2, 1], c_hat[:, 0, 2], c_hat[:, 1, 0]], axis=-1)
        p_com = g[:, :3, 3] + np.einsum("nij,nj->ni", g[:, :3, :3], com)
        potential_gravity = -float(np.sum(mass * (p_com @ self.gravity)))
        for wrench, node in zip(self.wrenches, self._wrench_nodes, strict=True):
            if not wrench.follower and not np.any(wrench.moment):
                potential_gravity -= float(wrench.force @ kin.g[node][:3, 3])
        return (
            kinetic_energy(mass_matrix(J, self.node_inertia), qd)
            + 0.5 * float(q @ self.K @ q)
            + potential_gravity
        )

    # -- statics ----------------------------------------------------------------------------------------
    def equilibrium_residual(self, q, tensions, load_factor: float = 1.0, jacobian: bool = True):
        """r(q) = K q − λ (B(q) τ + F(q)) and, if asked, its analytic Jacobian ∂r/∂q."""
        q = self.check_q(q)
        g, J, dJ = self._poses_and_jacobians(q, np.eye(self.n_dof) if jacobian else None)  # dJ[k] = ∂J/∂q_k
        strain = self.gauss_strain(q)
        B = self.tendon_set.actuation_matrix(strain)
        F = self.external_force(g, J)
        residual = self.K @ q - load_factor * (B @ tensions + F)
        if not jacobian:
            return residual, None
        W = self.external_wrenches(g)
        n, massive = self.n_dof, self.massive
        dF = (dJ[:, massive].reshape(n, -1, n).transpose(0, 2, 1) @ W.reshape(-1)).T
        accel_derivative = np.zeros((len(massive), 6, n))
        Rtg = self.gravity @ g[massive, :3, :3]  # Rᵀ g per node
        accel_derivative[:, 3:] = se3.hat3(Rtg) @ J[massive, :3]
        JM = (self.node_inertia @ J[massive]).reshape(-1, n)
        dF += JM.T @ accel_derivative.reshape(-1, n)
        for wrench, node in zip(self.wrenches, self._wrench_nodes, strict=True):
            Wp = wrench.section_wrench(g[node])
            dF += (dJ[:, node].transpose(0, 2, 1) @ Wp).T
            dF += J[node].T @ wrench.section_wrench_derivative(g[node], J[node])
        dB = self.tendon_set.tension_stiffness(strain, tensions) if self.n_tendons else 0.0
        return residual, self.K - load_factor * (dB + dF)

    def statics(self, tensions=None, q0=None, **options) -> np.ndarray:
        """Equilibrium q under tensions, gravity, bodies and point wrenches (``statics.solve_statics``)."""
        from .statics import solve_statics

        self.ensure_built()
        return solve_statics(self, self.check_tensions(tensions), q0, **options).q
