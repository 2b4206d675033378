"""Command validation: accepted commands become step targets; everything else is refused with a reason."""

import math

import pytest

from wrist_driver.commands import decide
from wrist_driver.mapping import MotorMapping

MAPPING = MotorMapping()
NAMES = ["tendon_1", "tendon_2", "tendon_3", "tendon_4", "tendon_5"]


def command(**overrides):
    fields = {
        "names": list(NAMES),
        "tensions": [2.0] * 5,
        "lengths": [0.1] * 5,
        "age": 0.01,
        "mapping": MAPPING,
        "max_age": 0.5,
    }
    fields.update(overrides)
    return decide(**fields)


def test_a_command_at_the_zero_lengths_maps_to_the_zero_steps():
    assert command().targets == (0, 0, 0, 0)


def test_motors_follow_their_tendons_in_any_name_order():
    decision = command(names=list(reversed(NAMES)), lengths=[0.09, 0.1, 0.1, 0.1, 0.1])
    # reversed order: the 0.09 m length belongs to tendon_5, driven by motor 4
    assert decision.targets[:3] == (0, 0, 0) and decision.targets[3] > 0


@pytest.mark.parametrize(
    ("overrides", "category"),
    [
        ({"age": 2.0}, "stale"),
        ({"age": None}, "stale"),
        ({"age": -2.0}, "stale"),
        ({"tensions": [2.0] * 4}, "size"),
        ({"names": ["tendon_1", "tendon_2", "tendon_3", "tendon_4", "tendon_9"]}, "names"),
        ({"names": ["tendon_1", "tendon_1", "tendon_3", "tendon_4", "tendon_5"]}, "names"),
        ({"names": NAMES[:3], "tensions": [2.0] * 3, "lengths": [0.1] * 3}, "names"),
        ({"lengths": [0.1, math.nan, 0.1, 0.1, 0.1]}, "not_finite"),
        ({"tensions": [2.0, 2.0, 2.0, math.inf, 2.0]}, "not_finite"),
        ({"tensions": [-1.0, 2.0, 2.0, 2.0, 2.0]}, "tension"),
        ({"lengths": [0.1, 0.1, 0.1, 0.1, 0.0]}, "travel"),
    ],
)
def test_bad_commands_are_refused_in_their_category(overrides, category):
    decision = command(**overrides)
    assert not decision.accepted
    assert decision.category == category
    assert decision.reason


def test_the_central_tendon_may_be_left_out():
    names = ["tendon_1", "tendon_2", "tendon_4", "tendon_5"]
    assert command(names=names, tensions=[2.0] * 4, lengths=[0.1] * 4).accepted


def test_empty_rates_make_a_fixed_target():
    decision = command(lengths=[0.099] * 5)
    assert decision.accepted and decision.velocities == (0, 0, 0, 0)
    assert decision.targets == command(lengths=[0.099] * 5, length_rates=[0.0] * 5).targets


def test_rates_become_motor_velocities_in_millisteps_per_second_in_any_name_order():
    # tendon_5 (motor 4) shortens at 6 mm/s on the 6 mm spool: +1 rad/s = 1600 / 2π steps/s
    decision = command(names=list(reversed(NAMES)), length_rates=[-0.006, 0.0, 0.0, 0.0, 0.0])
    assert decision.velocities == (0, 0, 0, round(1600 / (2 * math.pi) * 1000))
    assert decision.limited == ()


def test_tension_rates_move_the_spools_only_through_the_tendon_compliance():
    stiff = command(tension_rates=[100.0] * 5)
    mapping = MotorMapping(tendon_compliance=1e-4)
    compliant = command(tension_rates=[100.0] * 5, mapping=mapping)
    assert stiff.velocities == (0, 0, 0, 0)
    assert compliant.velocities == (round(0.01 / 0.006 * 1600 / (2 * math.pi) * 1000),) * 4


def test_a_velocity_beyond_max_speed_is_limited_to_it_and_named():
    decision = command(length_rates=[-1.0, 0.0, 0.0, 0.0, 1.0])  # 1 m/s: far beyond 4π rad/s
    limit = MAPPING.speed_limit_steps() * 1000
    assert decision.accepted
    assert decision.velocities == (limit, 0, 0, -limit)
    assert decision.limited == ("motor_1", "motor_4")


@pytest.mark.parametrize(
    ("overrides", "category", "fragment"),
    [
        ({"length_rates": [0.0] * 4}, "size", "length_rates has 4 entries"),
        ({"tension_rates": [0.0] * 6}, "size", "tension_rates has 6 entries"),
        ({"length_rates": [0.0, math.nan, 0.0, 0.0, 0.0]}, "not_finite", "tendon_2 length_rate=nan"),
        ({"tension_rates": [0.0, 0.0, 0.0, 0.0, -math.inf]}, "not_finite", "tendon_5 tension_rate=-inf"),
        # 2 mm inside the travel limit, moving out at 50 mm/s: the 50 ms lead would carry it 2.5 mm beyond
        (
            {"lengths": [0.1 - 0.006 * 3 * math.pi + 0.002] + [0.1] * 4, "length_rates": [-0.05] + [0.0] * 4},
            "travel",
            "within the device's 50 ms lead",
        ),
    ],
)
def test_bad_rates_are_refused_in_their_category_naming_the_field(overrides, category, fragment):
    decision = command(**overrides)
    assert (decision.accepted, decision.category) == (False, category)
    assert fragment in decision.reason


def test_a_nan_in_the_undriven_tendon_rate_does_not_matter():
    assert command(length_rates=[0.0, 0.0, math.nan, 0.0, 0.0]).accepted  # tendon_3 has no motor
