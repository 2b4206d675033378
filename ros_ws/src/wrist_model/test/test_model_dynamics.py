"""Generalised dynamics: the structural invariants of M, C, K, B, F (DESIGN.md §4)."""

import numpy as np
import pytest

from wrist_model import RodModel

ALL_MODES = ("kx", "ky", "kz", "nx", "ny", "nz")
SECTION = {"length": 0.1, "EI": 0.12, "GJ": 0.1, "EA": 50.0, "GA": 40.0, "rho_A": 0.2, "rho_J": 1e-5}


def _rod(strains=ALL_MODES, order=2):
    rod = RodModel.uniform(
        **SECTION, strains=strains, order=order, gravity=(0.0, 3.0, -9.81), damping_time=0.01
    )
    rod.add_tendon(offset=(0.03, 0.0))
    rod.add_tendon(offset=lambda s: np.column_stack([-0.02 + 0.01 * s, 0.01 * s**2]))
    rod.add_body(s=1.0, mass=0.3, inertia=(1e-3, 2e-3, 5e-4), com_offset=(0.01, -0.02, 0.05), name="hand")
    rod.add_body(s=0.5, mass=0.01, inertia=(1e-6, 1e-6, 2e-6), name="disc")
    return rod


def _state(rod, seed=0):
    rng = np.random.default_rng(seed)
    scale = np.array([2.0 if row < 3 else 0.05 for row, _ in rod.basis.columns])
    return rng.normal(size=rod.n_dof) * scale, rng.normal(size=rod.n_dof) * scale


def test_mass_matrix_is_symmetric_positive_definite():
    rod = _rod()
    q, _ = _state(rod)
    M = rod.dynamics(q, tensions=[1.0, 2.0]).M
    np.testing.assert_allclose(M, M.T, atol=1e-15)
    assert np.linalg.eigvalsh(M).min() > 0.0


def test_stiffness_is_symmetric_positive_definite_and_damping_proportional():
    rod = _rod()
    dyn = rod.dynamics(np.zeros(rod.n_dof), tensions=[0.0, 0.0])
    assert np.linalg.eigvalsh(dyn.K).min() > 0.0
    np.testing.assert_allclose(dyn.D, 0.01 * dyn.K)


def test_actuation_matrix_is_minus_the_transposed_gradient_of_tendon_lengths():
    rod = _rod()
    q, _ = _state(rod)
    step = 1e-7
    gradient = np.column_stack(
        [
            (rod.tendon_lengths(q + step * e) - rod.tendon_lengths(q - step * e)) / (2 * step)
            for e in np.eye(rod.n_dof)
        ]
    )
    np.testing.assert_allclose(rod.actuation_matrix(q), -gradient.T, atol=1e-8)


def test_mass_matrix_rate_minus_twice_coriolis_is_skew_symmetric():
    rod = _rod()
    q, qd = _state(rod)
    step = 1e-6
    M_dot = (
        rod.dynamics(q + step * qd, tensions=[0, 0]).M - rod.dynamics(q - step * qd, tensions=[0, 0]).M
    ) / (2 * step)
    C = rod.dynamics(q, qd, tensions=[0, 0]).C
    N = M_dot - 2 * C
    np.testing.assert_allclose(N, -N.T, atol=1e-6 * np.abs(M_dot).max())


def test_gravity_force_is_minus_the_gradient_of_the_potential():
    rod = _rod()
    q, _ = _state(rod)
    zero = np.zeros(rod.n_dof)
    step = 1e-6

    def gravity_potential(x):
        return rod.energy(x, zero) - 0.5 * x @ rod.K @ x

    gradient = np.array(
        [
            (gravity_potential(q + step * e) - gravity_potential(q - step * e)) / (2 * step)
            for e in np.eye(rod.n_dof)
        ]
    )
    np.testing.assert_allclose(rod.dynamics(q, tensions=[0, 0]).F, -gradient, atol=1e-8)


def test_statics_jacobian_matches_finite_differences():
    rod = _rod()
    rod.add_point_wrench(s=0.7, force=(0.3, -0.2, 0.1), moment=(0.01, 0.0, -0.02))
    rod.add_point_wrench(s=1.0, force=(0.0, 0.5, 0.0), moment=(0.02, 0.0, 0.0), follower=True)
    q, _ = _state(rod)
    tensions = np.array([2.0, 3.0])
    rod.ensure_built()
    _, jacobian = rod.equilibrium_residual(q, tensions)
    step = 1e-7
    columns = [
        (
            rod.equilibrium_residual(q + step * e, tensions, jacobian=False)[0]
            - rod.equilibrium_residual(q - step * e, tensions, jacobian=False)[0]
        )
        / (2 * step)
        for e in np.eye(rod.n_dof)
    ]
    np.testing.assert_allclose(jacobian, np.column_stack(columns), atol=1e-6 * np.abs(jacobian).max())


def test_tendon_at_plus_x_bends_the_tip_toward_plus_x():
    rod = RodModel.uniform(**SECTION, strains=("kx", "ky"), order=1, gravity=(0, 0, 0))
    rod.add_tendon(offset=(0.03, 0.0))
    q = rod.statics(tensions=[3.0])
    assert rod.pose(q, 1.0)[0, 3] > 0.0


@pytest.mark.parametrize("bad", [[1.0], [1.0, np.nan], [1.0, -0.5]])
def test_bad_tensions_are_refused_with_a_reason(bad):
    rod = _rod()
    with pytest.raises(ValueError, match="tension"):
        rod.dynamics(np.zeros(rod.n_dof), tensions=bad)


def test_wrong_length_q_is_refused_with_a_reason():
    rod = _rod()
    with pytest.raises(ValueError, match="n_dof"):
        rod.pose(np.zeros(rod.n_dof + 1))
