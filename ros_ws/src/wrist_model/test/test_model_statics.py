"""Statics: closed-form and published references the model must meet."""

import itertools

import numpy as np
import pytest

from wrist_model import RodModel, StaticsConvergenceError, se3


def _cantilever(order, strains=("ky",), EI=1.0, length=1.0, **section):
    """A massless rod without gravity, stiff in shear and stretch unless ``section`` says otherwise."""
    properties = {"GJ": 1.0, "EA": 1e4, "GA": 1e4, "rho_A": 0.0, "rho_J": 0.0, **section}
    return RodModel.uniform(
        length=length, EI=EI, strains=strains, order=order, gravity=(0.0, 0.0, 0.0), **properties
    )


def test_straight_tendon_gives_the_constant_curvature_arc():
    EI, offset, tension, length = 0.12, 0.03, 40.0, 0.1
    rod = _cantilever(3, ("kx", "ky"), EI=EI, length=length)
    rod.add_tendon(offset=(offset, 0.0))
    q = rod.statics(tensions=[tension])
    kappa = tension * offset / EI  # κ = τ d / EI
    strain = rod.gauss_strain(q)
    np.testing.assert_allclose(strain[:, 1], kappa, rtol=1e-10)
    np.testing.assert_allclose(strain[:, 0], 0.0, atol=1e-10)
    arc = np.array([(1 - np.cos(kappa * length)) / kappa, 0.0, np.sin(kappa * length) / kappa])
    np.testing.assert_allclose(rod.pose(q, 1.0)[:3, 3], arc, atol=1e-12)
    np.testing.assert_allclose(se3.log_so3(rod.pose(q, 1.0)[:3, :3]), [0.0, kappa * length, 0.0], atol=1e-12)


def test_small_tip_load_gives_the_linear_cantilever_deflection():
    EI, length, load = 0.5, 0.2, 1e-3
    rod = _cantilever(1, EI=EI, length=length)
    rod.add_point_wrench(s=1.0, force=(load, 0.0, 0.0))
    deflection = rod.pose(rod.statics(), 1.0)[0, 3]
    assert deflection == pytest.approx(load * length**3 / (3 * EI), rel=1e-5)  # P L³ / 3EI


# Mattiasson, K. (1981), "Numerical results from large deflection beam and frame problems analysed by means of
# elliptic integrals", Int. J. Numer. Meth. Engng 17, 145–153, Table I (the elastica of Bisshopp & Drucker,
# Q. Appl. Math. 3, 272–275, 1945): cantilever under a dead tip load P normal to its undeformed axis,
# load parameter PL²/EI -> tip deflection normal to the axis w/L, shortening along it u/L, tip rotation (rad).
ELASTICA = [
    (1.0, 0.30172, 0.05643, 0.46135),
    (2.0, 0.49346, 0.16064, 0.78175),
    (3.0, 0.60325, 0.25442, 0.98602),
    (4.0, 0.66996, 0.32894, 1.12124),
    (5.0, 0.71379, 0.38763, 1.21537),
]


@pytest.mark.parametrize(("load", "w", "u", "rotation"), ELASTICA)
def test_large_tip_load_meets_the_published_elastica(load, w, u, rotation):
    rod = _cantilever(8)
    rod.add_point_wrench(s=1.0, force=(load, 0.0, 0.0))
    tip = rod.pose(rod.statics(), 1.0)
    assert tip[0, 3] == pytest.approx(w, abs=1e-5)
    assert 1.0 - tip[2, 3] == pytest.approx(u, abs=1e-5)
    assert se3.log_so3(tip[:3, :3])[1] == pytest.approx(rotation, abs=1e-5)


def test_elastica_error_shrinks_as_the_basis_order_grows():
    load, w = ELASTICA[-1][:2]
    errors = []
    for order in (0, 1, 2, 3):  # beyond order 3 the 5-digit table's rounding dominates
        rod = _cantilever(order)
        rod.add_point_wrench(s=1.0, force=(load, 0.0, 0.0))
        errors.append(abs(rod.pose(rod.statics(), 1.0)[0, 3] - w))
    assert all(later < earlier for earlier, later in itertools.pairwise(errors))
    assert errors[-1] < 1e-5


def test_follower_tip_load_bends_further_than_the_same_dead_load():
    # the follower force turns with the tip and keeps its full moment arm, so it bends the rod further
    dead, follower = _cantilever(6), _cantilever(6)
    dead.add_point_wrench(s=1.0, force=(2.0, 0.0, 0.0))
    follower.add_point_wrench(s=1.0, force=(2.0, 0.0, 0.0), follower=True)
    assert follower.pose(follower.statics())[0, 3] > dead.pose(dead.statics())[0, 3]


def test_unreachable_equilibrium_raises_a_clear_error():
    rod = _cantilever(4)
    rod.add_point_wrench(s=1.0, force=(50.0, 0.0, 0.0))
    with pytest.raises(StaticsConvergenceError, match="did not converge"):
        rod.statics(max_iterations=2, min_load_step=0.25)


def test_tapered_section_under_a_tip_moment_matches_the_integrated_curvature():
    # EI(s) = EI₀ (1 + s) and a tip moment M about y give κ(X) = M / EI(X), so the tip turns by
    # ∫₀ᴸ κ dX = (M L / EI₀) ln 2
    EI0, length, moment = 0.5, 0.2, 0.4
    rod = RodModel.uniform(
        length=length,
        EI=lambda s: EI0 * (1.0 + s),
        GJ=1.0,
        EA=1e4,
        GA=1e4,
        rho_A=0.0,
        rho_J=0.0,
        strains=("ky",),
        order=8,
        gravity=(0.0, 0.0, 0.0),
    )
    rod.add_point_wrench(s=1.0, moment=(0.0, moment, 0.0))
    rotation = se3.log_so3(rod.pose(rod.statics(), 1.0)[:3, :3])[1]
    assert rotation == pytest.approx(moment * length / EI0 * np.log(2.0), rel=1e-7)


def test_precurved_rod_rests_on_its_reference_arc():
    kappa, length = 5.0, 0.1
    rod = _cantilever(
        1,
        ("kx", "ky"),
        0.1,
        length,
        GJ=0.1,
        EA=1e3,
        GA=1e3,
        reference_strain=(0.0, kappa, 0.0, 0.0, 0.0, 1.0),
    )
    q = rod.statics()
    np.testing.assert_allclose(q, 0.0, atol=1e-14)
    arc = [(1 - np.cos(kappa * length)) / kappa, 0.0, np.sin(kappa * length) / kappa]
    np.testing.assert_allclose(rod.pose(q, 1.0)[:3, 3], arc, atol=1e-14)


def test_statics_stop_at_their_budgets():
    from wrist_model import WristModel
    from wrist_model.statics import StaticsBudgetError

    wrist = WristModel.from_yaml()
    tensions = wrist.motor_tensions([2.0, 15.0, 2.0, 15.0], 2.0)
    with pytest.raises(StaticsBudgetError, match="budget of 2 Newton iterations"):
        wrist.statics(tensions, max_total_iterations=2)
    with pytest.raises(StaticsBudgetError, match="time budget"):
        wrist.statics(tensions, time_budget=1e-9)
    wrist.statics(tensions, time_budget=10.0, max_total_iterations=1000)  # enough: no error
