"""The lockstep's schedule and its waiting, without ROS."""

from __future__ import annotations

import threading

import pytest

from wrist_sim.lockstep import LockstepMonitor, LoopTiming, Schedule


def test_latencies_must_be_whole_steps_and_the_clock_must_reach_every_tick():
    with pytest.raises(ValueError, match="camera_latency must be a whole number"):
        LoopTiming(step=0.005, camera_latency=0.012)
    with pytest.raises(ValueError, match="command_latency"):
        LoopTiming(command_latency=-0.005)
    with pytest.raises(ValueError, match="control_period"):
        LoopTiming(control_period=0.0)
    with pytest.raises(ValueError, match="must divide control_period"):
        LoopTiming(control_period=0.01, clock_period=0.015)


def test_frames_are_exposed_at_the_camera_rate_and_released_after_the_configured_latency():
    timing = LoopTiming(step=0.005, camera_rate=30.0, camera_latency=0.035, tracking_latency=0.015)
    schedule = Schedule(timing)
    exposures = [k for k in range(201) if schedule.exposure_due(k)]  # one second of steps
    assert len(exposures) == 30  # every 1/30 s, each at the first step at or after it; none at 0 (stamp 0)
    assert exposures[:3] == [7, 14, 20]  # 35, 70, 100 ms: at or after 33.3, 66.7, 100 ms
    assert all(k * 0.005 >= n / 30.0 - 1e-9 for n, k in enumerate(exposures, 1))
    assert schedule.release_step(7) == 7 + 10  # 50 ms of camera and tracking latency = 10 steps


def test_ticks_fall_on_multiples_of_the_control_period_and_always_have_a_clock():
    schedule = Schedule(LoopTiming(step=0.005, control_period=0.01, clock_period=0.01))
    ticks = [k for k in range(11) if schedule.tick_due(k)]
    assert ticks == [2, 4, 6, 8, 10]  # not at 0: the controller's timer first fires one period after start
    assert all(schedule.clock_due(k) for k in ticks)
    assert schedule.time_ns(3) == 15_000_000


def test_a_wait_ends_on_notify_and_counts_the_acknowledgement():
    monitor = LockstepMonitor(timeout=5.0)
    done = threading.Event()
    threading.Timer(0.05, lambda: (done.set(), monitor.notify())).start()
    assert monitor.wait("tracker", "a frame", done.is_set)
    assert monitor.participants["tracker"].acknowledgements == 1
    assert monitor.participants["tracker"].timeouts == 0
    assert monitor.waiting_for == ""


def test_a_silent_node_is_named_in_an_error_after_the_timeout_and_what_may_be_lost_is_resent():
    errors, resent = [], []
    monitor = LockstepMonitor(timeout=0.3, resend_period=0.05, log_error=errors.append)
    assert not monitor.wait("controller", "its tick at 1.000 s", lambda: False,
                            resend=lambda: resent.append(1), who=lambda: "wrist_controller")  # fmt: skip
    assert monitor.participants["controller"].timeouts == 1 and monitor.timeouts == 1
    assert len(errors) == 1
    assert "wrist_controller (controller) did not answer within 0.3 s: its tick at 1.000 s" in errors[0]
    assert len(resent) >= 3
    assert monitor.report()["controller_timeouts"] == "1"


def test_stop_ends_a_wait_at_once():
    monitor = LockstepMonitor(timeout=60.0)
    threading.Timer(0.05, monitor.stop).start()
    assert not monitor.wait("driver", "a command", lambda: False)
    assert monitor.participants["driver"].timeouts == 0
