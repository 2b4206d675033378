"""Compiled (numba) evaluation of the hot paths: g, J and J̇ at every node in one pass, M, C, F, B, the
inverse dynamics, the θ-method's Newton iterations and the tendon lengths; which path a process takes.

The kernels (``kernels_rod``, ``kernels_newton``, from the building blocks of ``kernels_se3``) are the
formulas of ``kinematics``, ``dynamics``, ``loads`` and ``tendons`` (see there for the equations), written as
loops over the intervals so that the sequential recursion costs no Python overhead. They take a model's
constant arrays as one argument (``kernels_arrays.pack``) and evaluate the coefficient tables of ``se3``,
compiled in, so both paths share the closed forms and series. numba is an optional dependency; the numpy
functions remain the reference and the fallback, and the tests check that both agree. This module
re-exports the kernels (``KERNELS``) under the names the models call.

**One numerics path per process.** ``path()`` is "numba" or "numpy", decided once, before the process's
first model evaluation (``RodModel`` asks for it when it is first built), and never changed afterwards:

* ``WRIST_MODEL_COMPILED=0`` in the environment: "numpy" (numba is then not even imported);
* numba not importable: "numpy";
* otherwise every kernel is loaded from numba's on-disk cache, or compiled into it, for the argument types
  the models use (``exercise_kernels``), synchronously in the calling thread: "numba" if that works; if it
  raises, one warning naming the error is logged and the process uses "numpy" for its whole life.

``make setup`` fills the cache (``python -m wrist_model.warm_kernels``), so that in a node this costs the
cache load (about a second) instead of a compilation (tens of seconds; more on a busy machine).

**The cache and the kernels' sources.** numba checks a cached function against its own source file only,
not against the files of the functions it calls nor the globals it compiled in as constants (documented
limitations of its cache). The kernels call the helpers of ``kernels_se3``, unpack
``kernels_arrays.RodArrays`` and compile in se3's tables, so a change there alone would leave the old
machine code in use. On import, this module therefore compares a digest of those sources
(``KERNEL_SOURCES``) with the one kept next to numba's cache, and where they differ it empties the cache of
every kernel and helper, which then compile afresh.
"""

from __future__ import annotations

import hashlib
import importlib
import logging
import os
import threading
import time
from dataclasses import dataclass
from pathlib import Path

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
# What the kernels are compiled from: their own modules, and se3, whose tables they compile in as constants.
# A digest of these sources is kept next to numba's cache (``forget_stale_kernels``).
KERNEL_MODULES = ("kernels_arrays", "kernels_se3", "kernels_rod", "kernels_newton")
KERNEL_SOURCES = (*KERNEL_MODULES, "se3")
_DIGEST_FILE = "wrist_model_kernels.sha256"


@dataclass(frozen=True)
class Decision:
    """How the process's numerics path was decided."""

    path: str  # "numba" or "numpy"
    reason: str  # why, in a few words (for logs)
    seconds: float = 0.0  # time spent loading or compiling the kernels
    loaded: int = 0  # kernel specialisations loaded from the on-disk cache
    compiled: int = 0  # kernel specialisations compiled (and written to the cache)
    cache_path: str = ""  # where numba keeps the cache of the kernels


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
    from the cache) for the argument types the models pass. Raises what numba raises.

    ``kinematics`` goes first and on its own (``equilibrium_residual``): ``assemble`` calls it too, and a
    kinematics that does not compile is then found before any other kernel has compiled."""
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
    rod.equilibrium_residual(q, np.array([1.0]))  # kinematics (n_dof directions)
    rod.dynamics(q, q, [1.0])  # assemble (with kinematics along one rate direction)
    rod.inverse_dynamics(q, q, q, [1.0])  # inverse_dynamics
    rod.tendon_lengths(q)  # tendon_lengths
    ImplicitIntegrator(rod, 0.01).step(q, q, [1.0])  # theta_newton


def sources_digest() -> str:
    """sha256 of the sources of ``KERNEL_SOURCES``: what the kernels in numba's cache were compiled from."""
    digest = hashlib.sha256()
    for name in KERNEL_SOURCES:
        digest.update(Path(__file__).with_name(f"{name}.py").read_bytes())
    return digest.hexdigest()


def dispatchers() -> list:
    """Every numba function (kernel or helper) defined in ``KERNEL_MODULES``."""
    out = []
    for name in KERNEL_MODULES:
        module = importlib.import_module(f".{name}", __package__)
        for value in vars(module).values():
            if (
                isinstance(value, numba.core.dispatcher.Dispatcher)
                and value.py_func.__module__ == module.__name__
            ):
                out.append(value)
    return out


def forget_stale_kernels() -> bool:
    """Empty the on-disk cache of every kernel and helper if it holds any compiled from other sources than
    these (module docstring); True if it did. Nothing is compiled here, and an empty cache stays empty."""
    found = dispatchers()
    cache = Path(found[0].stats.cache_path)
    marker = cache / _DIGEST_FILE
    digest = sources_digest()
    try:
        if marker.read_text() == digest:
            return False
    except OSError:
        pass  # no digest yet: whatever the cache holds may come from any sources
    stale = any(any(cache.glob(f"{name}.*.nbi")) for name in KERNEL_MODULES)
    if stale:
        for dispatcher in found:
            dispatcher._cache.flush()  # numba's own way to empty a function's index (as after a source change)
    try:
        marker.write_text(digest)
    except OSError as error:  # a read-only cache: numba then keeps none there either
        logger.debug("wrist_model: cannot record the kernels' sources digest: %s", error)
    return stale


if AVAILABLE:  # the kernels under the names the models call (compiled.kinematics, ...): KERNELS
    from .kernels_newton import theta_newton  # noqa: F401
    from .kernels_rod import assemble, inverse_dynamics, kinematics, tendon_lengths  # noqa: F401

    try:
        forget_stale_kernels()
    except OSError as error:  # the cache stays as numba left it; the kernels still compile or load
        logger.warning("wrist_model: could not check the numba cache against the kernels' sources: %s", error)
