"""ROS-free core of the model node: validate requests, evaluate the wrist model, count what happened.

Every request gets an answer: either the result, or ``success=False`` with a message that names the field
and says what was expected. Nothing raised by the model escapes (the node never dies on input), and no
answer lies: a request outside the wrist's physical domain (``RequestLimits``) is refused before anything is
computed, and a result that is not finite or leaves that domain is a failure with the reason, never a
success. Statics run under a time budget.

Thread safety: any number of callers may run at once. They share one model, which is immutable
(``rod``): every evaluation writes only its own arrays, and a statics request's payload is an argument of
its solve (``WristModel.statics(payload_mass=)``), never a change of the model. The counters and the
configuration the markers show are guarded by a lock (``stats_snapshot``).
"""

from __future__ import annotations

import copy
import math
import threading
import time
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from . import markers
from .wrist import WristModel

PAYLOAD_MARGIN = 2.0  # the payload bound is this many times the hand's design payload (hand.max_payload)
RATE_TIME = 1e-3  # s: no strain sweeps its whole range faster (the stiffest mode of the wrist: 1/ω ≈ 1.5 ms)
STATICS_TIME_BUDGET = 0.25  # s of wall time per statics request (a typical solve: 1-3 ms, a hard one ~20)
STRAIN_NAMES = ("κx", "κy", "κz", "νx", "νy", "νz")  # the six strains, in the model's order


class RequestError(ValueError):
    """A request field is malformed (wrong length, not finite, out of range)."""


class ResultError(RuntimeError):
    """The model's answer is not finite or leaves the wrist's domain: reported as a failure, not a result."""


@dataclass(frozen=True)
class RequestLimits:
    """The physical domain of requests and results, derived from the wrist description (``from_wrist``).

    * tensions: 0 ≤ τ ≤ ``max_tension``, the motors' stall tension motors.max_torque / motors.spool_radius
      (43.75 N for the default wrist; the plant saturates there too): no motor can pull harder.
    * payload: 0 ≤ m ≤ ``max_payload_mass``, ``PAYLOAD_MARGIN`` × hand.max_payload (2 × 0.5 = 1 kg).
    * configuration q (requests and statics results): at every grid node the stretch of the section's rim,
      ν ± |κ_xy| r with r the disc radius, lies in [``min_stretch``, ``max_stretch``]. ``min_stretch`` =
      disc_thickness / pitch (0.2: the gap between two discs closed, rim on rim; the model has no contact),
      ``max_stretch`` = 1 + disc_gap / pitch (1.8: the gap doubled). Torsion |κ_z| ≤ ``max_curvature`` =
      (1 − min_stretch) / r (16 /m, the bending that closes a rim at rest length), shear |ν_x|, |ν_y| ≤ 1.
    * rates q̇: no strain rate sweeps its whole range in less than ``RATE_TIME`` (1 ms).
    """

    max_tension: float  # N
    max_payload_mass: float  # kg
    disc_radius: float  # m
    min_stretch: float
    max_stretch: float
    max_curvature: float  # 1/m
    max_shear: float = 1.0
    rate_time: float = RATE_TIME  # s
    statics_time_budget: float = STATICS_TIME_BUDGET  # s

    @classmethod
    def from_wrist(cls, model: WristModel, **overrides) -> RequestLimits:
        """The limits of ``model``'s description; ``overrides`` (None values ignored) replace any field."""
        config = model.config
        geometry, motors = config["geometry"], config["motors"]
        radius = float(geometry["disc_radius"])
        min_stretch = float(geometry["disc_thickness"]) / model.pitch
        limits = cls(
            max_tension=float(motors["max_torque"]) / float(motors["spool_radius"]),
            max_payload_mass=PAYLOAD_MARGIN * float(config["hand"]["max_payload"]),
            disc_radius=radius,
            min_stretch=min_stretch,
            max_stretch=1.0 + float(geometry["disc_gap"]) / model.pitch,
            max_curvature=(1.0 - min_stretch) / radius,
        )
        changes = {k: float(v) for k, v in overrides.items() if v is not None}
        for name, value in changes.items():
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"request limit {name} must be finite and > 0, got {value}")
        return replace(limits, **changes)

    def strain_violation(self, strain: np.ndarray, s: np.ndarray) -> str:
        """'' if the strains (N, 6) at the nodes s (N,) lie in the domain, else what leaves it and where."""
        if not np.all(np.isfinite(strain)):
            return "its strains are not finite (the coordinates overflow)"
        bend = np.hypot(strain[:, 0], strain[:, 1])
        stretch = strain[:, 5]
        rim_low, rim_high = stretch - bend * self.disc_radius, stretch + bend * self.disc_radius
        shear = np.abs(strain[:, 3:5]).max(axis=1)
        checks = (
            (
                rim_low < self.min_stretch,
                rim_low,
                f"the rim stretch ν − |κ| r falls below {self.min_stretch:.3g} "
                "(the discs' rims would touch; the model has no contact)",
            ),
            (
                rim_high > self.max_stretch,
                rim_high,
                f"the rim stretch ν + |κ| r exceeds {self.max_stretch:.3g} (a gap more than doubled)",
            ),
            (
                np.abs(strain[:, 2]) > self.max_curvature,
                strain[:, 2],
                f"the torsion exceeds {self.max_curvature:.3g} /m",
            ),
            (shear > self.max_shear, shear, f"the shear exceeds {self.max_shear:.3g}"),
        )
        for bad, value, what in checks:
            if np.any(bad):
                k = int(np.argmax(bad))
                return f"at s = {s[k]:.3g} {what}: {value[k]:.4g}"
        return ""

    def rate_violation(self, strain_rate: np.ndarray, s: np.ndarray) -> str:
        """'' if the strain rates (N, 6) at the nodes are within the rate bound, else what exceeds it."""
        bending = 2.0 * self.max_curvature / self.rate_time
        stretching = (self.max_stretch - self.min_stretch) / self.rate_time
        bound = np.array([bending, bending, bending, stretching, stretching, stretching])
        if not np.all(np.isfinite(strain_rate)):
            return "its strain rates are not finite (the rates overflow)"
        bad = np.abs(strain_rate) > bound
        if not np.any(bad):
            return ""
        k, component = np.unravel_index(int(np.argmax(bad)), bad.shape)
        return (
            f"at s = {s[k]:.3g} the rate of {STRAIN_NAMES[component]} is {strain_rate[k, component]:.4g} /s, "
            f"beyond {bound[component]:.4g} /s (its whole range in {self.rate_time * 1e3:.3g} ms)"
        )


@dataclass
class DynamicsAnswer:
    success: bool
    message: str = ""
    M: np.ndarray | None = None
    C: np.ndarray | None = None
    K: np.ndarray | None = None
    D: np.ndarray | None = None
    B: np.ndarray | None = None
    F: np.ndarray | None = None
    tendon_lengths: np.ndarray | None = None
    tip_pose: np.ndarray | None = None


@dataclass
class StaticsAnswer:
    success: bool
    message: str = ""
    q: np.ndarray | None = None
    tip_pose: np.ndarray | None = None
    angles: tuple[float, float, float] = (0.0, 0.0, 0.0)  # flexion, deviation, torsion (rad)
    tendon_lengths: np.ndarray | None = None


@dataclass
class ServiceStats:
    calls: Counter = field(default_factory=Counter)
    refused: Counter = field(default_factory=Counter)  # by service
    last_error: str = ""
    last_duration: dict = field(default_factory=dict)  # s, by service


def _vector(values, name: str, length: int) -> np.ndarray:
    array = np.asarray(list(values), dtype=float)
    if array.shape != (length,):
        raise RequestError(f"{name} must have {length} values, got {array.shape[0]}")
    if not np.all(np.isfinite(array)):
        raise RequestError(f"{name} must be finite (no NaN or inf), got {array.tolist()}")
    return array


def _finite(name: str, value) -> None:
    if not np.all(np.isfinite(value)):
        raise ResultError(f"the model's {name} is not finite (NaN or inf): no result")


class ModelService:
    """Holds the wrist model and answers compute_dynamics / compute_statics requests."""

    def __init__(
        self, model: WristModel, statics_tolerance: float = 1e-10, limits: RequestLimits | None = None
    ) -> None:
        self.statics_tolerance = statics_tolerance
        self.stats = ServiceStats()
        self._lock = threading.Lock()
        self.set_model(model, limits)

    def set_model(self, model: WristModel, limits: RequestLimits | None = None) -> None:
        """Use ``model`` from the next request on; limits default to its own."""
        self.limits = limits or RequestLimits.from_wrist(model)
        self.model = model
        self.last_q = np.zeros(model.n_dof)  # shown by the markers; only ever a configuration in the domain

    def stats_snapshot(self) -> ServiceStats:
        """A copy of the counters, consistent (taken under their lock) while requests run."""
        with self._lock:
            return copy.deepcopy(self.stats)

    # -- requests ---------------------------------------------------------------------------------------
    def _tensions(self, values) -> np.ndarray:
        tensions = _vector(values, "tensions", self.model.n_tendons)
        if np.any(tensions < 0.0):
            raise RequestError(f"tensions must be >= 0 N (tendons only pull), got {tensions.tolist()}")
        limit = self.limits.max_tension
        if np.any(tensions > limit):
            k = int(np.argmax(tensions > limit))
            raise RequestError(
                f"tensions[{k}] = {tensions[k]:.4g} N exceeds {limit:.4g} N, the motors' stall tension "
                "(motors.max_torque / motors.spool_radius): no motor can pull harder"
            )
        return tensions

    def _configuration(self, model: WristModel, q, qd) -> tuple[np.ndarray, np.ndarray]:
        n = model.n_dof
        q_vec, qd_vec = _vector(q, "q", n), _vector(qd, "qd", n)
        grid = model.grid
        violation = self.limits.strain_violation(grid.Phi @ q_vec + grid.xi_star, grid.s)
        if violation:
            raise RequestError(f"q is outside the wrist's domain: {violation}")
        violation = self.limits.rate_violation(grid.Phi @ qd_vec, grid.s)
        if violation:
            raise RequestError(f"qd is outside the wrist's domain: {violation}")
        return q_vec, qd_vec

    def _payload(self, payload_mass) -> float:
        payload = float(payload_mass)
        if not math.isfinite(payload) or payload < 0.0:
            raise RequestError(f"payload_mass must be finite and >= 0 kg, got {payload_mass}")
        limit = self.limits.max_payload_mass
        if payload > limit:
            raise RequestError(
                f"payload_mass {payload:.4g} kg exceeds {limit:.4g} kg ({PAYLOAD_MARGIN:g} x the hand's design "
                "payload, hand.max_payload)"
            )
        return payload

    def _refuse(self, service: str, error: Exception) -> str:
        message = str(error) or type(error).__name__
        with self._lock:
            self.stats.refused[service] += 1
            self.stats.last_error = f"{service}: {message}"
        return message

    def _count(self, service: str) -> None:
        with self._lock:
            self.stats.calls[service] += 1

    def _done(self, service: str, start: float, q: np.ndarray) -> None:
        with self._lock:
            self.stats.last_duration[service] = time.perf_counter() - start
            self.last_q = q

    # -- services ---------------------------------------------------------------------------------------
    def compute_dynamics(self, q, qd, tensions) -> DynamicsAnswer:
        """M, C, K, D, B, F, tendon lengths and tip pose at (q, q̇, τ)."""
        self._count("compute_dynamics")
        start = time.perf_counter()
        model = self.model
        try:
            q_vec, qd_vec = self._configuration(model, q, qd)
            dyn = model.dynamics(q_vec, qd_vec, self._tensions(tensions))
            for name in ("M", "C", "K", "D", "B", "F", "tendon_lengths", "tip_pose"):
                _finite(name, getattr(dyn, name))
            if np.any(dyn.tendon_lengths <= 0.0):
                raise ResultError(f"the model's tendon lengths are not all positive: {dyn.tendon_lengths}")
            try:
                np.linalg.cholesky(dyn.M)
            except np.linalg.LinAlgError:
                raise ResultError("the model's mass matrix is not positive definite: no result") from None
        except Exception as error:  # every request gets an answer; the message says what was wrong
            return DynamicsAnswer(False, self._refuse("compute_dynamics", error))
        self._done("compute_dynamics", start, q_vec)
        return DynamicsAnswer(
            True, "", dyn.M, dyn.C, dyn.K, dyn.D, dyn.B, dyn.F, dyn.tendon_lengths, dyn.tip_pose
        )

    def compute_statics(self, tensions, payload_mass: float) -> StaticsAnswer:
        """Equilibrium q, tip pose, wrist angles and tendon lengths under τ and a payload at the hand."""
        self._count("compute_statics")
        start = time.perf_counter()
        model = self.model
        try:
            tension_vec = self._tensions(tensions)
            payload = self._payload(payload_mass)
            q = model.statics(
                tension_vec,
                payload_mass=payload,
                tol=self.statics_tolerance,
                time_budget=self.limits.statics_time_budget,
            )  # StaticsConvergenceError (and StaticsBudgetError) messages say how far it got
            _finite("equilibrium q", q)
            grid = model.grid
            violation = self.limits.strain_violation(grid.Phi @ q + grid.xi_star, grid.s)
            if violation:
                raise ResultError(f"the equilibrium is outside the wrist's domain: {violation}")
            tip_pose, angles = model.pose(q, 1.0), model.wrist_angles(q)
            lengths = model.tendon_lengths(q)
            for name, value in (
                ("tip pose", tip_pose),
                ("wrist angles", angles),
                ("tendon lengths", lengths),
            ):
                _finite(name, value)
        except Exception as error:
            return StaticsAnswer(False, self._refuse("compute_statics", error))
        self._done("compute_statics", start, q)
        return StaticsAnswer(True, "", q, tip_pose, angles, lengths)

    def geometry(self, q=None) -> dict[str, np.ndarray] | None:
        """Disc poses, backbone points and tendon paths at ``q`` (default: the last configuration computed)
        for the markers (``markers.wrist_geometry``); None if any of it is not finite."""
        model = self.model
        q = self.last_q if q is None else q
        if np.shape(q) != (model.n_dof,):  # the model was just swapped: show its rest shape
            q = np.zeros(model.n_dof)
        return markers.wrist_geometry(model, q)


def tension_problem(model: WristModel, values: Mapping) -> str | None:
    """Why ``values["max_tension"]`` (N; 0 = derived) does not fit the motors of ``model``'s description, or
    None: a bound at or below the pretension refuses the tensions every tendon rests at, one above the stall
    tension admits tensions no motor can pull. ``values["wrist_config"]`` names the description ('' = the
    package's)."""
    limit = values["max_tension"]
    if limit == 0.0:
        return None
    motors = model.config["motors"]
    pretension = float(motors["pretension"])
    stall = float(motors["max_torque"]) / float(motors["spool_radius"])
    if pretension < limit <= stall:
        return None
    wrist = values["wrist_config"] or "wrist_model's config/wrist.yaml"
    return (
        f"max_tension ({limit} N) must be above the pretension ({pretension:g} N, motors.pretension) and at "
        f"most the stall tension ({stall:.2f} N, motors.max_torque / motors.spool_radius) of wrist_config "
        f"({wrist}); 0 = the stall tension"
    )
