"""The rig's /diagnostics report, without ROS: each level, the case that raises it, and the values' form."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from wrist_sim.lockstep import LockstepMonitor, MotorStateLockstep
from wrist_sim.report import WAIT_WARN, Level, LockstepStatus, RigStatus, rig_report

#: every key on /diagnostics, in its order there (tests/test_sim_*.py and tools read them by name)
KEYS = [
    "sim_time_s",
    "phase",
    "lockstep",
    "real_time_factor_target",
    "lockstep_timeout_s",
    "resend_period_s",
    "port",
    "firmware_handshaken",
    "motors_enabled",
    "watchdog_trips",
    "targets_received",
    "status_replies",
    "motor_steps",
    "motor_velocities_steps_s",
    "true_angles_deg",
    "feedback_races",
    "motor_state_lockstep",
    "motor_state_races",
    *(f"{role}_{what}" for role in ("tracker", "controller", "driver")
      for what in ("acknowledgements", "wait_total_s", "wait_longest_s", "timeouts")),
    "lockstep_timeouts",
]  # fmt: skip

RIG = RigStatus(
    sim_time=1.2345678,
    phase="running",
    lockstep=True,
    real_time_factor=1.0,
    port="/tmp/ttyWRIST",
    failure="",
    handshaken=True,
    motors_enabled=True,
    watchdog_trips=0,
    targets_received=42,
    status_replies=7,
    motor_steps=np.array([1, -2, 300, 0], dtype=np.int64),
    motor_velocities=np.array([0, 12, -3, 1], dtype=np.int64),
    true_angles=np.array([np.pi / 6, -0.2]),
)
ACCOUNT = LockstepMonitor().report()
LOCKSTEP = LockstepStatus(
    timeout=10.0,
    resend_period=0.5,
    waiting_for="",
    waited=None,
    timeouts=0,
    last_timeouts=[],
    account=ACCOUNT,
    feedback_races=0,
    motor_state_races=0,
    motor_state_problem="",
)


def report(rig: dict | None = None, **lockstep):
    return rig_report(dataclasses.replace(RIG, **(rig or {})), dataclasses.replace(LOCKSTEP, **lockstep))


def test_a_rig_running_in_lockstep_is_ok_and_says_so():
    result = report()
    assert (result.level, result.message) == (Level.OK, "running")
    assert [key for key, _ in result.values] == KEYS


def test_the_values_keep_their_form():
    changed = report(rig={"real_time_factor": 2.5}, timeout=0.125, feedback_races=3, motor_state_races=1)
    values = dict(changed.values)
    assert values["sim_time_s"] == "1.235"
    assert values["lockstep"] == "True" and values["firmware_handshaken"] == "True"
    assert values["real_time_factor_target"] == "2.5" and values["lockstep_timeout_s"] == "0.125"
    assert values["resend_period_s"] == "0.5"
    assert values["motor_steps"] == "[1, -2, 300, 0]"  # Python ints, not "np.int64(1)"
    assert values["motor_velocities_steps_s"] == "[0, 12, -3, 1]"
    assert values["true_angles_deg"] == "[30.0, -11.459]"
    assert values["feedback_races"] == "3" and values["motor_state_races"] == "1"
    assert values["motor_state_lockstep"] == "true"
    assert values["lockstep_timeouts"] == "0" and values["tracker_wait_total_s"] == "0.000"


def test_a_long_wait_while_running_is_a_warning_naming_what_the_rig_waits_for():
    result = report(waiting_for="tracker: its /aruco/markers for the frame stamped 1.000 s", waited=2.345)
    assert result.level == Level.WARN
    assert result.message == "waiting 2.3 s for tracker: its /aruco/markers for the frame stamped 1.000 s"


def test_a_short_wait_is_the_lockstep_working_not_news():
    assert report(waiting_for="tracker: a frame", waited=WAIT_WARN).message == "running"


@pytest.mark.parametrize("phase", ["starting", "paused"])
def test_a_wait_while_starting_or_paused_is_said_but_ok(phase):
    result = report(rig={"phase": phase}, waiting_for="driver: enable the motors", waited=4.0)
    assert (result.level, result.message) == (Level.OK, "waiting 4.0 s for driver: enable the motors")
    assert report(rig={"phase": phase}).message == phase


def test_motor_states_out_of_lockstep_are_a_warning_with_the_reason():
    problem = "the driver polls STATUS on the steady clock"
    result = report(motor_state_problem=problem)
    assert result.level == Level.WARN
    assert result.message == f"/wrist/motor_state not in lockstep: {problem}"
    assert dict(result.values)["motor_state_lockstep"] == problem
    # Not a warning when the rig is not in lockstep, nor before it runs.
    assert report(rig={"lockstep": False}, motor_state_problem=problem).level == Level.OK
    assert report(rig={"phase": "starting"}, motor_state_problem=problem).level == Level.OK


def test_a_long_wait_is_named_before_motor_states_out_of_lockstep():
    result = report(waiting_for="driver: a command", waited=3.0, motor_state_problem="not said")
    assert (result.level, result.message) == (Level.WARN, "waiting 3.0 s for driver: a command")


def test_races_are_an_error_counting_both_kinds():
    for feedback, motor in ((2, 0), (0, 5), (1, 1)):
        result = report(feedback_races=feedback, motor_state_races=motor, waiting_for="x: y", waited=9.0)
        assert result.level == Level.ERROR
        assert result.message == (
            f"{feedback} controller ticks did not use the newest joint state, "
            f"{motor} not the motor state of the /clock before them"
        )


def test_a_timeout_is_an_error_with_the_last_roles_message():
    result = report(
        timeouts=2,
        last_timeouts=["lockstep: wrist_controller (controller) did not answer within 2 s: c",
                       "lockstep: wrist_driver (driver) did not answer within 2 s: d"],
        feedback_races=4,
    )  # fmt: skip
    assert result.level == Level.ERROR
    assert result.message == "lockstep: wrist_driver (driver) did not answer within 2 s: d"


def test_a_stopped_rig_is_an_error_with_its_failure_before_anything_else():
    result = report(rig={"failure": "RuntimeError: boom"}, timeouts=1, last_timeouts=["t"], feedback_races=1)
    assert (result.level, result.message) == (Level.ERROR, "RuntimeError: boom")


def test_the_lockstep_status_is_read_from_the_monitor_and_the_motor_states():
    monitor = LockstepMonitor(timeout=2.0, resend_period=0.25)
    monitor.participants["tracker"].timeouts = 1
    monitor.participants["tracker"].last_timeout = "lockstep: aruco_tracker (tracker) did not answer"
    monitor.participants["driver"].acknowledgements = 17
    monitor.waiting_for, monitor.waiting_since = "controller: its tick", 100.0
    states = MotorStateLockstep(0.01)
    states.races = 3
    status = LockstepStatus.of(monitor, states, feedback_races=2, now=101.5)
    assert status.waited == pytest.approx(1.5) and status.waiting_for == "controller: its tick"
    assert (status.timeout, status.resend_period, status.timeouts) == (2.0, 0.25, 1)
    assert status.last_timeouts == ["lockstep: aruco_tracker (tracker) did not answer"]
    assert status.account["driver_acknowledgements"] == "17"
    assert (status.feedback_races, status.motor_state_races) == (2, 3)
    assert status.motor_state_problem.startswith("the driver has not said how it polls STATUS")
    states.driver_polls("node", 0.01)
    monitor.waiting_for, monitor.waiting_since = "", None
    status = LockstepStatus.of(monitor, states, feedback_races=0, now=200.0)
    assert status.waited is None and status.motor_state_problem == ""
