"""Bounded tension allocation."""

import numpy as np
import pytest

from wrist_control.allocation import TensionAllocator

# Two tendons on opposite sides of a planar bend: B = [[+d, -d]].
B = np.array([[0.01, -0.01]])


def test_reachable_force_is_met_exactly():
    allocator = TensionAllocator(minimum=np.array([1.0, 1.0]), maximum=np.array([30.0, 30.0]))
    result = allocator.allocate(B, np.array([0.05]))
    assert B @ result.tensions == pytest.approx([0.05], abs=1e-6)
    assert result.tensions[1] == pytest.approx(1.0, abs=1e-3)  # the antagonist stays at the pretension


def test_tensions_stay_within_bounds_when_saturated():
    allocator = TensionAllocator(minimum=np.array([1.0, 1.0]), maximum=np.array([30.0, 30.0]))
    result = allocator.allocate(B, np.array([10.0]))
    assert np.all(result.tensions <= 30.0) and np.all(result.tensions >= 1.0)
    assert result.saturated.all()
    assert result.residual[0] == pytest.approx(0.29 - 10.0)


def test_bad_bounds_are_refused():
    with pytest.raises(ValueError, match="T_min < T_max"):
        TensionAllocator(minimum=np.array([2.0]), maximum=np.array([1.0]))


def test_wrong_matrix_shape_is_refused():
    allocator = TensionAllocator(minimum=np.array([0.0, 0.0, 0.0]), maximum=np.array([1.0, 1.0, 1.0]))
    with pytest.raises(ValueError, match="must be 1 × 3"):
        allocator.allocate(B, np.array([0.0]))


def test_the_active_set_solver_finds_the_bounded_minimum_a_general_solver_finds():
    """Random bounded least-squares problems of the allocator's shape (1-4 weighted rows over 4 tendons and
    the regularisation), cold and warm started: the same minimum as scipy's BVLS, within the box."""
    from scipy.optimize import lsq_linear

    from wrist_control.allocation import bounded_least_squares

    rng = np.random.default_rng(3)
    previous = None
    for trial in range(2000):
        rows = int(rng.integers(1, 5))
        A = np.vstack(
            [rng.normal(size=(rows, 4)) * rng.uniform(0.1, 100), 1e-4 * rng.uniform(0.1, 10) * np.eye(4)]
        )
        b = rng.normal(size=rows + 4) * rng.uniform(0.1, 100)
        lower = rng.uniform(0.0, 2.0, 4)
        upper = lower + rng.uniform(0.1, 50.0, 4)
        x, bound = bounded_least_squares(A, b, lower, upper, start=previous if trial % 2 else None)
        previous = (x, bound)
        reference = lsq_linear(A, b, bounds=(lower, upper), method="bvls", lsq_solver="exact").x
        assert np.all(x >= lower) and np.all(x <= upper)
        cost, best = (float(np.sum((A @ z - b) ** 2)) for z in (x, reference))
        assert cost <= best * (1.0 + 1e-9) + 1e-18, trial
        assert np.all(x[bound < 0] == lower[bound < 0]) and np.all(x[bound > 0] == upper[bound > 0])


def test_the_allocator_warm_start_gives_what_a_cold_start_gives():
    """The allocator starts each solve at the previous one's active set: the answer must not depend on it."""
    B4 = np.array([[0.01, -0.01, 0.0, 0.0], [0.0, 0.0, 0.01, -0.01]])
    forces = [np.array([0.05, -0.02]), np.array([-0.3, 0.1]), np.array([0.0, 0.0]), np.array([0.2, 0.2])]
    warm = TensionAllocator(minimum=np.full(4, 2.0), maximum=np.full(4, 30.0))
    for force in forces * 3:
        cold = TensionAllocator(minimum=np.full(4, 2.0), maximum=np.full(4, 30.0))
        assert warm.allocate(B4, force).tensions == pytest.approx(cold.allocate(B4, force).tensions, abs=1e-9)
