"""The tracker node's parameters without ROS: the installed defaults, the rules, the tracker they build."""

from __future__ import annotations

import pytest

from aruco_tracker.layout import LayoutError
from aruco_tracker.settings import IMAGE_TRANSPORTS, RULES, SPECS, build_tracker, installed_defaults


@pytest.fixture(scope="module")
def defaults():
    return installed_defaults()


def test_the_package_yaml_gives_every_parameter(defaults):
    assert sorted(defaults) == sorted(spec.name for spec in SPECS)
    assert defaults["image_transport"] in IMAGE_TRANSPORTS


def test_the_built_tracker_runs_on_the_values_of_the_same_names(defaults):
    values = {
        **defaults,
        "max_reprojection_error": 2.5,
        "jump_tolerance": 0.1,
        "measurement_std": 0.004,
        "max_gap": 1.5,
        "corner_refinement_window": 6,
        "adaptive_threshold_window_max": 11,
    }
    tracker = build_tracker(values)
    assert (tracker.gates.max_reprojection_error, tracker.gates.jump_tolerance) == (2.5, 0.1)
    assert (tracker.filter_settings.measurement_std, tracker.filter_settings.max_gap) == (0.004, 1.5)
    assert tracker.detector.settings.corner_refinement_window == 6
    assert tracker.detector.settings.adaptive_threshold_window_max == 11
    assert tracker.detector.settings.dictionary == tracker.layout.dictionary
    assert tracker.max_principal_point_offset == defaults["max_principal_point_offset"]


def test_a_missing_layout_file_is_refused_with_its_name(defaults, tmp_path):
    missing = tmp_path / "no_layout.yaml"
    with pytest.raises(LayoutError, match=r"no_layout\.yaml"):
        build_tracker({**defaults, "layout_file": str(missing)})


@pytest.mark.parametrize(
    ("name", "value"), [("corner_refinement_window", 4.5), ("adaptive_threshold_window_step", "10")]
)
def test_a_setting_of_the_wrong_type_is_a_value_error_with_opencvs_reason(defaults, name, value):
    # OpenCV's parameters raise TypeError; the parameter protocol refuses a change by ValueError
    with pytest.raises(ValueError, match="integer"):
        build_tracker({**defaults, name: value})


def reasons(values: dict) -> list[str]:
    return [reason for reason in (rule(values) for rule in RULES) if reason is not None]


def test_the_rules_refuse_an_unknown_transport_and_a_window_min_above_its_max(defaults):
    assert reasons(defaults) == []
    (reason,) = reasons({**defaults, "image_transport": "theora"})
    assert "image_transport 'theora' is not supported" in reason and "raw, compressed" in reason
    (reason,) = reasons({**defaults, "adaptive_threshold_window_min": 9, "adaptive_threshold_window_max": 7})
    assert "adaptive_threshold_window_min" in reason and "adaptive_threshold_window_max" in reason
