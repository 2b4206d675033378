"""The compiled kernels (numba) agree with the numpy reference beyond the wrist's gentle bends: rotations per
interval on every branch of the coefficient functions (the kernels' short series below 0.2 rad, se3's full
series below 0.7 rad, the closed forms above), torsion, a tapered section, a helical tendon and point
wrenches, in every evaluation and in the integrators; and the kernels' on-disk cache follows their sources.
"""

import ast
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from wrist_model import RodModel, compiled, se3
from wrist_model.integrators import ImplicitIntegrator

pytestmark = pytest.mark.skipif(not compiled.AVAILABLE, reason="numba is not installed")

# Relative to an output's largest entry. The two paths evaluate the same formulas in other orders: they
# differ by at most 2e-15 of it on these rods (measured), so this is round-off with a margin of 50.
TOL = 1e-13
TABLES = {"EXP_TABLE": se3._EXP, "TAN_TABLE": se3._TAN, "RATE_TABLE": se3._TAN_RATE}  # kernels_se3's: se3's


def _short_series_below() -> float:
    from wrist_model.kernels_se3 import SHORT_SERIES_BELOW

    return SHORT_SERIES_BELOW


def _branch(theta: float) -> str:
    """Which form of the coefficient functions the kernels evaluate at θ (rad)."""
    if theta >= se3._SERIES_BELOW:
        return "closed form"
    return "short series" if theta < _short_series_below() else "series"


def _tapered(value: float):
    """A section property 60 % smaller at the tip than at the base, linear in s."""
    return lambda s: value * (1.0 - 0.6 * s)


def _rod(point_wrenches: bool = False) -> RodModel:
    """10 cm rod: bending about x and y, torsion and stretch (Legendre order 1), a tapered section (EI, GJ,
    ρA, ρJ), a straight tendon and a helical one (half a turn, so its tension twists the rod), a tip body
    off the axis; with ``point_wrenches`` a dead one at mid-length and a follower one at the tip."""
    rod = RodModel(
        length=0.1,
        EI=_tapered(0.05),
        GJ=_tapered(0.04),
        EA=50.0,
        GA=40.0,
        rho_A=_tapered(0.1),
        rho_J=_tapered(2e-6),
        strains=("kx", "ky", "kz", "nz"),
        order=1,
        n_gauss=4,
        damping_time=0.01,
    )
    rod.add_tendon((0.008, 0.0))
    rod.add_tendon(lambda s: 0.008 * np.stack([np.cos(np.pi * s), np.sin(np.pi * s)], axis=-1))
    rod.add_body(1.0, 0.02, (2e-6, 2e-6, 3e-6), (0.0, 0.001, 0.005))
    if point_wrenches:
        rod.add_point_wrench(0.5, force=(0.2, -0.1, 0.3), moment=(0.01, 0.0, -0.005))
        rod.add_point_wrench(1.0, force=(0.0, 0.4, 0.0), moment=(0.0, 0.0, 0.01), follower=True)
    return rod


def _evaluations(rod: RodModel, q, qd, qdd, tensions) -> dict[str, np.ndarray]:
    """Every evaluation that goes through a kernel, on the path ``rod.use_compiled`` sets."""
    dyn = rod.dynamics(q, qd, tensions)
    residual, jacobian = rod.equilibrium_residual(q, tensions)
    return {
        "M": dyn.M,
        "C": dyn.C,
        "F": dyn.F,
        "B": dyn.B,
        "dynamics tendon lengths": dyn.tendon_lengths,
        "tip pose": dyn.tip_pose,
        "pose at s = 0.37": rod.pose(q, 0.37),
        "inverse dynamics": rod.inverse_dynamics(q, qd, qdd, tensions),
        "tendon lengths": rod.tendon_lengths(q),
        "equilibrium residual": residual,
        "its Jacobian": jacobian,
    }


def _on_both_paths(rod: RodModel, function):
    out = []
    for use in (True, False):
        rod.use_compiled = use
        try:
            out.append(function())
        finally:
            rod.use_compiled = None
    return out


def _assert_close(fast: np.ndarray, reference: np.ndarray, tol: float, name: str) -> None:
    scale = max(float(np.abs(reference).max()), np.finfo(float).tiny)
    np.testing.assert_allclose(fast, reference, rtol=0.0, atol=tol * scale, err_msg=name)


@pytest.mark.parametrize("name", TABLES)
@pytest.mark.parametrize("theta", [0.0, 1e-8, 0.02, 0.1999, 0.2, 0.45, 0.6999, 0.7, 1.3, 2.5, 3.1])
def test_the_kernels_coefficients_equal_se3s_on_every_branch(name, theta):
    """The kernels evaluate se3's tables, as compiled into them: 6 terms of the series below 0.2 rad, all 14
    up to 0.7 rad, the closed forms above; equal to se3's values (14 terms below 0.7 rad) to round-off."""
    from wrist_model import kernels_se3

    table = TABLES[name]
    out = np.empty(table.powers.shape[0])
    kernels_se3.coefficients(theta, kernels_se3.SERIES_BELOW, getattr(kernels_se3, name), out)
    reference = table(np.array(theta))
    if theta < se3._SERIES_BELOW:
        np.testing.assert_allclose(out, reference, rtol=1e-14, atol=0.0)
        return
    # The closed forms sum the atoms in another order in each path: they agree to the round-off of that sum,
    # 8 ε Σ_a |atom_a closed_aj| / θ^p_j, which for t_k'(θ)/θ near 0.7 rad (terms of order 1 cancelling to
    # values of order 1e-3, divided by θ⁷) is ~1e-12 of the value, not 1e-16.
    s, c = np.sin(theta), np.cos(theta)
    atoms = np.abs([1.0, theta, s, c, theta * s, theta * c, theta**2 * s, theta**2 * c])
    bound = 8 * np.finfo(float).eps * (atoms @ np.abs(table.closed)) / theta**table.powers
    assert np.all(np.abs(out - reference) <= bound), (out - reference, bound)


@pytest.mark.parametrize("point_wrenches", [False, True], ids=["no wrenches", "point wrenches"])
@pytest.mark.parametrize(
    "largest, branch",
    [
        (0.0, "short series"),  # the straight rod: θ = 0 exactly
        (0.02, "short series"),
        (0.3, "series"),
        (1.0, "closed form"),
        (2.5, "closed form"),
    ],
)
def test_compiled_equals_numpy_at_large_angles_per_interval(largest, branch, point_wrenches):
    """A bent and twisted state scaled so that the largest rotation over one grid interval is ``largest``
    rad: the intervals' angles then lie on the branch named (the largest) and below it (shorter intervals,
    weaker strain), and every output of both paths agrees."""
    rod = _rod(point_wrenches)
    rng = np.random.default_rng(11)
    n = rod.n_dof
    direction = rng.normal(size=n)
    kz = rod.basis.mode_slice("kz")
    direction[kz] *= 3.0  # torsion as large as the bending
    theta = rod.kinematics(direction).powers[4]  # |ω| of each interval's Ω_k, rad
    q = direction * (largest / theta.max())
    kin = rod.kinematics(q)
    theta = kin.powers[4]
    assert _branch(theta.max()) == branch
    assert np.abs(kin.Omega[:, 2]).max() >= 0.3 * theta.max()  # a good part of the rotation is twist
    qd, qdd, tensions = rng.normal(size=n), rng.normal(size=n), np.array([1.5, 0.7])
    fast, reference = _on_both_paths(rod, lambda: _evaluations(rod, q, qd, qdd, tensions))
    for name in reference:
        _assert_close(fast[name], reference[name], TOL, name)


@pytest.mark.parametrize("point_wrenches", [False, True], ids=["theta_newton kernel", "point wrenches"])
def test_compiled_and_numpy_integrators_agree_on_a_twisting_tapered_rod(point_wrenches):
    """The θ-method through the Newton kernel (no point wrenches) or through the Python iterations with the
    inverse-dynamics kernel (point wrenches), on the rod pulled by its helical tendon: the same trajectory."""
    rod = _rod(point_wrenches)
    zeros = np.zeros(rod.n_dof)
    tensions = np.array([3.0, 1.5])

    def run():
        integrator = ImplicitIntegrator(rod, dt=0.001, tol=1e-12, max_iterations=30)
        return np.array(integrator.run(zeros, zeros, 0.05, tensions)[1])

    fast, reference = _on_both_paths(rod, run)
    twist = np.abs(reference[:, rod.basis.mode_slice("kz")]).max()
    assert twist > 0.05 * np.abs(reference).max()  # the helical tendon twists the rod
    _assert_close(fast, reference, 1e-12, "trajectory")


def test_the_cache_digest_covers_every_module_the_kernels_are_compiled_from():
    """numba checks a cached kernel against its own file only: every kernel module is in the digest that
    empties the cache, and so is every module of the package the numba modules take anything from."""
    package = Path(compiled.__file__).parent
    assert set(compiled.KERNEL_MODULES) == {path.stem for path in package.glob("kernels*.py")}
    for name in compiled.KERNEL_MODULES:
        source = (package / f"{name}.py").read_text()
        if "@jit" not in source and "@helper" not in source:
            continue
        imported = set()  # the package's modules it imports from ("from .x import y", "from . import x")
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                imported |= {node.module} if node.module else {alias.name for alias in node.names}
        assert imported <= set(compiled.KERNEL_SOURCES), name


def _fake_dispatcher(cache_path: Path) -> SimpleNamespace:
    """What ``forget_stale_kernels`` uses of a numba dispatcher: its cache's path and ``_cache.flush``."""
    cache = SimpleNamespace(flushed=0)
    cache.flush = lambda: setattr(cache, "flushed", cache.flushed + 1)
    return SimpleNamespace(stats=SimpleNamespace(cache_path=str(cache_path)), _cache=cache)


def test_the_kernels_cache_is_emptied_once_after_any_kernel_module_changes(tmp_path, monkeypatch):
    fakes = [_fake_dispatcher(tmp_path), _fake_dispatcher(tmp_path)]
    monkeypatch.setattr(compiled, "dispatchers", lambda: fakes)
    digest = ["the sources first compiled"]
    monkeypatch.setattr(compiled, "sources_digest", lambda: digest[0])
    assert not compiled.forget_stale_kernels()  # an empty cache: nothing to forget, no index written
    assert list(tmp_path.glob("*.nbi")) == []
    assert (tmp_path / compiled._DIGEST_FILE).read_text() == digest[0]
    (tmp_path / "kernels_rod.kinematics-78.py311.nbi").write_bytes(b"")  # numba compiled and cached one
    assert not compiled.forget_stale_kernels()  # the same sources: the cache is kept
    digest[0] = "a helper edited"
    assert compiled.forget_stale_kernels()
    assert [f._cache.flushed for f in fakes] == [1, 1]
    assert not compiled.forget_stale_kernels()  # once
    (tmp_path / compiled._DIGEST_FILE).unlink()  # a cache of unknown sources (filled before the digest)
    assert compiled.forget_stale_kernels()
    assert [f._cache.flushed for f in fakes] == [2, 2]
