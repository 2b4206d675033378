"""Closed-loop evaluation on the rig plant: the computed-torque law beats the kinematic PID baseline."""

import numpy as np
import pytest

from wrist_control.evaluation import Scenario, simulate
from wrist_control.settings import SPECS, default_params_path
from wrist_model.wrist import WristModel
from wrist_parameters.specs import load_defaults


@pytest.fixture(scope="module")
def runs():
    wrist = WristModel.from_yaml()
    parameters = load_defaults(default_params_path(), "wrist_controller", SPECS)
    target = np.deg2rad([30.0, 0.0])
    scenario = Scenario(motion_duration=1.5, hold=2.0)
    return {mode: simulate(wrist, mode, parameters, target, scenario) for mode in ("computed_torque", "pid")}


def test_computed_torque_reaches_and_holds_the_target(runs):
    run = runs["computed_torque"]
    assert np.rad2deg(run.metrics.steady_state_error) < 0.1
    assert np.isfinite(run.metrics.settling_time)


def test_computed_torque_tracks_better_than_the_kinematic_pid(runs):
    assert runs["computed_torque"].metrics.rmse_angle < runs["pid"].metrics.rmse_angle


def test_tendons_stay_within_the_motor_limit(runs):
    for run in runs.values():
        assert np.all(run.tensions <= 43.75 + 1e-9) and np.all(run.tensions >= 0.0)
