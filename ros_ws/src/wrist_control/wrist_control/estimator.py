"""The controller's state estimator (ROS-free): the camera's joint states fused with the motors' positions.

The camera measures the wrist's angles directly, but 30 times a second, 50-83 ms late and with ~0.03° of
noise. The driver reports where the spools are at the control rate, 10 ms late and nearly exact; through the
wrist model they say where the tendons have put the wrist, up to what the model does not know (the tendons'
stretch under the real tension, the springs' drift). One Kalman filter per joint fuses the two (joints are
independent here: the camera's two angles and the proprioceptive ones are separately measured):

    state   x = (a, ȧ, b): angle (rad), rate (rad/s), proprioception bias (rad)
    motion  a' = a + ȧ Δt,  ȧ' = ȧ,  b' = b    with white noise: acceleration of spectral density q_a
            (rad²/s³), bias drift q_b (rad²/s):
            Q = q_a [[Δt³/3, Δt²/2, 0], [Δt²/2, Δt, 0], [0, 0, 0]] + q_b diag(0, 0, Δt)
    camera  z_c = a + v_c,        v_c ~ N(0, σ_c²)    at its image's exposure instant
    motors  z_m = a + b + v_m,    v_m ~ N(0, σ_m²)    at the motor state's instant

So between images the motors carry the estimate, and the images, averaged by the bias's slow drift, say
where the motors' picture is off. A camera measurement is applied at its exposure instant, however late it
arrives: the filter keeps its recent history and re-applies the motor measurements after that instant
(exact for a linear filter). A camera angle farther from the prediction than ``gate`` standard deviations is
refused and counted, never fused (three in a row: the estimate restarts from the camera, so a real jump is
followed, not refused for ever).

:class:`Proprioception` makes z_m from the reeled-in cable of each driven tendon, linearised at the desired
state the controller commanded for that instant (the command's own tendon targets, through the same
transmission the driver applies, wrist_driver.mapping):

    Δs_cmd = (l₀ − l_cmd) + c (T_cmd − T₀)            (m, what the spool must have reeled in: the driver's map)
    z_m    = a_d − G (Δs − Δs_cmd),   G = (Jᵀ J)⁻¹ Jᵀ,  J = ∂l/∂a at a = 0 (m/rad)

A spool that has not yet reached its target (lag, a planner limit, a microstep) reads as the wrist not
yet where it was asked to be, which is where the tendons hold it.
"""

from __future__ import annotations

from bisect import bisect_right
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from wrist_model.transmission import reeled_in_cable

N_JOINTS = 2
CAMERA, MOTORS = "camera", "motors"
# H of each measurement over the state (a, ȧ, b).
_H = {CAMERA: np.array([1.0, 0.0, 0.0]), MOTORS: np.array([1.0, 0.0, 1.0])}


@dataclass(frozen=True)
class EstimatorSettings:
    """Noise model of the filter (SI, rad). Defaults: the simulated rig's camera and steppers (wrist_control.yaml)."""

    camera_std: float = 5e-4  # rad, σ_c: one image's angle noise (the tracker's 0.03°)
    motor_std: float = 2e-4  # rad, σ_m: microsteps and the linearisation
    acceleration_density: float = 4.0  # rad²/s³, q_a: accelerations the constant-rate model does not know
    bias_density: float = 1e-5  # rad²/s, q_b: how fast the motors' picture drifts from the wrist's
    gate: float = 5.0  # standard deviations: a camera angle farther from the prediction is refused
    history: float = 0.5  # s of measurements kept for a late camera angle (its latency must be within it)

    def __post_init__(self) -> None:
        for name in ("camera_std", "motor_std", "acceleration_density", "bias_density", "gate", "history"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"estimator {name} must be finite and > 0, got {value}")


@dataclass(frozen=True)
class JointEstimate:
    time: float  # s, the instant the estimate is for
    angles: np.ndarray  # rad, (2,)
    rates: np.ndarray  # rad/s, (2,)
    covariance: np.ndarray  # (4, 4) of (angles, rates): rad², rad²/s, rad²/s²
    bias: np.ndarray  # rad, (2,): the motors' angle minus the estimate's
    source: str  # "fused" (camera and motors), "camera" (no motor measurement yet)


@dataclass
class _Posterior:
    time: float
    state: np.ndarray  # (2, 3)
    covariance: np.ndarray  # (2, 3, 3)


@dataclass
class EstimatorCounters:
    camera_updates: int = 0
    motor_updates: int = 0
    camera_rejected: int = 0
    camera_too_late: int = 0  # older than the history: cannot be placed, dropped and counted
    restarts: int = 0
    last_rejection: str = ""


@dataclass
class JointStateEstimator:
    settings: EstimatorSettings = field(default_factory=EstimatorSettings)

    def __post_init__(self) -> None:
        self.counters = EstimatorCounters()
        self.reset()

    def reset(self) -> None:
        """Forget everything (a jump of the clock, a restart): the next camera angle starts it again."""
        # (time, kind, z) in time order, and the posterior after each; the first posterior is the start.
        self._measurements: deque[tuple[float, str, np.ndarray]] = deque()
        self._posteriors: deque[_Posterior] = deque()
        self._pending_motors: deque[tuple[float, np.ndarray]] = deque()  # before the first camera angle
        self._rejections_in_a_row = 0
        self.camera_time: float | None = None
        self.motor_time: float | None = None

    @property
    def started(self) -> bool:
        return bool(self._posteriors)

    # -- measurements ---------------------------------------------------------------------------------------

    def add_camera(self, t: float, angles: np.ndarray) -> bool:
        """The camera's angles (rad) of the image exposed at t. False if refused (gate) or too late."""
        z = np.asarray(angles, dtype=float).reshape(N_JOINTS)
        if not self.started:
            self._start(t, z)
            return True
        if t < self._posteriors[0].time:
            self.counters.camera_too_late += 1
            self.counters.last_rejection = (
                f"camera angle stamped {t:.3f} s is older than the estimator's history "
                f"({self._posteriors[0].time:.3f} s): dropped"
            )
            return False
        prior = self._predict(self._posterior_before(t), t)
        innovation = z - prior.state[:, 0]
        spread = np.sqrt(prior.covariance[:, 0, 0] + self.settings.camera_std**2)
        if np.any(np.abs(innovation) > self.settings.gate * spread):
            self._rejections_in_a_row += 1
            self.counters.camera_rejected += 1
            self.counters.last_rejection = (
                f"camera angle stamped {t:.3f} s is {np.rad2deg(innovation).round(3).tolist()} deg from the "
                f"prediction, beyond {self.settings.gate:g} sigma ({np.rad2deg(spread).round(4).tolist()} deg)"
            )
            if self._rejections_in_a_row >= 3:  # the wrist really is elsewhere: follow it
                self.counters.restarts += 1
                self._start(t, z)
                return True
            return False
        self._rejections_in_a_row = 0
        self._insert(t, CAMERA, z)
        self.counters.camera_updates += 1
        self.camera_time = t if self.camera_time is None else max(self.camera_time, t)
        return True

    def add_motors(self, t: float, angles: np.ndarray) -> None:
        """The angles (rad) the motors' positions at t give through the model (:class:`Proprioception`)."""
        z = np.asarray(angles, dtype=float).reshape(N_JOINTS)
        self.motor_time = t if self.motor_time is None else max(self.motor_time, t)
        if not self.started:
            self._pending_motors.append((t, z))
            while self._pending_motors and self._pending_motors[0][0] < t - self.settings.history:
                self._pending_motors.popleft()
            return
        if t < self._posteriors[0].time:
            return  # before the start: the camera angle the filter started from already says it
        self._insert(t, MOTORS, z)
        self.counters.motor_updates += 1

    # -- the estimate ---------------------------------------------------------------------------------------

    def estimate(self, t: float) -> JointEstimate | None:
        """The estimate at t (the newest posterior carried to t), None before the first camera angle."""
        if not self.started:
            return None
        latest = self._posteriors[-1]
        posterior = self._predict(latest, max(t, latest.time))
        covariance = np.zeros((2 * N_JOINTS, 2 * N_JOINTS))
        for j in range(N_JOINTS):
            index = [j, N_JOINTS + j]
            covariance[np.ix_(index, index)] = posterior.covariance[j, :2, :2]
        fused = self.motor_time is not None
        return JointEstimate(
            time=posterior.time,
            angles=posterior.state[:, 0].copy(),
            rates=posterior.state[:, 1].copy(),
            covariance=covariance,
            bias=posterior.state[:, 2].copy(),
            source="fused" if fused else "camera",
        )

    # -- the filter -----------------------------------------------------------------------------------------

    def _start(self, t: float, camera_angles: np.ndarray) -> None:
        settings = self.settings
        state = np.zeros((N_JOINTS, 3))
        state[:, 0] = camera_angles
        covariance = np.zeros((N_JOINTS, 3, 3))
        covariance[:, 0, 0] = settings.camera_std**2
        covariance[:, 1, 1] = 1.0  # rad²/s²: nothing known of the rate yet
        covariance[:, 2, 2] = 1e-2  # rad²: nor of the bias (a tenth of a radian)
        motors = [(tm, z) for tm, z in self._pending_motors if tm <= t]
        if motors:  # the motors' picture now: the bias is their difference, as well known as both
            state[:, 2] = motors[-1][1] - camera_angles
            covariance[:, 2, 2] = settings.camera_std**2 + settings.motor_std**2
            covariance[:, 0, 2] = covariance[:, 2, 0] = -(settings.camera_std**2)
        self._pending_motors.clear()
        self._measurements.clear()
        self._posteriors = deque([_Posterior(t, state, covariance)])
        self._rejections_in_a_row = 0
        self.camera_time = t
        self.counters.camera_updates += 1

    def _posterior_before(self, t: float) -> _Posterior:
        times = [p.time for p in self._posteriors]
        return self._posteriors[max(0, bisect_right(times, t) - 1)]

    def _insert(self, t: float, kind: str, z: np.ndarray) -> None:
        """Apply a measurement at t; if it is older than the newest, re-apply the ones after it."""
        times = [m[0] for m in self._measurements]
        index = bisect_right(times, t)
        later = list(self._measurements)[index:]
        # Posteriors: the start, then one per measurement; keep those up to index.
        while len(self._posteriors) > index + 1:
            self._posteriors.pop()
        while len(self._measurements) > index:
            self._measurements.pop()
        for measurement in [(t, kind, z), *later]:
            self._apply(*measurement)
        self._forget(self._posteriors[-1].time - self.settings.history)

    def _apply(self, t: float, kind: str, z: np.ndarray) -> None:
        prior = self._predict(self._posteriors[-1], t)
        h = _H[kind]
        variance = (self.settings.camera_std if kind == CAMERA else self.settings.motor_std) ** 2
        ph = prior.covariance @ h  # (2, 3)
        innovation_variance = ph @ h + variance  # (2,)
        gain = ph / innovation_variance[:, None]
        state = prior.state + gain * (z - prior.state @ h)[:, None]
        covariance = prior.covariance - gain[:, :, None] * ph[:, None, :]
        covariance = 0.5 * (covariance + np.swapaxes(covariance, 1, 2))
        self._measurements.append((t, kind, z))
        self._posteriors.append(_Posterior(t, state, covariance))

    def _forget(self, before: float) -> None:
        """Drop what is older than the history (the oldest kept posterior becomes the start)."""
        while len(self._measurements) > 1 and self._measurements[0][0] < before:
            self._measurements.popleft()
            self._posteriors.popleft()

    def _predict(self, posterior: _Posterior, t: float) -> _Posterior:
        dt = max(0.0, t - posterior.time)
        if dt == 0.0:
            return _Posterior(t, posterior.state.copy(), posterior.covariance.copy())
        transition = np.array([[1.0, dt, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
        q_a, q_b = self.settings.acceleration_density, self.settings.bias_density
        noise = np.array(
            [
                [q_a * dt**3 / 3.0, q_a * dt**2 / 2.0, 0.0],
                [q_a * dt**2 / 2.0, q_a * dt, 0.0],
                [0.0, 0.0, q_b * dt],
            ]
        )
        state = posterior.state @ transition.T
        covariance = transition @ posterior.covariance @ transition.T + noise
        return _Posterior(t, state, covariance)


class Proprioception:
    """The angles the spools' positions give, linearised at the commanded desired state (module docstring).

    ``zero_lengths`` (m), ``zero_tension`` (N) and ``tendon_compliance`` (m/N) are the driver's transmission
    (wrist_model.transmission.rig_transmission); ``length_jacobian`` (m/rad, tendons × 2) is J = ∂l/∂a.
    """

    def __init__(
        self,
        zero_lengths: np.ndarray,
        zero_tension: float,
        tendon_compliance: float,
        length_jacobian: np.ndarray,
        history: float = 0.5,
    ) -> None:
        self.zero_lengths = np.asarray(zero_lengths, dtype=float)
        self.zero_tension = float(zero_tension)
        self.tendon_compliance = float(tendon_compliance)
        jacobian = np.asarray(length_jacobian, dtype=float)
        if jacobian.shape != (len(self.zero_lengths), N_JOINTS):
            raise ValueError(
                f"length_jacobian must be {len(self.zero_lengths)} x {N_JOINTS} (tendons x joints), "
                f"got {jacobian.shape}"
            )
        self.inverse = np.linalg.pinv(jacobian)  # G, (2, tendons)
        self.history = float(history)
        self._commands: deque[tuple[float, np.ndarray, np.ndarray]] = deque()  # (t, a_d, Δs_cmd)

    def reset(self) -> None:
        self._commands.clear()

    def reeled_in(self, lengths: np.ndarray, tensions: np.ndarray) -> np.ndarray:
        """Δs = (l₀ − l) + c (T − T₀): the cable a spool holds in for length l at tension T (m)."""
        return reeled_in_cable(
            self.zero_lengths, lengths, self.tendon_compliance, tensions, self.zero_tension
        )

    def record_command(self, t: float, desired_angles: np.ndarray, lengths, tensions) -> None:
        """What the controller asked at t: its desired angles and the tendons' targets."""
        self._commands.append(
            (t, np.asarray(desired_angles, dtype=float).copy(), self.reeled_in(lengths, tensions))
        )
        while self._commands and self._commands[0][0] < t - self.history:
            self._commands.popleft()

    def angles(self, t: float, reeled_in: np.ndarray) -> np.ndarray | None:
        """z_m = a_d − G (Δs − Δs_cmd) at the newest command at or before t; None if there is none."""
        command = None
        for recorded in reversed(self._commands):
            if recorded[0] <= t:
                command = recorded
                break
        if command is None:
            return None
        _, desired, commanded = command
        return desired - self.inverse @ (np.asarray(reeled_in, dtype=float) - commanded)


def proprioception_for(model, history: float = 0.5) -> Proprioception:
    """:class:`Proprioception` of a rig built as ``model``'s description says: the driver's default transmission
    (wrist_model.transmission.rig_transmission) and J = ∂l/∂a of the actuated tendons at a = 0 (central
    differences of the model's tendon lengths along the controller's shape map, ±1 mrad)."""
    from wrist_model.transmission import rig_transmission

    from .shape import ShapeMap

    transmission = rig_transmission(model)
    shape = ShapeMap(model)
    actuated = list(model.motor_tendons)
    step = 1e-3
    jacobian = np.empty((len(actuated), N_JOINTS))
    for j in range(N_JOINTS):
        da = np.zeros(N_JOINTS)
        da[j] = step
        longer = np.asarray(model.tendon_lengths(shape.coordinates(da)))[actuated]
        shorter = np.asarray(model.tendon_lengths(shape.coordinates(-da)))[actuated]
        jacobian[:, j] = (longer - shorter) / (2.0 * step)
    return Proprioception(
        transmission["zero_lengths"],
        transmission["zero_tension"],
        transmission["tendon_compliance"],
        jacobian,
        history=history,
    )
