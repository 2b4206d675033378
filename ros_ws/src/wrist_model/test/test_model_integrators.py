"""Forward dynamics: energy without damping or actuation, rest at the statics solution with them."""

import numpy as np
import pytest

from wrist_model import RodModel, WristModel
from wrist_model.integrators import ImplicitIntegrator, IntegrationError, simulate


@pytest.fixture(scope="module")
def undamped():
    return WristModel.from_yaml(overrides={"model": {"damping_time": 0.0}})


def _initial_state(model):
    q0, qd0 = np.zeros(model.n_dof), np.zeros(model.n_dof)
    q0[model.basis.mode_slice("ky").start] = 3.0
    qd0[model.basis.mode_slice("kx").start] = 5.0
    return q0, qd0


def test_undamped_unactuated_motion_conserves_energy(undamped):
    q0, qd0 = _initial_state(undamped)
    _, qs, qds = ImplicitIntegrator(undamped, dt=0.002, theta=0.5).run(q0, qd0, 0.4, np.zeros(5))
    energy = np.array([undamped.energy(q, qd) for q, qd in zip(qs, qds, strict=True)])
    # stated tolerance: 1e-3 of the initial energy (the midpoint rule's error is bounded, O(dt²))
    assert np.ptp(energy) < 1e-3 * abs(energy[0])


def test_damped_motion_comes_to_rest_at_the_statics_solution():
    model = WristModel.from_yaml(
        overrides={"model": {"damping_time": 0.1}}
    )  # about critical for the bending mode
    tensions = model.motor_tensions([2.0, 15.0, 2.0, 15.0], 2.0)
    _, qs, qds = ImplicitIntegrator(model, dt=0.01).run(
        np.zeros(model.n_dof), np.zeros(model.n_dof), 3.0, tensions
    )
    np.testing.assert_allclose(qs[-1], model.statics(tensions), atol=1e-5 * np.abs(qs[-1]).max())
    assert np.abs(qds[-1]).max() < 1e-4


def test_radau_comes_to_rest_at_the_statics_solution():
    rod = RodModel.uniform(
        length=0.1,
        EI=0.2,
        GJ=0.2,
        EA=300.0,
        GA=150.0,
        rho_A=0.2,
        rho_J=1e-5,
        strains=("kx", "ky"),
        order=0,
        gravity=(0.0, 0.0, -9.81),
        damping_time=0.05,
    )
    rod.add_body(s=1.0, mass=0.3, inertia=(1e-3, 1e-3, 5e-4), com_offset=(0.0, 0.0, 0.08))
    rod.add_tendon(offset=(0.03, 0.01))
    trajectory = simulate(rod, 3.0, tensions=[10.0])
    np.testing.assert_allclose(trajectory.q[-1], rod.statics(tensions=[10.0]), rtol=1e-5)


def test_time_varying_tensions_are_followed():
    model = WristModel.from_yaml()
    ramp = lambda t: model.motor_tensions([0.0, 40.0 * t, 0.0, 40.0 * t], 0.0)  # noqa: E731
    _, qs, _ = ImplicitIntegrator(model, dt=0.01).run(np.zeros(model.n_dof), np.zeros(model.n_dof), 0.5, ramp)
    flexions = [model.angles(q)[0] for q in qs[::10]]
    assert flexions[-1] > flexions[1] > 0.0


def test_a_step_too_large_to_converge_raises():
    model = WristModel.from_yaml()
    integrator = ImplicitIntegrator(model, dt=5.0, max_iterations=2)
    with pytest.raises(IntegrationError, match="did not converge"):
        integrator.step(np.zeros(model.n_dof), np.full(model.n_dof, 50.0), model.motor_tensions([40] * 4, 40))


def test_the_newton_kernels_step_is_packed_in_the_order_of_its_fields():
    """``pack_step`` lists the fields by keyword and returns them as the kernel unpacks them (ThetaStep)."""
    from wrist_model.kernels_arrays import ThetaStep, pack_step

    fields = {name: f"<{name}>" for name in ThetaStep._fields}
    assert ThetaStep(*pack_step(**fields)) == ThetaStep(**fields)
    with pytest.raises(TypeError):
        pack_step(**dict.fromkeys(ThetaStep._fields[1:], 0.0))  # every field is required
