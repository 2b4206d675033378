"""Tendon ↔ motor mapping: the equations of wrist_driver.mapping and their limits."""

import math

import numpy as np
import pytest

from wrist_driver.mapping import MotorMapping


def test_shortening_a_tendon_by_one_spool_circumference_is_one_revolution():
    mapping = MotorMapping(
        spool_radius=0.01, microsteps_per_rev=1600, zero_lengths=(0.1,) * 4, zero_tension=0.0
    )
    lengths = np.full(4, 0.1 - 2 * math.pi * 0.01)
    steps = mapping.steps_for_angles(mapping.spool_angles(lengths, np.zeros(4)))
    assert steps.tolist() == [1600] * 4


def test_direction_and_zero_offset_apply_per_motor():
    mapping = MotorMapping(
        directions=(1, -1, 1, -1), zero_offset_steps=(0, 0, 100, 100), microsteps_per_rev=1600
    )
    steps = mapping.steps_for_angles(np.full(4, 2 * math.pi))
    assert steps.tolist() == [1600, -1600, 1700, -1500]


def test_tension_above_the_zero_tension_reels_in_the_stretch():
    mapping = MotorMapping(tendon_compliance=1e-4, zero_tension=2.0, spool_radius=0.005)
    angles = mapping.spool_angles(np.array(mapping.zero_lengths), np.full(4, 12.0))
    assert angles == pytest.approx(np.full(4, 1e-4 * 10.0 / 0.005))


def test_steps_to_lengths_inverts_lengths_to_steps_within_a_microstep():
    mapping = MotorMapping(tendon_compliance=2e-5, directions=(1, -1, -1, 1), zero_offset_steps=(5, -3, 0, 7))
    lengths = np.array([0.095, 0.1, 0.104, 0.0912])
    tensions = np.array([3.0, 10.0, 0.5, 20.0])
    steps = mapping.steps_for_angles(mapping.spool_angles(lengths, tensions))
    resolution = mapping.spool_radius / mapping.steps_per_radian
    assert mapping.tendon_lengths(steps, tensions) == pytest.approx(lengths, abs=resolution)


def test_travel_violations_name_the_motor_and_the_range():
    mapping = MotorMapping(travel_min=-1.0, travel_max=1.0)
    reasons = mapping.travel_violations(np.array([0.0, 1.5, 0.0, -2.0]))
    assert len(reasons) == 2
    assert reasons[0].startswith("motor_2 spool angle 1.5000 rad outside travel")


def test_rate_limits_convert_to_steps():
    mapping = MotorMapping(max_speed=2 * math.pi, max_acceleration=4 * math.pi, microsteps_per_rev=1600)
    assert (mapping.speed_limit_steps(), mapping.acceleration_limit_steps()) == (1600, 3200)


def test_inconsistent_configuration_is_refused_with_every_reason():
    with pytest.raises(ValueError) as error:
        MotorMapping(motor_tendons=(1, 1, 4, 9), directions=(1, 0, 1, 1), spool_radius=0.0)
    message = str(error.value)
    for fragment in ("tendon numbers 1..5", "two motors", "+1 or -1", "spool_radius"):
        assert fragment in message


def test_spool_rates_are_the_time_derivative_of_the_spool_angles():
    mapping = MotorMapping(tendon_compliance=3e-4, spool_radius=0.008, zero_tension=2.0)
    lengths, tensions = np.array([0.099, 0.1, 0.101, 0.0995]), np.array([3.0, 5.0, 2.0, 8.0])
    length_rates, tension_rates = np.array([0.002, -0.001, 0.0, 0.0005]), np.array([10.0, 0.0, -4.0, 1.5])
    dt = 1e-6
    numeric = (
        mapping.spool_angles(lengths + dt * length_rates, tensions + dt * tension_rates)
        - mapping.spool_angles(lengths, tensions)
    ) / dt
    assert mapping.spool_rates(length_rates, tension_rates) == pytest.approx(numeric, rel=1e-6)


def test_a_lengthening_tendon_pays_out_and_a_rising_tension_reels_in():
    mapping = MotorMapping(tendon_compliance=1e-4, spool_radius=0.005)
    rates = mapping.spool_rates(np.array([0.01, 0.0, 0.0, 0.0]), np.array([0.0, 50.0, 0.0, 0.0]))
    assert rates[0] == pytest.approx(-2.0)  # 10 mm/s out of a 5 mm spool: -2 rad/s
    assert rates[1] == pytest.approx(1.0)  # 50 N/s x 1e-4 m/N = 5 mm/s of stretch reeled in
    assert rates[2:].tolist() == [0.0, 0.0]


def test_step_rates_are_millisteps_per_second_with_the_winding_direction():
    mapping = MotorMapping(directions=(1, -1, 1, -1), microsteps_per_rev=1600)
    rates = mapping.step_rates_for_angle_rates(np.array([2 * math.pi, 2 * math.pi, -math.pi, 1e-7]))
    assert rates.tolist() == [1_600_000, -1_600_000, -800_000, 0]  # 1 rev/s = 1600 steps/s


def test_step_rates_agree_with_the_step_targets_along_a_ramp():
    """Targets n(t) and the rate ṅ come from one formula: n(t + 1 s) − n(t) = ṅ · 1 s within a step."""
    mapping = MotorMapping(directions=(1, -1, -1, 1), zero_offset_steps=(5, -3, 0, 7), tendon_compliance=2e-5)
    lengths, tensions = np.array([0.1, 0.098, 0.102, 0.1]), np.full(4, 3.0)
    length_rates, tension_rates = np.array([-0.003, 0.001, 0.0, 0.002]), np.array([0.0, 20.0, -10.0, 5.0])
    start = mapping.steps_for_angles(mapping.spool_angles(lengths, tensions))
    later = mapping.steps_for_angles(mapping.spool_angles(lengths + length_rates, tensions + tension_rates))
    msps = mapping.step_rates_for_angle_rates(mapping.spool_rates(length_rates, tension_rates))
    assert np.abs((later - start) - msps / 1000.0).max() <= 1.0


def test_reeled_in_cable_is_the_spool_angle_times_its_radius_with_direction_and_zero():
    mapping = MotorMapping(
        spool_radius=0.008,
        microsteps_per_rev=3200,
        directions=(1, -1, 1, 1),
        zero_offset_steps=(0, 100, 0, 0),
    )
    steps = np.array([3200, 100 - 3200, 0, -1600])
    np.testing.assert_allclose(
        mapping.reeled_in(steps), [2 * np.pi * 0.008, 2 * np.pi * 0.008, 0.0, -np.pi * 0.008]
    )
    # A spool reeling in at one revolution per second, whichever way its motor is wound.
    np.testing.assert_allclose(
        mapping.reeling_rates(np.array([3200, -3200, 0, 0])), [2 * np.pi * 0.008, 2 * np.pi * 0.008, 0, 0]
    )


def test_step_hysteresis_zero_is_plain_rounding_and_a_band_stops_the_chatter():
    from wrist_driver.mapping import StepHysteresis

    mapping = MotorMapping()
    per_step = 1.0 / mapping.steps_per_radian
    plain, banded = StepHysteresis(mapping, 0.0), StepHysteresis(mapping, 0.3)
    # A command sitting at 2.5 steps with noise of ±0.1 step on every motor.
    noise = np.array([0.1, -0.1] * 10)
    plain_targets, banded_targets = [], []
    for wobble in noise:
        angles = np.full(mapping.motor_count, (2.5 + wobble) * per_step)
        plain_targets.append(plain.targets(angles))
        banded_targets.append(banded.targets(angles))
        assert plain_targets[-1] == tuple(int(s) for s in mapping.steps_for_angles(angles))
    assert len(set(plain_targets)) == 2  # 3, 2, 3, 2, ...: a step back and forth at every command
    assert len(set(banded_targets)) == 1  # held at the first target
    # Beyond 0.5 + h the banded target follows, to the nearest step.
    moved = banded.targets(np.full(mapping.motor_count, 3.9 * per_step))
    assert moved == tuple(
        int(s) for s in mapping.steps_for_angles(np.full(mapping.motor_count, 3.9 * per_step))
    )
    banded.reset()  # a new stream starts with plain rounding
    assert banded.targets(np.full(mapping.motor_count, 3.4 * per_step)) == tuple(
        int(s) for s in mapping.steps_for_angles(np.full(mapping.motor_count, 3.4 * per_step))
    )


def test_step_hysteresis_outside_its_range_is_refused():
    from wrist_driver.mapping import StepHysteresis

    with pytest.raises(ValueError, match=r"step hysteresis must be in \[0, 1\)"):
        StepHysteresis(MotorMapping(), 1.0)


def test_fine_targets_are_the_commanded_angle_to_a_millistep_while_moving_and_banded_steps_at_rest():
    from wrist_driver.mapping import StepHysteresis

    mapping = MotorMapping(directions=[1, -1, 1, 1], zero_offset_steps=[0, 0, 100, 0])
    per_step = 1.0 / mapping.steps_per_radian
    targets = StepHysteresis(mapping, 0.3)
    angles = np.array([2.3456, 2.3456, -0.75, 0.0004]) * per_step
    # Moving (non-zero step velocity): 1/1000 step, with the winding direction and the zero.
    moving = targets.fine_targets(angles, [1, -1, 1, 0])
    assert moving[:3] == (2346, -2346, 100_000 - 750)
    assert moving[3] == 0  # the spool at rest: its whole-step target (0 steps), in millisteps
    np.testing.assert_array_equal(mapping.millisteps_for_angles(angles)[:3], moving[:3])
    # At rest the band holds the whole-step target: 2.3456 → 2 steps; 2.7 is within 0.5 + 0.3 of it.
    at_rest = targets.fine_targets(np.array([2.7, 2.7, -0.75, 0.0]) * per_step, [0, 0, 0, 0])
    assert at_rest == (2000, -2000, 100_000 - 1000, 0)
