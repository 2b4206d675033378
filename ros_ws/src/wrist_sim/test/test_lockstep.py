"""The lockstep's schedule and its waiting, without ROS."""

from __future__ import annotations

import threading

import pytest

from wrist_sim.lockstep import LockstepMonitor, LoopTiming, MotorStateLockstep, Schedule, driver_said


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


MS = 1_000_000  # ns


def motor_states(clock_period=0.01) -> MotorStateLockstep:
    states = MotorStateLockstep(clock_period)
    assert states.driver_polls("node", clock_period) == ""
    return states


def test_the_rig_waits_for_motor_states_only_when_the_driver_polls_on_its_node_clock_at_every_clock():
    states = MotorStateLockstep(0.01)
    assert not states.due(10 * MS, True, True)  # the driver has not said yet
    assert "has not said" in states.problem
    assert "status_clock node" in states.driver_polls("wall", 0.02)
    assert not states.due(10 * MS, True, True)
    assert "status_period = clock_period (0.01 s)" in states.driver_polls("node", 0.02)
    assert not states.due(10 * MS, True, True)
    assert states.driver_polls("node", 0.01) == "" and states.in_lockstep
    assert states.due(10 * MS, True, True)
    assert not states.due(0, True, True)  # no poll at 0: the driver's timer first fires one period on
    assert not states.due(10 * MS, False, True)  # enabled only after /clock went out: may have missed it
    assert not states.due(10 * MS, True, False)  # disabled (deactivated, link lost)


def test_a_motor_state_wait_ends_when_it_arrives_and_the_controller_must_use_it_at_the_next_tick():
    states, monitor = motor_states(), LockstepMonitor(timeout=5.0)
    threading.Timer(0.05, lambda: (states.received(20 * MS), monitor.notify())).start()
    assert states.at_clock(monitor, 20 * MS, True, lambda: True) is True
    assert states.confirmed_ns == 20 * MS
    assert monitor.participants["driver"].acknowledgements == 1
    confirmed = states.confirmed_ns  # as /clock 30 ms goes out
    assert states.check_tick(30 * MS, 20 * MS, confirmed) is None
    assert states.check_tick(30 * MS, 0, confirmed) is None  # the estimator off: nothing to check
    older = states.check_tick(30 * MS, 10 * MS, confirmed)
    assert "fused the motor state stamped 0.010 s, not the one stamped 0.020 s" in older
    assert "reached it after /clock did" in older
    newer = states.check_tick(30 * MS, 30 * MS, confirmed)
    assert "a newer one" in newer and states.races == 2
    # Without a motor state the rig waited for and got at the /clock before the tick, nothing is checked.
    assert states.check_tick(30 * MS, 10 * MS, None) is None
    assert states.check_tick(40 * MS, 10 * MS, confirmed) is None  # confirmed at 20 ms, not at 30 ms
    assert states.races == 2


def test_a_motor_state_wait_ends_without_it_when_the_device_is_disabled_meanwhile():
    states, monitor = motor_states(), LockstepMonitor(timeout=5.0)
    enabled = threading.Event()
    enabled.set()
    threading.Timer(0.05, lambda: (enabled.clear(), monitor.notify())).start()
    assert states.at_clock(monitor, 10 * MS, True, enabled.is_set) is False
    assert monitor.timeouts == 0 and states.confirmed_ns is None
    assert states.at_clock(monitor, 20 * MS, True, enabled.is_set) is None  # disabled: no wait at all


def test_a_driver_that_does_not_answer_is_named_once_and_waited_for_again_once_it_publishes():
    errors, resent = [], []
    states = motor_states()
    monitor = LockstepMonitor(timeout=0.2, resend_period=0.05, log_error=errors.append)
    got = states.at_clock(monitor, 10 * MS, True, lambda: True, resend=lambda: resent.append(1),
                          who=lambda: "wrist_driver")  # fmt: skip
    assert got is False and monitor.participants["driver"].timeouts == 1 and resent
    assert (
        "wrist_driver (driver) did not answer within 0.2 s: its /wrist/motor_state stamped 0.010 s"
        in errors[0]
    )
    # Silent: the next steps go on without waiting (a timeout per step would stall the rig for minutes) ...
    assert states.at_clock(monitor, 20 * MS, True, lambda: True) is None
    assert states.at_clock(monitor, 30 * MS, True, lambda: True) is None
    # ... until one arrives (here the late one of 10 ms: the driver is alive): every /clock is waited for again.
    states.received(10 * MS)
    states.received(40 * MS)
    assert states.at_clock(monitor, 40 * MS, True, lambda: True) is True
    assert not states.has(10 * MS)  # the older stamps are let go
    assert monitor.participants["driver"].timeouts == 1 and len(errors) == 1


def test_what_the_driver_says_on_its_diagnostics_is_read_and_a_bad_period_is_not_a_period():
    said = {"command_publishers": "1", "status_clock": "node", "status_period_s": "0.01"}
    assert driver_said(said) == (1, "node", 0.01)
    assert driver_said({}) == (0, "", None)  # an older driver: says nothing of either
    assert driver_said({"command_publishers": "", "status_clock": "steady", "status_period_s": "n/a"}) == (
        0,
        "steady",
        None,
    )
    with pytest.raises(ValueError):
        driver_said({"command_publishers": "two"})
