"""The command supervision without ROS: the rate limit, one source at a time, the command watchdog."""

import math

import numpy as np
import pytest

from wrist_driver.supervision import CommandWatchdog, RateLimiter, SourceArbiter

# -- rate limit -----------------------------------------------------------------------------------------


def test_the_first_command_of_a_stream_is_not_limited():
    limiter = RateLimiter(max_speed=6.0)
    first = limiter.limit([3.0, -3.0, 0.0, 0.0], 10.0)
    assert first.limited == () and first.speed == 0.0
    assert first.angles.tolist() == [3.0, -3.0, 0.0, 0.0]


def test_a_command_within_the_speed_passes_unchanged_and_reports_its_speed():
    limiter = RateLimiter(max_speed=6.0)
    limiter.limit([0.0] * 4, 1.0)
    result = limiter.limit([0.05, -0.06, 0.0, 0.0], 1.01)  # 5 and 6 rad/s over 10 ms: exactly at the limit
    assert result.limited == ()
    assert result.speed == pytest.approx(6.0)
    assert result.angles.tolist() == [0.05, -0.06, 0.0, 0.0]


def test_a_jump_is_moved_only_as_far_as_the_speed_allows_and_the_stream_goes_on_from_there():
    limiter = RateLimiter(max_speed=6.0)
    limiter.limit([0.0] * 4, 1.0)
    jump = limiter.limit([3.0, 0.0, -0.01, -3.0], 1.01)  # 300 rad/s on motors 1 and 4
    assert jump.limited == (0, 3)
    assert jump.speed == pytest.approx(300.0)
    assert np.allclose(jump.angles, [0.06, 0.0, -0.01, -0.06])
    # the same target 10 ms later: another 60 mrad toward it
    again = limiter.limit([3.0, 0.0, -0.01, -3.0], 1.02)
    assert np.allclose(again.angles, [0.12, 0.0, -0.01, -0.12])


def test_no_time_between_two_commands_allows_no_motion():
    limiter = RateLimiter(max_speed=6.0)
    limiter.limit([0.0] * 4, 1.0)
    same_stamp = limiter.limit([0.1, 0.0, 0.0, 0.0], 1.0)
    assert same_stamp.limited == (0,) and same_stamp.speed == math.inf
    assert same_stamp.angles.tolist() == [0.0] * 4
    back = limiter.limit([0.1, 0.0, 0.0, 0.0], 0.5)  # time went back (a restarted sim): from here on
    assert back.angles.tolist() == [0.0] * 4
    assert np.allclose(limiter.limit([0.1, 0.0, 0.0, 0.0], 0.51).angles, [0.06, 0.0, 0.0, 0.0])


def test_a_reset_starts_a_new_stream():
    limiter = RateLimiter(max_speed=6.0)
    limiter.limit([0.0] * 4, 1.0)
    limiter.reset()
    assert limiter.limit([2.0] * 4, 1.01).limited == ()


def test_a_speed_limit_must_be_positive():
    with pytest.raises(ValueError, match="max_speed must be > 0 rad/s"):
        RateLimiter(0.0)


# -- one source at a time -------------------------------------------------------------------------------


def test_the_first_source_commands_and_a_second_is_refused_while_it_speaks():
    arbiter = SourceArbiter(release_after=0.1)
    assert arbiter.admit("controller", 1.0)
    assert not arbiter.admit("intruder", 1.05)
    assert arbiter.admit("controller", 1.09)
    assert not arbiter.admit("intruder", 1.15)  # 60 ms after the controller's last: still its turn
    assert arbiter.active == "controller" and arbiter.seen == {"controller", "intruder"}


def test_a_silent_source_is_released_after_the_timeout_and_another_may_take_over():
    arbiter = SourceArbiter(release_after=0.1)
    assert arbiter.admit("controller", 1.0)
    assert arbiter.admit("operator", 1.2)
    assert arbiter.active == "operator"
    assert not arbiter.admit("controller", 1.25)


def test_a_released_source_or_a_clock_gone_back_lets_the_next_command():
    arbiter = SourceArbiter(release_after=0.1)
    assert arbiter.admit("controller", 5.0)
    arbiter.release()
    assert arbiter.admit("operator", 5.01)
    assert arbiter.admit("controller", 1.0)  # the sim restarted: the silence is unknown


# -- the command watchdog -------------------------------------------------------------------------------


def test_the_watchdog_waits_for_the_first_command():
    watchdog = CommandWatchdog(timeout=0.1)
    assert not watchdog.check(100.0)
    assert watchdog.silence(100.0) is None


def test_silence_beyond_the_timeout_trips_once_and_a_command_ends_the_hold():
    watchdog = CommandWatchdog(timeout=0.1)
    watchdog.fed(1.0)
    assert not watchdog.check(1.09)  # within the timeout
    assert watchdog.check(1.11)
    assert watchdog.holding and watchdog.holds == 1
    assert not watchdog.check(2.0)  # once per silence
    assert watchdog.silence(2.0) == pytest.approx(1.0)
    assert watchdog.fed(2.5) == pytest.approx(1.5)
    assert not watchdog.holding and watchdog.fed(2.51) is None
    assert watchdog.check(2.7) and watchdog.holds == 2


def test_a_clock_that_went_back_restarts_the_silence_and_a_disarmed_watchdog_waits():
    watchdog = CommandWatchdog(timeout=0.1)
    watchdog.fed(50.0)
    assert not watchdog.check(1.0)  # the sim restarted at t = 1
    assert not watchdog.check(1.05)
    assert watchdog.check(1.2)
    watchdog.disarm()
    assert not watchdog.holding and not watchdog.check(10.0)
