"""The compiled kinematics (numba, optional) agrees with the numpy reference."""

import numpy as np
import pytest

from wrist_model import WristModel, compiled

pytestmark = pytest.mark.skipif(not compiled.AVAILABLE, reason="numba is not installed")


@pytest.fixture(scope="module")
def wrist():
    return WristModel.from_yaml()


def _both(wrist, function):
    previous = wrist.use_compiled
    try:
        wrist.use_compiled = True
        fast = function()
        wrist.use_compiled = False
        reference = function()
    finally:
        wrist.use_compiled = previous
    return fast, reference


def test_compiled_dynamics_equal_the_numpy_reference(wrist):
    rng = np.random.default_rng(5)
    q, qd = rng.normal(size=wrist.n_dof), rng.normal(size=wrist.n_dof)
    fast, reference = _both(wrist, lambda: wrist.dynamics(q, qd, [1.0, 2.0, 3.0, 4.0, 5.0]))
    for name in ("M", "C", "F", "B", "tendon_lengths", "tip_pose"):
        np.testing.assert_allclose(getattr(fast, name), getattr(reference, name), atol=1e-13, err_msg=name)


def test_compiled_statics_jacobian_equals_the_numpy_reference(wrist):
    q = np.random.default_rng(6).normal(size=wrist.n_dof)
    fast, reference = _both(wrist, lambda: wrist.equilibrium_residual(q, np.full(5, 3.0))[1])
    np.testing.assert_allclose(fast, reference, atol=1e-12)


def test_compiled_inverse_dynamics_equals_the_equation_of_motion(wrist):
    rng = np.random.default_rng(7)
    q, qd, qdd = rng.normal(size=wrist.n_dof), rng.normal(size=wrist.n_dof), rng.normal(size=wrist.n_dof)
    tensions = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    fast, reference = _both(wrist, lambda: wrist.inverse_dynamics(q, qd, qdd, tensions))
    np.testing.assert_allclose(fast, reference, atol=1e-12 * np.abs(reference).max())


def test_compiled_and_python_newton_take_the_same_steps(wrist):
    from wrist_model.integrators import ImplicitIntegrator

    tensions = wrist.motor_tensions([2.0, 12.0, 2.0, 12.0], 2.0)
    zeros = np.zeros(wrist.n_dof)

    def run():
        return ImplicitIntegrator(wrist, dt=0.01, tol=1e-10).run(zeros, zeros, 0.2, tensions)[1][-1]

    fast, reference = _both(wrist, run)
    np.testing.assert_allclose(fast, reference, atol=1e-9)


def test_compiled_and_python_newton_agree_on_elastic_tendons(wrist):
    """The plant's tendons as springs going slack and taut (integrators.ElasticTendons)."""
    from wrist_model.integrators import ElasticTendons, ImplicitIntegrator

    zeros = np.zeros(wrist.n_dof)
    q0 = zeros.copy()
    q0[wrist.basis.mode_slice("ky").start] = 2.0
    rest = wrist.tendon_lengths(zeros) - 2.0 / 3000.0  # 2 N at the straight pose
    springs = ElasticTendons(np.array([3000.0, 3000.0, 0.0, 3000.0, 3000.0]), rest, np.full(5, 40.0))
    passive = np.full(5, 2.0)

    def run():
        integrator = ImplicitIntegrator(wrist, dt=0.005, tol=1e-10, max_iterations=30)
        q, qd, slack = q0, zeros, False
        for _ in range(60):
            q, qd = integrator.step(q, qd, passive, elastic=springs)
            slack = slack or integrator.last_tensions.min() == 0.0
        assert slack
        return np.concatenate([q, qd, integrator.last_tensions])

    fast, reference = _both(wrist, run)
    np.testing.assert_allclose(fast, reference, atol=1e-8 * np.abs(reference).max())


def test_compiled_tendon_lengths_equal_the_numpy_reference(wrist):
    q = np.random.default_rng(8).normal(size=wrist.n_dof)
    fast, reference = _both(wrist, lambda: wrist.tendon_lengths(q))
    np.testing.assert_allclose(fast, reference, atol=1e-15)


def test_strided_and_read_only_inputs_use_the_kernels_already_compiled(wrist):
    """The model hands the kernels C-contiguous, writeable vectors whatever it is given, so that a view
    (a column of a trajectory, a read-only array) compiles no new specialisation in the middle of a run."""
    n = wrist.n_dof
    tensions = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    previous = wrist.use_compiled
    try:
        wrist.use_compiled = True
        wrist.dynamics(np.zeros(n), np.zeros(n), tensions)
        wrist.equilibrium_residual(np.zeros(n), tensions)
        wrist.inverse_dynamics(np.zeros(n), np.zeros(n), np.zeros(n), tensions)
        wrist.tendon_lengths(np.zeros(n))
        before = {name: len(getattr(compiled, name).signatures) for name in compiled.KERNELS}
        columns = np.zeros((n, 3))
        read_only = np.zeros(n)
        read_only.flags.writeable = False
        strided_tensions = np.repeat(tensions, 2)[::2]
        wrist.dynamics(columns[:, 0], columns[:, 1], strided_tensions)
        wrist.equilibrium_residual(columns[:, 2], strided_tensions)
        wrist.inverse_dynamics(read_only, columns[:, 0], columns[:, 1], strided_tensions)
        wrist.tendon_lengths(read_only)
        after = {name: len(getattr(compiled, name).signatures) for name in compiled.KERNELS}
    finally:
        wrist.use_compiled = previous
    assert after == before
