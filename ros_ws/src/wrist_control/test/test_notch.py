import math

import numpy as np
import pytest

from wrist_control.loop import ControlLoop, feedback_notch
from wrist_control.notch import NotchFilter
from wrist_control.settings import RULES, SPECS, default_params_path
from wrist_model import WristModel
from wrist_parameters.specs import check_values, load_defaults


def steady_amplitude(notch: NotchFilter, frequency: float, seconds: float = 20.0) -> float:
    """Amplitude of the filter's output for a unit sine at ``frequency``, once the transient is gone."""
    t = np.arange(0.0, seconds, notch.sample_time)
    out = np.array([notch(np.array([math.sin(2.0 * math.pi * frequency * x)]))[0] for x in t])
    return float(np.abs(out[len(out) // 2 :]).max())


def test_the_notch_passes_dc_and_stops_its_frequency():
    notch = NotchFilter(6.0, 1.0, 0.01)
    assert notch.gain(0.0) == pytest.approx(1.0, abs=1e-12)
    assert notch.gain(6.0) == pytest.approx(0.0, abs=1e-12)  # prewarped: the zero is at f0 exactly
    # H(s): |H(jω)| = |ω0² − ω²| / |ω0² − ω² + 2jζω0ω|; at f0/2 with ζ = 1: 0.75 / |0.75 + j| = 0.6
    assert notch.gain(3.0) == pytest.approx(0.6, abs=0.01)
    assert steady_amplitude(notch, 6.0) < 1e-3
    assert steady_amplitude(NotchFilter(6.0, 1.0, 0.01), 0.2) == pytest.approx(notch.gain(0.2), abs=1e-3)
    assert notch.gain(0.2) > 0.997  # the motions' own frequencies pass


def test_the_damping_sets_the_width():
    narrow, wide = NotchFilter(6.0, 0.2, 0.01), NotchFilter(6.0, 1.0, 0.01)
    assert narrow.gain(4.0) > wide.gain(4.0)
    # the -3 dB band is 2 ζ f0 wide (in the continuous filter; the discrete one is close at 100 Hz)
    low, high = 6.0 * (math.sqrt(1 + 0.2**2) - 0.2), 6.0 * (math.sqrt(1 + 0.2**2) + 0.2)
    assert high - low == pytest.approx(2 * 0.2 * 6.0)
    for edge in (low, high):
        assert narrow.gain(edge) == pytest.approx(1 / math.sqrt(2), abs=0.02)


def test_a_constant_passes_unchanged_from_the_first_sample_and_after_a_reset():
    notch = NotchFilter(6.0, 1.0, 0.01)
    x = np.array([0.3, -0.2])
    for _ in range(50):
        np.testing.assert_allclose(notch(x), x, rtol=0, atol=1e-15)
    notch.reset()
    np.testing.assert_allclose(notch(np.array([1.0, 2.0])), [1.0, 2.0])


def test_each_element_is_filtered_on_its_own():
    pair, single = NotchFilter(6.0, 0.5, 0.01), NotchFilter(6.0, 0.5, 0.01)
    rng = np.random.default_rng(3)
    for x in rng.normal(size=(100, 2)):
        both = pair(x)
        assert both[0] == pytest.approx(single(x[:1])[0], abs=1e-15)


@pytest.mark.parametrize(
    ("frequency", "damping", "sample_time", "message"),
    [
        (50.0, 1.0, 0.01, "below half the loop rate"),
        (0.0, 1.0, 0.01, "frequency must be in"),
        (6.0, 0.0, 0.01, "damping must be > 0"),
        (6.0, 1.0, 0.0, "sample time must be > 0"),
    ],
)
def test_bad_settings_are_refused_with_the_reason(frequency, damping, sample_time, message):
    with pytest.raises(ValueError, match=message):
        NotchFilter(frequency, damping, sample_time)


def test_the_parameters_build_the_notch_at_the_loop_rate_and_zero_turns_it_off():
    defaults = load_defaults(default_params_path(), "wrist_controller", SPECS)
    notch = feedback_notch(defaults)
    assert notch is not None
    assert (notch.frequency, notch.damping) == (
        defaults["feedback_notch_frequency"],
        defaults["feedback_notch_damping"],
    )
    assert notch.sample_time == pytest.approx(1.0 / defaults["rate"])
    assert feedback_notch({**defaults, "feedback_notch_frequency": 0.0}) is None
    reason = check_values(SPECS, {**defaults, "feedback_notch_frequency": 50.0}, RULES)
    assert reason is not None and "below half the loop rate (50.0 Hz)" in reason
    assert check_values(SPECS, {**defaults, "feedback_notch_frequency": 0.0}, RULES) is None


@pytest.fixture(scope="module")
def wrist():
    return WristModel.from_yaml(None)


def test_the_computed_torque_law_feeds_back_the_filtered_error(wrist):
    defaults = load_defaults(default_params_path(), "wrist_controller", SPECS)
    off = {**defaults, "feedback_notch_frequency": 0.0, "adaptation": False, "estimator": False}
    on = {**off, "feedback_notch_frequency": 6.0}
    laws = [ControlLoop(wrist, "computed_torque", p).controller for p in (off, on)]
    assert laws[0].notch is None and laws[1].notch is not None
    desired = (np.array([0.3, 0.0]), np.zeros(2), np.zeros(2))
    dt = 1.0 / defaults["rate"]
    # The measured angle rings at the notch's frequency around the desired one: the unfiltered law's
    # lengths follow the ringing, the filtered one's hardly move once its transient has gone.
    lengths = [[], []]
    for k in range(300):
        ringing = 1e-3 * math.sin(2.0 * math.pi * 6.0 * k * dt)
        measured = (desired[0] + np.array([ringing, 0.0]), np.zeros(2))
        for law, out in zip(laws, lengths, strict=True):
            out.append(law.step(desired, measured, dt, integrate=False).lengths)
    unfiltered, filtered = (np.ptp(np.array(out[150:]), axis=0).max() for out in lengths)
    assert unfiltered > 0.0
    assert filtered < 0.01 * unfiltered
    laws[1].reset()
    assert laws[1].notch._inputs is None
