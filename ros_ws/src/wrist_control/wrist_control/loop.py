"""The controller's loop logic (ROS-free): reference, feedback freshness, hold, and one control step.

The node feeds it measured joint states and references as they arrive and calls :meth:`ControlLoop.step` at
the control rate; the loop answers what to command and why, in a :class:`StepResult`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .controllers import ComputedTorqueController, ControlOutput, KinematicPIDController
from .estimator import EstimatorSettings, JointEstimate, JointStateEstimator, proprioception_for
from .governor import ReferenceGovernor
from .notch import NotchFilter
from .reference import SampledReference
from .trajectories import LIMIT

MODES = ("computed_torque", "pid")
# s: a motor state stamped within this of a tick is that tick's own (stamps are whole ns of the same clock).
STAMP_TOLERANCE = 1e-6


@dataclass(frozen=True)
class StepResult:
    mode: str  # the law in force, or "hold" / "disabled"
    desired: tuple[np.ndarray, np.ndarray, np.ndarray] | None
    measured: tuple[np.ndarray, np.ndarray] | None
    output: ControlOutput | None  # None: nothing to command
    reason: str  # why the loop is not controlling normally ("" when it is)
    estimate: JointEstimate | None = None  # the state estimator's, when it gave `measured`


def estimator_settings(parameters: dict) -> EstimatorSettings:
    """The estimator's noise model from the controller's parameters (settings.py: estimator_*)."""
    return EstimatorSettings(
        camera_std=parameters["estimator_camera_std"],
        motor_std=parameters["estimator_motor_std"],
        acceleration_density=parameters["estimator_acceleration_density"],
        bias_density=parameters["estimator_bias_density"],
        gate=parameters["estimator_gate"],
    )


def feedback_notch(parameters: dict) -> NotchFilter | None:
    """The computed-torque feedback's notch (notch.py) at the loop's rate; None if its frequency is 0."""
    frequency = parameters.get("feedback_notch_frequency", 0.0)
    if not frequency:
        return None
    return NotchFilter(frequency, parameters["feedback_notch_damping"], 1.0 / parameters["rate"])


def build_controller(model, mode: str, parameters: dict):
    actuated = list(model.motor_tendons)
    if mode == "computed_torque":
        return ComputedTorqueController(
            model,
            actuated,
            kp=parameters["kp"],
            kd=parameters["kd"],
            ki=parameters["ki"],
            min_tension=parameters["min_tension"],
            max_tension=parameters["max_tension"],
            integral_limit=parameters["integral_limit"],
            adaptation_memory=parameters["adaptation_memory"] if parameters["adaptation"] else None,
            notch=feedback_notch(parameters),
            adaptation_smoothing=parameters.get("adaptation_smoothing", 0.0),
        )
    if mode == "pid":
        return KinematicPIDController(
            model,
            actuated,
            kp=parameters["pid_kp"],
            ki=parameters["pid_ki"],
            kd=parameters["pid_kd"],
            tension=parameters["min_tension"],
            max_tension=parameters["max_tension"],
            integral_limit=parameters["pid_integral_limit"],
        )
    raise ValueError(f"mode must be one of {list(MODES)}, got {mode!r}")


class ControlLoop:
    def __init__(self, model, mode: str, parameters: dict) -> None:
        self.model = model
        self.parameters = dict(parameters)
        self.mode = mode
        self.controller = build_controller(model, mode, parameters)
        self.governor = ReferenceGovernor(parameters["max_rate"], parameters["max_acceleration"])
        self.reference: SampledReference | None = None
        self.held_position: np.ndarray | None = None  # set by hold(True): desired frozen there
        self.initial_position: np.ndarray | None = None  # first measurement: held until a reference arrives
        self.feedback: tuple[float, np.ndarray, np.ndarray] | None = None
        self.last_output: ControlOutput | None = None
        self.last_time: float | None = None
        self.actuation_time: float | None = None  # last motor state (the driver's), None: never seen
        self.actuation_lost = False
        # The camera fused with the spools' positions (estimator.py); None: the camera's joint state as it is.
        self.estimator: JointStateEstimator | None = None
        self.proprioception = None
        if parameters.get("estimator", False):
            self.estimator = JointStateEstimator(estimator_settings(parameters))
            self.proprioception = proprioception_for(model)
        self._last_command: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # (a_d, lengths, T)
        self._motor_states: list[tuple[float, np.ndarray]] = []  # received, not yet fused: (stamp, Δs)
        self.fused_motor_time: float | None = None  # stamp of the newest motor state fused

    def set_mode(self, mode: str) -> None:
        self.configure(mode, self.parameters)

    def configure(self, mode: str, parameters: dict) -> None:
        """Another law or new parameters: everything is built first, then swapped in; a ValueError (a
        combination that cannot work) leaves the loop exactly as it was."""
        if not parameters["min_tension"] < parameters["max_tension"]:
            raise ValueError(
                f"min_tension ({parameters['min_tension']} N) must be below max_tension "
                f"({parameters['max_tension']} N)"
            )
        controller = build_controller(self.model, mode, parameters)
        ReferenceGovernor(parameters["max_rate"], parameters["max_acceleration"])  # checks the bounds
        settings = estimator_settings(parameters) if parameters.get("estimator", False) else None
        learned = getattr(self.controller, "adaptation", None)
        adaptation = getattr(controller, "adaptation", None)
        if learned is not None and adaptation is not None:  # new gains or bounds: keep what was learned
            adaptation.take_over(learned)
        if mode == self.mode:
            controller.integral = np.clip(self.controller.integral, -controller.integral_limit,
                                          controller.integral_limit)  # fmt: skip
        self.controller, self.mode, self.parameters = controller, mode, dict(parameters)
        self.governor.max_rate = float(parameters["max_rate"])
        self.governor.max_acceleration = float(parameters["max_acceleration"])
        if settings is None:
            self.estimator = None
        elif self.estimator is None:  # switched on: it starts at the next camera angle
            self.estimator = JointStateEstimator(settings)
            if self.proprioception is None:
                self.proprioception = proprioception_for(self.model)
        else:  # a new noise model: what it has fused so far stays
            self.estimator.settings = settings

    def restart(self) -> None:
        """Forget the reference, the hold, the feedback and the law's integrals (a jump of the clock: a reference
        stamped in the old time would replay itself, a feedback stamp would look years old or from the future).
        What the adaptation learnt about the rig is kept: the rig has not changed."""
        self.reference = None
        self.held_position = None
        self.initial_position = None
        self.feedback = None
        self.last_output = None
        self.last_time = None
        self.governor.reset()
        self.controller.integral[:] = 0.0
        if self.estimator is not None:
            self.estimator.reset()
            self.proprioception.reset()
        self._last_command = None
        self._motor_states = []
        self.fused_motor_time = None

    def set_reference(self, reference, t: float | None = None) -> None:
        """Follow ``reference`` (anything with ``sample(t)``). Given ``t``, the time it arrived, a
        SampledReference is followed as joint_trajectory_controller does: from the current desired state to its
        first point over that point's time_from_start (reference.py), not by jumping there."""
        if t is not None and isinstance(reference, SampledReference):
            state = self.current_state(t, resting=reference.start_time > t)
            if state is not None:
                reference = reference.starting_from(*state, t)
        self.reference = reference

    def current_state(self, t: float, resting: bool = False) -> tuple[np.ndarray, np.ndarray] | None:
        """Where the desired motion is at t (angles, rates): the governor's, carried at its rate from its last
        step to t; else the measured pose at rest (the loop starts there); None before any feedback. ``resting``:
        where it can come to rest instead (decelerating at the governor's bound, as ``hold`` does), at rest."""
        if self.governor.state is not None:
            if resting:
                return np.clip(self.governor.stopping_point(), -LIMIT, LIMIT), np.zeros(2)
            angles, rates = self.governor.state
            elapsed = 0.0 if self.governor.last_time is None else max(0.0, t - self.governor.last_time)
            return angles + rates * elapsed, rates.copy()
        if self.feedback is not None:
            return self.feedback[1].copy(), np.zeros(2)
        return None

    def hold(self, enable: bool, t: float) -> str:
        """Freeze the desired angles where they are now (``enable``), or follow the reference again."""
        if enable:
            # Hold where the desired motion can stop (decelerating at the governor's bound), bumpless.
            state = self.governor.state
            self.held_position = self.governor.stopping_point() if state is not None else None
            return "holding the current desired angles" if state is not None else "nothing to hold yet"
        self.held_position = None
        return "following the reference"

    def update_feedback(self, t: float, angles: np.ndarray, rates: np.ndarray) -> bool:
        """The camera's joint state of the image exposed at t. False if the estimator refused it (its gate:
        counted in ``estimator.counters``; the loop keeps the previous one)."""
        if self.estimator is not None and not self.estimator.add_camera(t, angles):
            return False
        self.feedback = (t, np.asarray(angles, dtype=float), np.asarray(rates, dtype=float))
        return True

    def _desired(self, t: float):
        """The governed desired motion at t: the reference (or hold) made feasible (governor.py)."""
        target = self._target(t)
        if target is None:
            return None
        if self.governor.state is None and self.feedback is not None:
            # Start from where the wrist is (joint_trajectory_controller starts from the current state).
            self.governor.reset(self.feedback[1], None, t)
        return self.governor.step(t, target)

    def _target(self, t: float):
        if self.held_position is not None:
            return self.held_position.copy(), np.zeros(2), np.zeros(2)
        if self.reference is not None:
            return self.reference.sample(t)
        if self.feedback is not None:
            # No reference yet: hold the first measured pose rather than pull toward neutral.
            if self.initial_position is None:
                self.initial_position = self.feedback[1].copy()
            return self.initial_position.copy(), np.zeros(2), np.zeros(2)
        return None

    def step(self, t: float) -> StepResult:
        dt = 0.0 if self.last_time is None else max(0.0, t - self.last_time)
        self.last_time = t
        if self.feedback is None:
            return StepResult("disabled", None, None, None, "no joint state received yet")
        age = t - self.feedback[0]
        estimate = None
        if self.estimator is not None:
            self._fuse_motor_states(t)
            estimate = self.estimator.estimate(t)
        fused = estimate is not None and estimate.source == "fused"
        # Where the wrist is now, as well as the loop knows: the estimate, or the camera's latest angle.
        pose = estimate.angles if fused else self.feedback[1]
        desired = self._desired(t)
        outage = self._actuation_outage(t)
        if outage:
            # Nothing moves the wrist: the desired motion stays where it is (and starts from there on return).
            self.actuation_lost = True
            self.governor.reset(pose, None, t)
            desired = (pose.copy(), np.zeros(2), np.zeros(2))
        elif self.actuation_lost:
            # The way to the motors is back: re-plan from where the wrist is, not where the reference went.
            self.actuation_lost = False
            self.governor.reset(pose, None, t)
            desired = self.governor.step(t, self._target(t))
        angles, rates = self.feedback[1], self.feedback[2]
        prediction = self.parameters.get("feedback_prediction", "desired")
        if fused:
            # The motors carry the estimate to within a control period of now; the filter's own rate the rest.
            angles, rates = estimate.angles, estimate.rates
        elif prediction != "none" and age > 0.0 and desired is not None:
            # The joint state is stamped with its camera image: it is `age` old (50-83 ms). Carry it to now so
            # the loop's phase is not eaten by the camera period and the tracking latency: along the desired
            # motion (the tracking error at the image carried unchanged), or along its own measured rate,
            # which from the tracker is noisy (1.5-2.5 deg/s RMS: 0.1 deg of noise over 60 ms).
            angles = angles + (desired[1] if prediction == "desired" else rates) * age
        measured = (angles, rates)
        if age > self.parameters["feedback_timeout"]:
            # The camera's age: the motors alone cannot say where the wrist is for long (stretch, drift).
            reason = f"joint states are {age:.3f} s old (limit {self.parameters['feedback_timeout']} s)"
            self._record_command(t)
            return StepResult("hold", desired, measured, self.last_output, reason, estimate)
        # Anti-windup: while the governor shapes the motion (a step, an infeasible reference), the error is the
        # rig catching up with a path it was never asked to hold; integrating it would overshoot the target.
        # While the commands do not reach the motors, the error is theirs to close, not the integral's.
        integrate = not bool(self.governor.limited.any()) and not outage
        self.last_output = self.controller.step(desired, measured, dt, integrate=integrate)
        self._last_command = (desired[0].copy(), self.last_output.lengths, self.last_output.tensions)
        self._record_command(t)
        if outage:
            return StepResult("hold", desired, measured, self.last_output, outage, estimate)
        # Held by request (~/hold): still commanding, toward the held angles; the state says so.
        mode = "hold" if self.held_position is not None else self.mode
        return StepResult(mode, desired, measured, self.last_output, "", estimate)

    def _record_command(self, t: float) -> None:
        """The command in force from t (a hold repeats the last one): the estimator's linearisation point."""
        if self.proprioception is not None and self._last_command is not None:
            self.proprioception.record_command(t, *self._last_command)

    def update_actuation(self, t: float, reeled_in: np.ndarray | None = None) -> bool:
        """The motors reported their state at t (the driver's): commands reach them. ``reeled_in``: the cable
        each driven tendon's spool holds in from the zero (m, motor order), for the estimator: fused at the first
        tick after its stamp. True if taken for the estimator."""
        self.actuation_time = t
        if self.estimator is None or reeled_in is None:
            return False
        self._motor_states.append((t, np.asarray(reeled_in, dtype=float).copy()))
        return True

    def _fuse_motor_states(self, t: float) -> None:
        """Fuse the motor states stamped before the tick at t, in stamp order. One stamped t itself (the
        driver's status at this very /clock) may or may not have arrived by now: leaving it to the next tick
        makes what each tick uses the same on any machine (the simulated rig's lockstep checks it)."""
        due = sorted((m for m in self._motor_states if m[0] < t - STAMP_TOLERANCE), key=lambda m: m[0])
        self._motor_states = [m for m in self._motor_states if m[0] >= t - STAMP_TOLERANCE]
        for stamp, reeled_in in due:
            angles = self.proprioception.angles(stamp, reeled_in)
            if angles is not None:  # None: no command yet to linearise at (the motors hold the zero)
                self.estimator.add_motors(stamp, angles)
                self.fused_motor_time = stamp

    def _actuation_outage(self, t: float) -> str:
        """Why the commands do not reach the motors ("" if they do, or if no motor state was ever seen: a
        controller without a driver, e.g. under test, commands into the void but has nothing to hold for)."""
        timeout = self.parameters.get("actuation_timeout", 0.0)
        if self.actuation_time is None or not timeout > 0.0 or t - self.actuation_time <= timeout:
            return ""
        return (
            f"no motor state for {t - self.actuation_time:.3f} s (limit {timeout} s): the commands do not reach "
            "the motors; integrals frozen, the motion re-planned from the measured pose when they do"
        )
