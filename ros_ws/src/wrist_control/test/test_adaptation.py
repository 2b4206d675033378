"""The online adaptation: the estimate from force balances of known truth, and on the mismatched plant."""

import numpy as np
import pytest

from wrist_control.adaptation import ModelAdaptation
from wrist_control.controllers import ComputedTorqueController
from wrist_model.wrist import WristModel


@pytest.fixture(scope="module")
def models():
    nominal = WristModel.from_yaml()
    loaded = WristModel.from_yaml().with_payload(1.0)
    return nominal, loaded


def law(nominal, memory=30.0):
    return ComputedTorqueController(nominal, list(nominal.motor_tendons), kp=10.0, kd=4.0, ki=2000.0,
                                    min_tension=2.0, max_tension=40.0, adaptation_memory=memory)  # fmt: skip


def balances(shape, nominal, loaded, poses, truth):
    """Force balances a rig with spring scale κ and payload m gives at the poses (τ = κ K₀ q − F₀ − m G)."""
    kappa, payload = truth
    for angles in poses:
        q = shape.coordinates(np.asarray(angles, dtype=float))
        tensions = np.full(len(nominal.tendons), 2.0)
        d0, d1 = nominal.dynamics(q, 0 * q, tensions), loaded.dynamics(q, 0 * q, tensions)
        weight = d1.F - d0.F
        applied = kappa * d0.K @ q - d0.F - payload * weight
        yield applied, d0.K @ q, weight, d0.F


@pytest.mark.parametrize("poses", [[(0.4, 0.0), (0.87, 0.0), (0.0, -0.6), (0.2, 0.2)]])
def test_balances_at_several_amplitudes_give_the_true_spring_rate_and_payload(models, poses):
    nominal, loaded = models
    controller = law(nominal)
    adaptation = ModelAdaptation(nominal, loaded, controller.angle_weight, memory=1e6, measurement_std=1e-4)
    for _ in range(50):
        for sample in balances(controller.targets.shape, nominal, loaded, poses, (0.8, 0.5)):
            adaptation.update(*sample, dt=0.01)
    estimate = adaptation.estimate
    assert estimate.spring_rate_scale == pytest.approx(0.8, abs=0.01)
    assert estimate.payload_mass == pytest.approx(0.5, abs=0.02)
    assert np.all(np.linalg.eigvalsh(estimate.covariance) > 0.0) and estimate.samples == 200


def test_at_one_amplitude_only_a_combination_is_known_and_the_covariance_says_so(models):
    nominal, loaded = models
    controller = law(nominal)
    adaptation = ModelAdaptation(nominal, loaded, controller.angle_weight, memory=1e6)
    for _ in range(100):
        for sample in balances(
            controller.targets.shape, nominal, loaded, [(0.87, 0.0), (-0.87, 0.0)], (0.8, 0.5)
        ):
            adaptation.update(*sample, dt=0.01)
    values = np.linalg.eigvalsh(adaptation.estimate.covariance)
    assert values[1] > 100.0 * values[0]  # one direction is known, the other hardly
    # What is known is what the feedforward at 50° needs: κ K₀ q − m G there matches the truth.
    kappa, payload = adaptation.theta
    q = controller.targets.shape.coordinates(np.array([0.87, 0.0]))
    tensions = np.full(len(nominal.tendons), 2.0)
    d0, d1 = nominal.dynamics(q, 0 * q, tensions), loaded.dynamics(q, 0 * q, tensions)
    weight = controller.angle_weight
    truth = weight @ (0.8 * d0.K @ q - 0.5 * (d1.F - d0.F))
    assert weight @ (kappa * d0.K @ q - payload * (d1.F - d0.F)) == pytest.approx(truth, abs=1e-3)


def test_the_estimate_stays_in_its_physical_range(models):
    nominal, loaded = models
    controller = law(nominal)
    adaptation = ModelAdaptation(nominal, loaded, controller.angle_weight, memory=1e6)
    for _ in range(20):
        for sample in balances(
            controller.targets.shape, nominal, loaded, [(0.87, 0.0), (0.3, 0.0)], (0.1, 3.0)
        ):
            adaptation.update(*sample, dt=0.01)
    assert 0.3 <= adaptation.theta[0] <= 2.0 and 0.0 <= adaptation.theta[1] <= 1.0


def test_bad_settings_are_refused(models):
    nominal, loaded = models
    with pytest.raises(ValueError, match="memory"):
        ModelAdaptation(nominal, loaded, np.eye(2, 7), memory=0.0)
    with pytest.raises(ValueError, match="smoothing"):
        ModelAdaptation(nominal, loaded, np.eye(2, 7), smoothing=-0.1)


def test_the_estimate_in_force_follows_the_estimate_smoothly_and_without_overshoot(models):
    nominal, loaded = models
    controller = law(nominal)
    at_once = ModelAdaptation(nominal, loaded, controller.angle_weight, memory=1e6)
    smoothed = ModelAdaptation(nominal, loaded, controller.angle_weight, memory=1e6, smoothing=0.3)
    for adaptation in (at_once, smoothed):
        for sample in balances(controller.targets.shape, nominal, loaded, [(0.87, 0.0)], (0.8, 0.5)):
            adaptation.update(*sample, dt=0.01)
    np.testing.assert_array_equal(at_once.theta, smoothed.theta)
    target, start = smoothed.theta.copy(), np.array([1.0, 0.0])
    assert not np.allclose(target, start)
    np.testing.assert_array_equal(at_once.follow(0.01), at_once.theta - start)  # 0: in force at once
    path = [smoothed.law_theta.copy()]
    for _ in range(300):
        smoothed.follow(0.01)
        path.append(smoothed.law_theta.copy())
    path = np.array(path)
    fraction = (path - start) / (target - start)  # 0 -> 1 along each component
    steps = np.diff(fraction, axis=0)
    assert np.all(steps >= -1e-12) and np.all(fraction <= 1.0 + 1e-12)  # monotone: no overshoot
    assert steps[0].max() < 0.01  # starts with (almost) zero slope: no jerk of the tendons
    # two lags of 0.15 s: (1 + t/τ) e^(-t/τ) left after t
    assert fraction[30] == pytest.approx(1 - (1 + 2.0) * np.exp(-2.0), abs=0.01)
    np.testing.assert_allclose(path[-1], target, atol=1e-6)
    # the law's dynamics use the estimate in force
    q = controller.targets.shape.coordinates(np.array([0.5, 0.0]))
    fresh = ModelAdaptation(nominal, loaded, controller.angle_weight, smoothing=0.3)
    fresh.take_over(smoothed)
    fresh.law_theta = np.array([1.0, 0.0])
    stiffness = fresh.dynamics(q, 0 * q, np.full(len(nominal.tendons), 2.0))[2]
    np.testing.assert_allclose(stiffness, nominal.dynamics(q, 0 * q, np.full(len(nominal.tendons), 2.0)).K)


def test_on_the_mismatched_plant_the_loop_learns_what_the_springs_and_payload_need():
    """Closed loop in process: flexion to 50° and back, extension, flexion again (holds of 4 s, as in the
    demo); the last motion is followed far better than without adaptation, the estimate near the truth."""
    from wrist_control.evaluation import Scenario, simulate
    from wrist_control.settings import SPECS, default_params_path
    from wrist_control.trajectories import Trajectory
    from wrist_parameters.specs import load_defaults

    parameters = load_defaults(default_params_path(), "wrist_controller", SPECS)
    flexion, extension, neutral = [0.87, 0.0], [-0.87, 0.0], [0.0, 0.0]
    waypoints = np.array(
        [neutral, flexion, flexion, neutral, extension, extension, neutral, flexion, flexion]
    )
    reference = Trajectory(waypoints, np.array([2.0, 4.0, 2.0, 2.0, 4.0, 2.0, 2.0, 4.0]), start_time=0.5)
    windows = {"first": (0.5, 6.5), "last": (16.5, 22.5)}
    model = WristModel.from_yaml()
    scenario = Scenario(mismatch={"springs.rate": 0.8}, payload_mass=0.5)
    errors = {}
    for adapt in (False, True):
        run = simulate(model, "computed_torque", {**parameters, "adaptation": adapt}, np.zeros(2), scenario,
                       reference=reference, duration=22.5)  # fmt: skip
        for motion, (start, end) in windows.items():
            window = (run.t >= start) & (run.t <= end)
            desired = np.array([reference.sample(t)[0] for t in run.t[window]])
            errors[adapt, motion] = np.sqrt(np.mean((desired - run.true_angles[window]) ** 2))
    assert errors[True, "last"] < 0.3 * errors[False, "last"], errors
    assert errors[True, "last"] < np.deg2rad(0.15), errors
