"""The rig's transmission: the driver mapping derived from the wrist description, agreeing with the plant."""

import copy

import numpy as np
import pytest
import yaml

from wrist_model.description import WristDescription, load_config
from wrist_model.plant import PlantParameters, WristPlant, scale_config
from wrist_model.transmission import (
    TRANSMISSION_SOURCES,
    load_rig_transmission,
    pretension_equilibrium,
    rig_transmission,
)
from wrist_model.wrist import WristModel


@pytest.fixture(scope="module")
def model():
    return WristModel.from_yaml()


@pytest.fixture(scope="module")
def transmission(model):
    return rig_transmission(model)


def test_every_value_is_the_description_s_own(transmission):
    described = WristDescription.load()
    assert list(transmission) == list(TRANSMISSION_SOURCES)
    assert transmission["motor_tendons"] == [1, 2, 4, 5]  # 1-based: tendons 1, 2, 4, 5 (DESIGN.md §2)
    assert transmission["motor_tendons"] == [i + 1 for i in described.motor_tendons]
    assert transmission["spool_radius"] == described.spool_radius == 0.008
    assert transmission["microsteps_per_rev"] == described.microsteps_per_rev == 6400
    assert transmission["zero_tension"] == described.pretension == 2.0
    assert transmission["tendon_compliance"] == 1.0 / described.tendon_stiffness
    assert transmission["max_speed"] == described.max_speed == 6.0
    assert transmission["motor_torque"] == described.max_torque == 0.35


def test_the_values_are_plain_python_for_ros_parameters_and_yaml(transmission):
    kinds = {name: type(value) for name, value in transmission.items()}
    assert kinds["motor_tendons"] is list and all(type(t) is int for t in transmission["motor_tendons"])
    assert kinds["zero_lengths"] is list and all(type(x) is float for x in transmission["zero_lengths"])
    assert kinds["microsteps_per_rev"] is int
    for name in ("spool_radius", "zero_tension", "tendon_compliance", "max_speed", "motor_torque"):
        assert kinds[name] is float, name
    assert yaml.safe_load(yaml.safe_dump(transmission)) == transmission  # survives a params file exactly


def test_the_zero_is_where_the_plant_starts_under_the_pretension(model, transmission):
    plant = WristPlant(model)
    driven = list(model.motor_tendons)
    assert transmission["zero_lengths"] == [float(x) for x in plant.reference_lengths[driven]]
    # The plant's tendons carry exactly the zero tension there: the mapping's zero is the plant's.
    np.testing.assert_allclose(plant.tendon_tensions()[driven], transmission["zero_tension"], rtol=1e-12)
    # The pretension compresses the wrist evenly (four tendons at the corners of a square): all four equal,
    # shorter than the unloaded 0.1 m rod.
    assert len(set(transmission["zero_lengths"])) == 1
    assert 0.09 < transmission["zero_lengths"][0] < WristDescription.load().length


def test_the_zero_holds_no_payload_whatever_the_model_holds(transmission):
    loaded = WristModel.from_yaml().with_payload(0.5)
    assert rig_transmission(loaded) == transmission
    assert loaded.payload_mass == 0.5  # left as it was
    q_zero = pretension_equilibrium(WristModel.from_yaml())
    assert np.allclose(WristModel.from_yaml().angles(q_zero), 0.0, atol=1e-9)


def test_the_plant_reads_the_same_description(model):
    described = WristDescription.from_config(model.config)
    parameters = PlantParameters.from_wrist(model)
    assert (
        parameters.tendon_stiffness,
        parameters.spool_radius,
        parameters.step_angle,
        parameters.microsteps,
        parameters.max_speed,
        parameters.max_torque,
        parameters.pretension,
        parameters.passive_tension,
    ) == (
        described.tendon_stiffness,
        described.spool_radius,
        described.step_angle,
        described.microsteps,
        described.max_speed,
        described.max_torque,
        described.pretension,
        described.pretension,
    )
    assert parameters.max_tension == described.max_tension
    assert round(2 * np.pi / parameters.resolution) == described.microsteps_per_rev


def test_a_changed_description_changes_the_transmission(tmp_path, transmission):
    config = copy.deepcopy(load_config())
    config["motors"].update(spool_radius=0.01, microsteps=32, tendon_stiffness=2000.0, pretension=3.0)
    path = tmp_path / "wrist.yaml"
    path.write_text(yaml.safe_dump(config))
    changed = load_rig_transmission(path)
    assert changed["spool_radius"] == 0.01
    assert changed["microsteps_per_rev"] == 6400
    assert changed["tendon_compliance"] == 1.0 / 2000.0
    assert changed["zero_tension"] == 3.0
    assert changed["zero_lengths"][0] < transmission["zero_lengths"][0]  # more pretension, more compression
    assert changed == rig_transmission(WristModel.from_yaml(path))


def test_a_mismatched_model_describes_the_mismatched_rig(model, transmission):
    softer = WristModel(scale_config(model.config, {"springs.rate": 0.8}))
    zero = rig_transmission(softer)["zero_lengths"][0]
    assert zero < transmission["zero_lengths"][0]  # softer springs: compressed further
    assert rig_transmission(model) == transmission  # the nominal one is unchanged by it


def test_a_bad_description_is_named(tmp_path):
    config = copy.deepcopy(load_config())
    config["motors"]["tendon_stiffness"] = 0.0
    path = tmp_path / "wrist.yaml"
    path.write_text(yaml.safe_dump(config))
    with pytest.raises(ValueError, match=r"motors\.tendon_stiffness must be > 0"):
        load_rig_transmission(path)
