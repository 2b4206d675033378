"""The controllers on the GVS wrist model: shape map, allocation bounds, closed-loop behaviour."""

import numpy as np
import pytest

from wrist_control.controllers import ComputedTorqueController, KinematicPIDController
from wrist_control.shape import ShapeMap
from wrist_model.integrators import ImplicitIntegrator
from wrist_model.wrist import WristModel


@pytest.fixture(scope="module")
def wrist():
    return WristModel.from_yaml()


@pytest.mark.parametrize("angles_deg", [(50, 0), (0, -50), (30, 30), (-35, 20)])
def test_shape_map_reproduces_the_angles(wrist, angles_deg):
    shape = ShapeMap(wrist)
    target = np.deg2rad(angles_deg)
    assert wrist.angles(shape.coordinates(target)) == pytest.approx(target, abs=1e-9)


def test_computed_torque_tensions_stay_within_bounds(wrist):
    controller = ComputedTorqueController(
        wrist, list(wrist.motor_tendons), kp=400, kd=40, min_tension=2.0, max_tension=20.0
    )
    desired = (np.deg2rad([50.0, 50.0]), np.ones(2), 10.0 * np.ones(2))
    output = controller.step(desired, (np.zeros(2), np.zeros(2)), 0.01)
    assert np.all(output.tensions >= 2.0 - 1e-9) and np.all(output.tensions <= 20.0 + 1e-9)
    assert output.saturated.any()


def test_flexion_pulls_the_flexion_tendons(wrist):
    controller = ComputedTorqueController(
        wrist, list(wrist.motor_tendons), kp=0, kd=0, min_tension=1.0, max_tension=40.0
    )
    output = controller.step(
        (np.deg2rad([30.0, 0.0]), np.zeros(2), np.zeros(2)), (np.zeros(2), np.zeros(2)), 0.01
    )
    tension = dict(zip(["tendon_1", "tendon_2", "tendon_4", "tendon_5"], output.tensions, strict=True))
    assert tension["tendon_2"] > 5.0 and tension["tendon_5"] > 5.0  # flexion side (+x)
    assert tension["tendon_1"] == pytest.approx(1.0, abs=0.05) and tension["tendon_4"] == pytest.approx(
        1.0, abs=0.05
    )


def _hold(wrist, controller, target, duration=2.0, dt=0.005):
    integrator = ImplicitIntegrator(wrist, dt=dt)
    q, qd = np.zeros(wrist.n_dof), np.zeros(wrist.n_dof)
    jacobian = ShapeMap(wrist).angle_jacobian
    for _ in range(int(duration / dt)):
        output = controller.step(
            (target, np.zeros(2), np.zeros(2)), (np.array(wrist.angles(q)), jacobian @ qd), dt
        )
        tensions = np.zeros(wrist.n_tendons)
        if isinstance(controller, KinematicPIDController):
            # A length-controlled tendon: stiff spring from the commanded length.
            stretch = wrist.tendon_lengths(q)[list(wrist.motor_tendons)] - output.lengths
            tensions[list(wrist.motor_tendons)] = output.tensions + 3000.0 * stretch
            tensions = np.maximum(tensions, 0.0)
        else:
            tensions[list(wrist.motor_tendons)] = output.tensions
        q, qd = integrator.step(q, qd, tensions)
    return np.array(wrist.angles(q))


def test_computed_torque_reaches_a_held_target(wrist):
    controller = ComputedTorqueController(
        wrist, list(wrist.motor_tendons), kp=400, kd=40, ki=800, min_tension=2.0, max_tension=43.75
    )
    target = np.deg2rad([20.0, -10.0])
    assert np.rad2deg(_hold(wrist, controller, target, duration=3.5)) == pytest.approx(
        np.rad2deg(target), abs=0.1
    )


def test_refuses_negative_gains(wrist):
    with pytest.raises(ValueError, match="kp must be finite and >= 0"):
        ComputedTorqueController(wrist, [0, 1, 3, 4], kp=-1, kd=1, min_tension=1, max_tension=2)


def test_refuses_bad_tendon_indices(wrist):
    with pytest.raises(ValueError, match="actuated tendon indices"):
        KinematicPIDController(wrist, [0, 9], kp=1, ki=0, kd=0, tension=1, max_tension=2, integral_limit=1)


@pytest.mark.parametrize("mode", ["computed_torque", "pid"])
def test_target_rates_are_the_derivative_of_the_targets_along_a_followed_motion(mode):
    """The velocity feedforward: on a motion followed exactly, the rates the law reports match the change of
    its targets from tick to tick (so the motors, moved along them, arrive where the next command puts them)."""
    from wrist_control.loop import ControlLoop
    from wrist_control.settings import SPECS, default_params_path
    from wrist_control.trajectories import Trajectory
    from wrist_parameters.specs import load_defaults

    parameters = load_defaults(default_params_path(), "wrist_controller", SPECS)
    loop = ControlLoop(WristModel.from_yaml(), mode, parameters)
    trajectory = Trajectory(np.array([[0.0, 0.0], [0.8, -0.3]]), np.array([2.0]))
    loop.set_reference(trajectory)
    outputs = []
    for k in range(200):
        angles, rates, _ = trajectory.sample(0.01 * k)
        loop.update_feedback(0.01 * k, angles, rates)
        outputs.append(loop.step(0.01 * k).output)
    lengths = np.array([o.lengths for o in outputs])
    tensions = np.array([o.tensions for o in outputs])
    length_rates = np.array([o.length_rates for o in outputs])
    tension_rates = np.array([o.tension_rates for o in outputs])
    middle = slice(10, 190)
    observed = np.gradient(lengths, 0.01, axis=0)[middle]
    assert np.abs(length_rates).max() > 0.01  # m/s: the motion really moves the tendons
    assert np.abs(length_rates[middle] - observed).max() < 0.03 * np.abs(observed).max()
    observed_tension = np.gradient(tensions, 0.01, axis=0)[middle]
    if mode == "pid":
        assert np.all(tension_rates == 0.0)
    else:
        assert np.abs(tension_rates[middle] - observed_tension).max() < 0.05 * np.abs(observed_tension).max()
