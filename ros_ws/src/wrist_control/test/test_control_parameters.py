"""Parameter specs and the controller's YAML defaults."""

from pathlib import Path

import pytest

from wrist_control.settings import SPECS
from wrist_parameters.specs import ParameterSpec, load_defaults

YAML = Path(__file__).parents[1] / "config" / "wrist_control.yaml"


def test_shipped_yaml_matches_the_node_specs():
    specs = SPECS
    defaults = load_defaults(YAML, "wrist_controller", specs)
    assert set(defaults) == {s.name for s in specs}
    assert defaults["mode"] == "computed_torque"


def test_number_out_of_range_names_the_range_and_unit():
    spec = ParameterSpec("rate", "loop rate", minimum=1.0, maximum=1000.0, unit="Hz")
    assert spec.check(0.0) == "rate must be in [1, 1000] Hz, got 0.0"
    assert "must be a number in Hz" in spec.check("fast")


def test_array_length_and_elements_are_checked():
    spec = ParameterSpec("kp", "gains", kind="float_array", minimum=0.0, length=2)
    assert "must be 2 numbers" in spec.check([1.0])
    assert spec.check([1.0, -2.0]).startswith("kp[1] must be in [0, inf]")
    assert spec.check([1, 2.5]) is None


def test_string_choices_are_enforced():
    spec = ParameterSpec("mode", "law", kind="string", choices=("computed_torque", "pid"))
    assert spec.check("lqr") == "mode must be one of ['computed_torque', 'pid'], got 'lqr'"


def test_missing_parameter_is_named(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("wrist_controller:\n  ros__parameters:\n    mode: pid\n")
    with pytest.raises(ValueError, match="parameter 'rate'"):
        load_defaults(
            bad,
            "wrist_controller",
            (ParameterSpec("mode", "law", kind="string"), ParameterSpec("rate", "loop rate")),
        )


def test_unknown_parameter_is_named(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("wrist_controller:\n  ros__parameters:\n    mode: pid\n    gain: 1.0\n")
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) \['gain'\]"):
        load_defaults(bad, "wrist_controller", (ParameterSpec("mode", "law", kind="string"),))


@pytest.mark.parametrize(
    ("name", "value", "expected"),
    [
        ("feedback_notch_frequency", -1.0, "feedback_notch_frequency must be in [0, 500] Hz, got -1.0"),
        ("feedback_notch_damping", 0.0, "feedback_notch_damping must be in [0.01, 10], got 0.0"),
        ("adaptation_smoothing", -0.1, "adaptation_smoothing must be in [0, 100] s, got -0.1"),
        ("adaptation_smoothing", "slow", "must be a number in s"),
    ],
)
def test_the_notch_and_smoothing_refuse_bad_values_with_the_range(name, value, expected):
    spec = next(s for s in SPECS if s.name == name)
    assert expected in spec.check(value)
