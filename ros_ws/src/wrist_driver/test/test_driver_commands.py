"""Command validation: accepted commands become step targets; everything else is refused with a reason."""

import math

import pytest

from wrist_driver.commands import CommandEnvelope, decide
from wrist_driver.mapping import MotorMapping

MAPPING = MotorMapping()
STEPS_PER_RADIAN = MAPPING.microsteps_per_rev / (2 * math.pi)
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
    # tendon_5 (motor 4) shortens at 6 mm/s on the 6 mm spool: +1 rad/s = N / 2π steps/s (N microsteps/rev)
    decision = command(names=list(reversed(NAMES)), length_rates=[-0.006, 0.0, 0.0, 0.0, 0.0])
    assert decision.velocities == (0, 0, 0, round(STEPS_PER_RADIAN * 1000))
    assert decision.limited == ()


def test_tension_rates_move_the_spools_only_through_the_tendon_compliance():
    stiff = command(tension_rates=[100.0] * 5)
    mapping = MotorMapping(tendon_compliance=1e-4)
    compliant = command(tension_rates=[100.0] * 5, mapping=mapping)
    assert stiff.velocities == (0, 0, 0, 0)
    assert compliant.velocities == (round(0.01 / 0.006 * STEPS_PER_RADIAN * 1000),) * 4


def test_a_velocity_beyond_max_speed_is_limited_to_it_and_named():
    decision = command(length_rates=[-1.0, 0.0, 0.0, 0.0, 1.0])  # 1 m/s: far beyond max_speed (3π rad/s)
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


# -- the command envelope: what the wrist and its motors allow (issue 13, item 2) --------------------------

# The rig's: 0.35 N m / 8 mm, the YAML's length limits.
ENVELOPE = CommandEnvelope(
    max_tension=0.35 / 0.008,
    tendon_shortening=0.09,
    tendon_lengthening=0.06,
    backbone_shortening=0.056,
    backbone_lengthening=0.03,
)


def enveloped(**overrides):
    return command(envelope=ENVELOPE, **overrides)


@pytest.mark.parametrize(
    ("overrides", "category", "fragment"),
    [
        ({"tensions": [2.0, 100.0, 2.0, 2.0, 2.0]}, "tension", "tendon_2 100.0 N"),
        ({"tensions": [2.0, 43.76, 2.0, 2.0, 2.0]}, "tension", "max_tension 43.75 N"),
        ({"tensions": [-0.1, 2.0, 2.0, 2.0, 2.0]}, "tension", "tendons only pull"),
        # issue 13: all four reeled in 70 mm together (inside the travel): the axis cannot get that short
        ({"lengths": [0.03] * 5}, "length", "mean tendon length 0.0300 m at the command"),
        ({"lengths": [0.1, 0.1, 0.1, 0.1, 0.165]}, "length", "tendon_5 length 0.1650 m at the command"),
        ({"lengths": [0.1, 0.1, 0.1, 0.1, 0.009]}, "length", "tendon_5 length 0.0090 m"),
        # 2 mm inside the lengthening limit, paying out at 0.1 m/s: 3 mm beyond it 50 ms ahead
        (
            {"lengths": [0.158, 0.042, 0.1, 0.1, 0.1], "length_rates": [0.1] + [0.0] * 4},
            "length",
            "50 ms ahead",
        ),
    ],
)
def test_a_command_beyond_the_envelope_is_refused_naming_the_limit(overrides, category, fragment):
    decision = enveloped(**overrides)
    assert (decision.accepted, decision.category) == (False, category)
    assert fragment in decision.reason, decision.reason


@pytest.mark.parametrize(
    "overrides",
    [
        {"tensions": [43.75, 43.75, 0.0, 0.0, 43.75]},  # at the motors' limit, exactly
        {"lengths": [0.06, 0.14, 0.1, 0.1, 0.1]},  # a bend: one tendon 40 mm in, the opposite 40 mm out
        {"lengths": [0.055, 0.055, 0.1, 0.055, 0.055]},  # the axis compressed by 45 mm (all four at ~37 N)
    ],
)
def test_commands_within_the_envelope_pass(overrides):
    decision = enveloped(**overrides)
    assert decision.accepted, decision.reason
    assert len(decision.angles) == 4


def test_the_undriven_tendon_is_outside_the_envelope_s_concern():
    assert enveloped(tensions=[2.0, 2.0, 500.0, 2.0, 2.0], lengths=[0.1, 0.1, 0.5, 0.1, 0.1]).accepted


def test_an_envelope_names_a_limit_that_is_not_positive():
    with pytest.raises(ValueError, match=r"tendon_lengthening 0\.0 must be > 0"):
        CommandEnvelope(tendon_lengthening=0.0)
    assert "43.75 N" in ENVELOPE.describe() and "-90.0/+60.0 mm" in ENVELOPE.describe()


def test_the_default_envelope_checks_nothing_but_the_sign_of_tensions():
    assert command(tensions=[2.0, 1e4, 2.0, 2.0, 2.0]).accepted
