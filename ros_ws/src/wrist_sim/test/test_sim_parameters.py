"""The sim's parameter specs and its YAML defaults."""

from pathlib import Path

import pytest

from wrist_parameters.specs import load_defaults
from wrist_sim.parameters import SPECS, plant_mismatch

PACKAGE_YAML = Path(__file__).parents[1] / "config" / "wrist_sim.yaml"


def test_shipped_yaml_is_valid_and_complete():
    defaults = load_defaults(PACKAGE_YAML, "wrist_sim", SPECS)
    assert set(defaults) == {spec.name for spec in SPECS}


def test_unknown_key_in_yaml_is_named(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(PACKAGE_YAML.read_text().replace("    step:", "    stepp:"))
    with pytest.raises(ValueError, match=r"unknown parameter.*stepp"):
        load_defaults(bad, "wrist_sim", SPECS)


def test_out_of_range_step_is_refused(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(PACKAGE_YAML.read_text().replace("    step: 0.005", "    step: 0.5"))
    with pytest.raises(ValueError, match=r"step must be in \[0.0001, 0.02\] s"):
        load_defaults(bad, "wrist_sim", SPECS)


def test_seed_must_be_an_integer(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(PACKAGE_YAML.read_text().replace("    seed: 0", "    seed: 1.5"))
    with pytest.raises(ValueError, match="seed must be an integer"):
        load_defaults(bad, "wrist_sim", SPECS)


def test_only_factors_other_than_one_scale_the_plant():
    assert plant_mismatch({"spring_rate_factor": 1.0, "hand_mass_factor": 1.0}) == {}
    assert plant_mismatch({"spring_rate_factor": 1.3, "hand_mass_factor": 1.0}) == {"springs.rate": 1.3}
    assert plant_mismatch({"spring_rate_factor": 1.0, "hand_mass_factor": 0.0}) == {"hand.mass": 0.0}
