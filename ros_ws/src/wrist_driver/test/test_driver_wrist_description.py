"""The driver's mapping defaults come from the wrist description, and its overrides are named (no ROS)."""

import array
import copy
import itertools
from pathlib import Path

import numpy as np
import pytest
import yaml

from wrist_driver.diagnostics import CommandCounters, driver_report
from wrist_driver.wrist_description import DESCRIBED, DescribedMapping, resolve_wrist_config
from wrist_model.description import default_config_path, load_config
from wrist_model.transmission import TRANSMISSION_SOURCES, load_rig_transmission
from wrist_model.wrist import WristModel

DRIVER_YAML = Path(__file__).resolve().parents[1] / "config" / "wrist_driver.yaml"


@pytest.fixture(scope="module")
def described():
    return DescribedMapping.load("")


def driver_yaml() -> dict:
    return yaml.safe_load(DRIVER_YAML.read_text())["wrist_driver"]["ros__parameters"]


def test_the_described_parameters_are_the_transmission_s():
    assert DESCRIBED == TRANSMISSION_SOURCES


def test_the_defaults_are_the_transmission_of_wrist_model_s_wrist_yaml(described):
    assert described.path == default_config_path().resolve() == resolve_wrist_config("")
    assert dict(described.values) == load_rig_transmission()  # exactly, every digit
    assert described.seconds > 0.0


def test_the_driver_yaml_copies_none_of_them():
    parameters = driver_yaml()
    assert not set(DESCRIBED) & set(parameters), "wrist_driver.yaml repeats values of the wrist description"
    assert parameters["wrist_config"] == ""


def test_values_equal_to_the_description_are_no_override(described):
    # As ROS hands them back: arrays as array.array, or tuples.
    effective = dict(described.values)
    effective["zero_lengths"] = array.array("d", described.values["zero_lengths"])
    effective["motor_tendons"] = tuple(described.values["motor_tendons"])
    assert described.overrides(effective) == {}
    assert described.warnings(effective) == []
    assert dict(described.diagnostic_values(effective)) == {
        "wrist_config": str(described.path),
        "mapping_overrides": "",
    }
    line = described.start_line(effective)
    assert str(described.path) in line and "overridden" not in line
    assert repr(described.values["zero_lengths"][0]) in line  # every digit, as the parameter holds it
    assert "max tension 43.75 N" in line


def test_an_override_that_disagrees_is_named_with_both_values(described):
    effective = {**described.values, "spool_radius": 0.006, "zero_lengths": [0.1] * 4}
    assert described.overrides(effective) == {"spool_radius": 0.006, "zero_lengths": [0.1] * 4}
    warnings = described.warnings(effective)
    assert len(warnings) == 2
    assert "spool_radius 0.006 m" in warnings[0] and "0.008 m" in warnings[0]
    assert str(described.path) in warnings[0] and "motors.spool_radius" in warnings[0]
    assert warnings[1].startswith("zero_lengths [0.1, 0.1, 0.1, 0.1] m")
    overrides = dict(described.diagnostic_values(effective))["mapping_overrides"]
    assert overrides.startswith("spool_radius=0.006 (wrist.yaml: 0.008); zero_lengths=[0.1, 0.1, 0.1, 0.1]")
    assert "overridden by parameters: spool_radius, zero_lengths" in described.start_line(effective)


def test_another_wrist_config_gives_its_own_values(tmp_path, described):
    config = copy.deepcopy(load_config())
    config["motors"]["spool_radius"] = 0.01
    path = tmp_path / "wrist.yaml"
    path.write_text(yaml.safe_dump(config))
    other = DescribedMapping.load(str(path))
    assert other.path == path.resolve()
    assert other.values["spool_radius"] == 0.01
    assert other.values["zero_lengths"] == described.values["zero_lengths"]  # the spool moves no disc


def test_a_wrist_config_that_does_not_load_is_named(tmp_path):
    missing = tmp_path / "none.yaml"
    with pytest.raises(ValueError, match=rf"wrist_config {missing}: cannot derive"):
        DescribedMapping.load(str(missing))


def test_diagnostics_carry_the_configuration_values():
    values = dict(
        driver_report(
            "unconfigured", None, CommandCounters(), 0.0, 0.25, configuration=[("mapping_overrides", "x=1")]
        ).values
    )
    assert values["mapping_overrides"] == "x=1"


def length_changes(described, payload_mass: float) -> np.ndarray:
    """Each driven tendon's length minus its zero length (m), for every combination of 0 and the largest
    tension on the four motors (the undriven tendon at the pretension), with ``payload_mass`` in the hand."""
    model = WristModel.from_yaml(described.path)
    values = described.values
    largest = values["motor_torque"] / values["spool_radius"]
    driven, zero = list(model.motor_tendons), np.asarray(values["zero_lengths"])
    changes = []
    for corner in itertools.product((0.0, largest), repeat=len(driven)):
        tensions = model.motor_tensions(np.array(corner), values["zero_tension"])
        q = model.statics(tensions, payload_mass=payload_mass)
        changes.append(model.tendon_lengths(q)[driven] - zero)
    return np.array(changes)


def test_the_envelope_s_length_limits_bound_the_description_s_statics(described):
    """The four length limits of wrist_driver.yaml are margins over the description's statics (the YAML
    says how they were chosen): no tension the motors hold takes a tendon, or their mean, beyond them."""
    limits = driver_yaml()
    for payload in (0.0, 0.5):
        changes = length_changes(described, payload)
        assert changes.max() < limits["tendon_lengthening_limit"], payload
        assert -changes.mean(axis=1).min() < limits["backbone_shortening_limit"], payload
        assert changes.mean(axis=1).max() < limits["backbone_lengthening_limit"], payload
    assert -length_changes(described, 0.0).min() < limits["tendon_shortening_limit"]


@pytest.mark.xfail(
    strict=True,
    reason="with the 0.5 kg payload three motors at 43.75 N pull the fourth tendon in 92.4 mm, beyond the "
    "90 mm tendon_shortening_limit (wrist_driver.yaml's comment says 86.8 mm): reachable, yet refused",
)
def test_with_the_payload_the_tendon_shortening_stays_within_its_limit(described):
    assert -length_changes(described, 0.5).min() < driver_yaml()["tendon_shortening_limit"]
