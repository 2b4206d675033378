"""The ROS-free half of wrist_parameters: specs, defaults, rules and the batch protocol of ParameterSet."""

from __future__ import annotations

import pytest

from wrist_parameters.specs import ParameterSet, ParameterSpec, check_values, load_defaults, ordered

SPECS = (
    ParameterSpec("mode", "law", kind="string", choices=("fast", "slow")),
    ParameterSpec("min_tension", "lowest tension", minimum=0.0, maximum=100.0, unit="N"),
    ParameterSpec("max_tension", "highest tension", minimum=0.1, maximum=200.0, unit="N"),
    ParameterSpec("gains", "gains", kind="float_array", minimum=0.0, length=2),
    ParameterSpec("motors", "tendon per motor", kind="int_array", minimum=1, maximum=5),
    ParameterSpec("rate", "loop rate", minimum=1.0, maximum=1000.0, unit="Hz", read_only=True),
)
RULES = (ordered("min_tension", "max_tension", unit="N"),)
START = {
    "mode": "fast",
    "min_tension": 2.0,
    "max_tension": 40.0,
    "gains": [1.0, 2.0],
    "motors": [1, 2],
    "rate": 100.0,
}


class Node:
    """What a node keeps: the object it runs on, swapped in by apply, and every build and apply seen."""

    def __init__(self, fail_build_on: float | None = None) -> None:
        self.law: dict | None = None
        self.builds: list[dict] = []
        self.applies: list[object] = []
        self.fail_build_on = fail_build_on

    def build(self, candidate: dict) -> tuple[str, dict]:
        self.builds.append(candidate)
        if candidate["max_tension"] == self.fail_build_on:
            raise ValueError(f"max_tension {candidate['max_tension']} N: the motors cannot hold it")
        return ("law", candidate)

    def apply(self, built: tuple[str, dict]) -> None:
        self.applies.append(built)
        self.law = built[1]


def parameter_set(node: Node, **options) -> ParameterSet:
    return ParameterSet(SPECS, START, rules=RULES, build=node.build, apply=node.apply, **options)


def test_a_number_out_of_range_names_the_range_and_unit():
    spec = ParameterSpec("rate", "loop rate", minimum=1.0, maximum=1000.0, unit="Hz")
    assert spec.check(0.0) == "rate must be in [1, 1000] Hz, got 0.0"
    assert "must be a number in Hz" in spec.check("fast")
    assert spec.check(float("nan")).startswith("rate must be in [1, 1000] Hz")


def test_integer_arrays_are_checked_element_by_element():
    spec = ParameterSpec("motors", "tendon per motor", kind="int_array", minimum=1, maximum=5, length=2)
    assert spec.check([1, 5]) is None
    assert spec.check([1, 6]) == "motors[1] must be in [1, 5], got 6"
    assert spec.check([1, 2.0]) == "motors[1] must be an integer, got 2.0"
    assert spec.check([1]) == "motors must be 2 integers, got [1]"
    assert spec.coerce((1, 2)) == [1, 2]


def test_arrays_as_ros_gives_them_are_plain_lists():
    from array import array

    spec = ParameterSpec("gains", "gains", kind="float_array", minimum=0.0, length=2)
    assert spec.plain(array("d", [1.0, 2.0])) == [1.0, 2.0]
    assert spec.check(array("d", [1.0, -2.0])) == "gains[1] must be in [0, inf], got -2.0"


def test_the_descriptor_text_says_the_unit_and_the_choices():
    mode = ParameterSpec("mode", "control law", kind="string", choices=("a", "b"))
    assert mode.full_description == "control law (one of a, b)"
    assert mode.additional_constraints == "one of a, b"
    assert ParameterSpec("t", "tension", unit="N").full_description == "tension [N]"
    assert ParameterSpec("x", "x", kind="string", constraints="a path").additional_constraints == "a path"


def test_an_unknown_kind_is_refused():
    with pytest.raises(ValueError, match="unknown kind 'complex'"):
        ParameterSpec("z", "z", kind="complex")


def test_ordered_names_both_parameters_and_their_values():
    strict = ordered("min_tension", "max_tension", unit="N")
    assert strict({"min_tension": 50.0, "max_tension": 40.0}) == (
        "min_tension (50.0 N) must be below max_tension (40.0 N)"
    )
    assert strict({"min_tension": 40.0, "max_tension": 40.0}) is not None
    at_most = ordered("window_min", "window_max", strict=False)
    assert at_most({"window_min": 7, "window_max": 7}) is None
    assert at_most({"window_min": 9, "window_max": 7}) == "window_min (9) must be at most window_max (7)"


def test_rules_are_asked_only_once_every_value_is_right_alone():
    asked = []

    def rule(values):
        asked.append(values)
        return None

    assert check_values(SPECS, {**START, "max_tension": "high"}, [rule]).startswith("max_tension must be")
    assert asked == []
    assert check_values(SPECS, START, [rule]) is None and asked == [START]


def test_every_broken_rule_is_named():
    second = ordered("max_tension", "rate")
    reason = check_values(SPECS, {**START, "min_tension": 50.0}, [*RULES, second])
    assert reason == "min_tension (50.0 N) must be below max_tension (40.0 N)"
    reason = check_values(
        SPECS, {**START, "min_tension": 50.0, "max_tension": 45.0, "rate": 10.0}, [*RULES, second]
    )
    assert (
        reason
        == "min_tension (50.0 N) must be below max_tension (45.0 N); max_tension (45.0) must be below rate (10.0)"
    )


def test_starting_values_that_break_a_rule_are_refused_with_the_reason():
    with pytest.raises(ValueError, match=r"min_tension \(50.0 N\) must be below max_tension \(40.0 N\)"):
        ParameterSet(SPECS, {**START, "min_tension": 50.0}, rules=RULES)
    with pytest.raises(ValueError, match=r"parameter\(s\) \['rate'\] have no value"):
        ParameterSet(SPECS, {k: v for k, v in START.items() if k != "rate"})


def test_the_starting_values_are_in_force_coerced_and_not_built():
    node = Node()
    parameters = parameter_set(node)
    assert dict(parameters) == START and isinstance(parameters["max_tension"], float)
    assert node.builds == [] and node.applies == []


def test_a_cross_invalid_change_is_refused_with_the_reason_and_nothing_changes():
    """Issue 11: min_tension 50 N is in range alone, but above max_tension 40 N."""
    node = Node()
    parameters = parameter_set(node)
    reason = parameters.change({"min_tension": 50.0})
    assert reason == "min_tension (50.0 N) must be below max_tension (40.0 N)"
    assert dict(parameters) == START
    assert node.builds == [] and node.applies == [] and node.law is None


def test_a_batch_is_judged_whole_and_applied_as_one():
    node = Node()
    parameters = parameter_set(node)
    # min_tension 45 alone is refused (above 40), with max_tension 50 in the same batch it is fine
    assert parameters.change({"min_tension": 45.0}) is not None
    assert parameters.change({"min_tension": 45.0, "max_tension": 50.0}) is None
    assert parameters["min_tension"] == 45.0 and parameters["max_tension"] == 50.0
    expected = {**START, "min_tension": 45.0, "max_tension": 50.0}
    assert node.builds == [expected] and node.applies == [("law", expected)] and node.law == expected


def test_a_batch_with_one_bad_value_keeps_none_of_it():
    node = Node()
    parameters = parameter_set(node)
    reason = parameters.change({"min_tension": 5.0, "gains": [1.0, -1.0]})
    assert reason == "gains[1] must be in [0, inf], got -1.0"
    assert dict(parameters) == START and node.builds == []


def test_a_build_that_fails_refuses_the_change_and_nothing_is_applied():
    node = Node(fail_build_on=150.0)
    parameters = parameter_set(node)
    assert parameters.change({"max_tension": 150.0}) == "max_tension 150.0 N: the motors cannot hold it"
    assert dict(parameters) == START and node.applies == [] and node.law is None


def test_apply_sees_the_old_values_in_the_set_and_the_new_in_what_was_built():
    seen = []
    parameters = ParameterSet(
        SPECS, START, rules=RULES, apply=lambda built: seen.append((parameters["mode"], built["mode"]))
    )
    assert parameters.change({"mode": "slow"}) is None
    assert seen == [("fast", "slow")] and parameters["mode"] == "slow"


def test_an_apply_that_refuses_leaves_the_values_in_force():
    def apply(built):
        raise ValueError("the law cannot be built with these gains")

    parameters = ParameterSet(SPECS, START, rules=RULES, apply=apply)
    assert parameters.change({"gains": [3.0, 4.0]}) == "the law cannot be built with these gains"
    assert parameters["gains"] == [1.0, 2.0]


def test_a_guard_refuses_by_name_whatever_the_value():
    configured = {"now": False}

    def guard(names):
        if configured["now"] and "motors" in names:
            return "motors is read at configure; the driver is inactive: deactivate and cleanup first"
        return None

    node = Node()
    parameters = parameter_set(node, guard=guard)
    assert parameters.change({"motors": [2, 3]}) is None
    configured["now"] = True
    assert "read at configure" in parameters.change({"motors": [2, 3], "mode": "slow"})
    assert parameters["motors"] == [2, 3] and parameters["mode"] == "fast" and len(node.applies) == 1


def test_an_unknown_name_is_refused():
    parameters = ParameterSet(SPECS, START, rules=RULES)
    assert parameters.change({"gain": 1.0}).startswith("unknown parameter(s) ['gain']")


def test_defaults_are_read_and_checked(tmp_path):
    good = tmp_path / "good.yaml"
    good.write_text("node:\n  ros__parameters:\n    rate: 100\n    mode: fast\n")
    specs = (SPECS[0], SPECS[5])
    assert load_defaults(good, "node", specs) == {"mode": "fast", "rate": 100.0}
    bad = tmp_path / "bad.yaml"
    bad.write_text("node:\n  ros__parameters:\n    rate: 0.5\n    mode: fast\n")
    with pytest.raises(ValueError, match=r"bad.yaml: rate must be in \[1, 1000\] Hz, got 0.5"):
        load_defaults(bad, "node", specs)
    missing = tmp_path / "missing.yaml"
    missing.write_text("node:\n  ros__parameters:\n    rate: 100.0\n")
    with pytest.raises(ValueError, match=r"missing.yaml: parameter 'mode' \(law\) is missing"):
        load_defaults(missing, "node", specs)
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) \['mode'\]"):
        load_defaults(good, "node", (SPECS[5],))
