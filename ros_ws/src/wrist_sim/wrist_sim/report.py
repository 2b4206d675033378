"""What the simulated rig reports on /diagnostics, computed without ROS from the rig's and the lockstep's state.

One status, ``NAME``. Levels, the first that applies:

- ERROR: the rig's thread stopped (its failure is the message); a node in the loop did not answer within
  the lockstep's timeout (the last of those, in the order tracker, controller, driver, is the message);
  controller ticks that did not use the newest joint state or the motor state of the /clock before them
  (races: the run is not reproducible; both counts in the message).
- WARN: while running, the rig has waited more than WAIT_WARN s for an acknowledgement ("waiting X s for
  <role>: <what>"); in lockstep and running, the driver's /wrist/motor_state is not in lockstep (why not).
- OK otherwise: the message is the wait (while starting or paused) or the phase.

The values are the rig's (sim time, phase, pacing, the emulated firmware's counters and motors, the plant's
true angles), the races, then the lockstep monitor's per-role account (:meth:`LockstepMonitor.report`).
"""

from __future__ import annotations

import enum
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from wrist_sim.lockstep import LockstepMonitor, MotorStateLockstep

NAME = "wrist_sim: rig"
HARDWARE_ID = "wrist_sim"
WAIT_WARN = 1.0  # s (wall) of one wait before it is named (a wait of a few steps is the lockstep working)


class Level(enum.IntEnum):
    """diagnostic_msgs/DiagnosticStatus's levels (the same numbers)."""

    OK = 0
    WARN = 1
    ERROR = 2


@dataclass(frozen=True)
class Report:
    level: Level
    message: str
    values: list[tuple[str, str]]  # key/values in their order on /diagnostics


@dataclass(frozen=True)
class RigStatus:
    """The rig's side, as plain values read once by the node."""

    sim_time: float  # s
    phase: str  # "starting", "running", "paused"
    lockstep: bool  # the lockstep parameter
    real_time_factor: float  # the pacing's target
    port: str  # the emulated serial port
    failure: str  # why the rig's thread stopped ("" while it runs)
    handshaken: bool  # the emulated firmware's
    motors_enabled: bool
    watchdog_trips: int
    targets_received: int
    status_replies: int
    motor_steps: Sequence[int] | np.ndarray  # the firmware's shaft positions (steps)
    motor_velocities: Sequence[int] | np.ndarray  # steps/s
    true_angles: Sequence[float] | np.ndarray  # rad, the plant's joint angles


@dataclass(frozen=True)
class LockstepStatus:
    """The lockstep's side: the monitor's deadlines, its current wait and account, and the races."""

    timeout: float  # s (wall) before a silent node is named
    resend_period: float  # s (wall)
    waiting_for: str  # "<role>: <what>" the rig waits for now ("" when it runs)
    waited: float | None  # s (wall) of that wait so far (None: not waiting)
    timeouts: int  # over every role
    last_timeouts: Sequence[str]  # each role's last timeout message (those that had one), in role order
    account: Mapping[str, str]  # LockstepMonitor.report(): per role, in its order
    feedback_races: int  # ticks that did not use the newest joint state released before them
    motor_state_races: int  # ticks that did not fuse the motor state of the /clock before them
    motor_state_problem: str  # why /wrist/motor_state is not in lockstep ("": it is)

    @classmethod
    def of(
        cls, monitor: LockstepMonitor, motor_states: MotorStateLockstep, feedback_races: int, now: float
    ) -> LockstepStatus:
        """Read from the rig's monitor and motor-state lockstep; ``now``: time.monotonic() (the waits' clock)."""
        # waiting_since is read once: the rig's thread sets it back to None when the wait ends.
        since = monitor.waiting_since
        return cls(
            timeout=monitor.timeout,
            resend_period=monitor.resend_period,
            waiting_for=monitor.waiting_for,
            waited=None if since is None else now - since,
            timeouts=monitor.timeouts,
            last_timeouts=[p.last_timeout for p in monitor.participants.values() if p.last_timeout],
            account=monitor.report(),
            feedback_races=feedback_races,
            motor_state_races=motor_states.races,
            motor_state_problem=motor_states.problem,
        )


def _status(rig: RigStatus, lockstep: LockstepStatus) -> tuple[Level, str]:
    waiting = ""
    if lockstep.waited is not None and lockstep.waited > WAIT_WARN:
        waiting = f"waiting {lockstep.waited:.1f} s for {lockstep.waiting_for}"
    if rig.failure:
        return Level.ERROR, rig.failure
    if lockstep.timeouts:
        return Level.ERROR, lockstep.last_timeouts[-1]
    if lockstep.feedback_races or lockstep.motor_state_races:
        return Level.ERROR, (
            f"{lockstep.feedback_races} controller ticks did not use the newest joint state, "
            f"{lockstep.motor_state_races} not the motor state of the /clock before them"
        )
    # Waits while starting or paused are expected (the loop is not up, or held on purpose): only said.
    if waiting and rig.phase == "running":
        return Level.WARN, waiting
    if rig.lockstep and rig.phase == "running" and lockstep.motor_state_problem:
        return Level.WARN, f"/wrist/motor_state not in lockstep: {lockstep.motor_state_problem}"
    return Level.OK, waiting or rig.phase


def rig_report(rig: RigStatus, lockstep: LockstepStatus) -> Report:
    """Level, one-line message and key/values (strings, in their order on /diagnostics) of the rig."""
    level, message = _status(rig, lockstep)
    values = {
        "sim_time_s": f"{rig.sim_time:.3f}",
        "phase": rig.phase,
        "lockstep": str(rig.lockstep),
        "real_time_factor_target": f"{rig.real_time_factor:g}",
        "lockstep_timeout_s": f"{lockstep.timeout:g}",
        "resend_period_s": f"{lockstep.resend_period:g}",
        "port": rig.port,
        "firmware_handshaken": str(rig.handshaken),
        "motors_enabled": str(rig.motors_enabled),
        "watchdog_trips": str(rig.watchdog_trips),
        "targets_received": str(rig.targets_received),
        "status_replies": str(rig.status_replies),
        # Lists of Python numbers (not numpy scalars) so they print as "[1, 2]", as they always have.
        "motor_steps": str(np.asarray(rig.motor_steps).tolist()),
        "motor_velocities_steps_s": str(np.asarray(rig.motor_velocities).tolist()),
        "true_angles_deg": str(np.round(np.rad2deg(rig.true_angles), 3).tolist()),
        "feedback_races": str(lockstep.feedback_races),
        "motor_state_lockstep": lockstep.motor_state_problem or "true",
        "motor_state_races": str(lockstep.motor_state_races),
        **lockstep.account,
    }
    return Report(level, message, list(values.items()))
