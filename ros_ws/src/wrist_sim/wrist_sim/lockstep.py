"""Lockstep of the simulated rig with the nodes in its loop (ROS-free).

The rig advances in steps of ``step`` s of simulated time, t_k = k·step (integer nanoseconds on /clock),
and moves on from t_k only once the loop has handled what t_k gave it. One cycle, at t_k:

1. a frame is *exposed* when t_k reaches the next camera instant (n / camera_rate, n ≥ 1): the image of the plant
   as it is at t_k, stamped t_k, rendered on a worker while the loop goes on and published as soon as it is
   ready and the frame before it was handled (frames reach the tracker in order; one lost on the way is
   sent again before any later one), so the tracker works on it in parallel with the loop;
2. a frame exposed at t_e is *released* at t_e + camera_latency + tracking_latency: the rig waits until the
   tracker has handled it (its /aruco/markers with that stamp, which it publishes right after its joint
   state), then publishes the tracker's joint state on /wrist/joint_states (the tracker's own output is
   remapped to the rig) before /clock t_k. The controller sees each measurement exactly as late as the
   configuration says, and before the tick that may use it;
3. /clock t_k is published (every clock_period: each message wakes every node); when t_k is a tick of the
   controller (a multiple of control_period), the rig waits for its /wrist/controller_state stamped t_k
   and, if that tick commanded tensions, for the command to reach the emulated device (a new SET_TARGETS
   executed by the firmware emulator);
4. if the host has sent nothing for almost the firmware watchdog (in sim time), the rig waits for a frame:
   the watchdog measures host silence as the loop sees it, so it trips only when the host is really gone;
5. the plant, the firmware's motion and the camera advance to t_(k+1); the device applies targets
   command_latency after they arrived.

Nothing in the loop sees a delay the configuration did not choose, whatever the machine is doing. A node
that does not answer within ``timeout`` s of wall time is named in an error (:class:`LockstepMonitor`),
and the rig goes on without that acknowledgement (a real rig does not wait for a dead node either).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

NS = 1_000_000_000


def _whole_steps(name: str, value: float, step: float, minimum: int = 0) -> int:
    steps = round(value / step)
    if value < 0.0 or abs(steps * step - value) > 1e-9 or steps < minimum:
        raise ValueError(
            f"{name} must be a whole number (>= {minimum}) of rig steps of {step} s, got {value} s"
        )
    return steps


@dataclass(frozen=True)
class LoopTiming:
    """The loop's delays, in sim time (s); every latency a whole number of rig steps."""

    step: float = 0.005  # rig and plant step; /clock advances by it
    camera_rate: float = 30.0  # Hz, exposures per simulated second
    camera_latency: float = 0.035  # exposure → image on the wire (readout, driver, transport)
    tracking_latency: float = 0.015  # image → joint state (the tracker's compute time on the rig)
    command_latency: float = (
        0.005  # command computed → targets in force at the device (ROS, serial, firmware)
    )
    control_period: float = 0.01  # the controller's timer period (1 / its `rate`)
    clock_period: float = 0.01  # /clock is published every this much sim time (a divisor of control_period)

    def __post_init__(self) -> None:
        if not self.step > 0.0:
            raise ValueError(f"step must be > 0 s, got {self.step}")
        if not self.camera_rate > 0.0:
            raise ValueError(f"camera_rate must be > 0 Hz, got {self.camera_rate}")
        _whole_steps("camera_latency", self.camera_latency, self.step)
        _whole_steps("tracking_latency", self.tracking_latency, self.step)
        _whole_steps("command_latency", self.command_latency, self.step)
        control = _whole_steps("control_period", self.control_period, self.step, minimum=1)
        clock = _whole_steps("clock_period", self.clock_period, self.step, minimum=1)
        if control % clock:
            raise ValueError(
                f"clock_period ({self.clock_period} s) must divide control_period ({self.control_period} s): "
                "every controller tick needs its /clock"
            )

    @property
    def step_ns(self) -> int:
        return round(self.step * NS)

    @property
    def image_delay_steps(self) -> int:
        return round((self.camera_latency + self.tracking_latency) / self.step)

    @property
    def control_steps(self) -> int:
        return round(self.control_period / self.step)

    @property
    def clock_steps(self) -> int:
        return round(self.clock_period / self.step)


class Schedule:
    """Which events fall on step k (t_k = k · step): exposures, releases, controller ticks."""

    def __init__(self, timing: LoopTiming) -> None:
        self.timing = timing
        self._camera_period_ns = NS / timing.camera_rate
        # The first exposure is at 1 / camera_rate, not at 0: a zero stamp means "not stamped" in ROS.
        self._exposures = 1  # index of the next camera instant

    def time_ns(self, k: int) -> int:
        return k * self.timing.step_ns

    def exposure_due(self, k: int) -> bool:
        """True at the first step at or after each camera instant n / camera_rate (call once per step)."""
        if self.time_ns(k) + 1 >= self._exposures * self._camera_period_ns:
            self._exposures += 1
            return True
        return False

    def release_step(self, exposure_step: int) -> int:
        return exposure_step + self.timing.image_delay_steps

    def clock_due(self, k: int) -> bool:
        """/clock is published at t_k (every clock_period; the plant may step finer)."""
        return k % self.timing.clock_steps == 0

    def tick_due(self, k: int) -> bool:
        """A controller tick falls on t_k (its timer started with sim time at 0)."""
        return k > 0 and k % self.timing.control_steps == 0


@dataclass
class Participant:
    """What the rig knows of one node in its loop: acknowledgements, waiting, timeouts."""

    role: str  # "tracker", "controller", "driver"
    acknowledgements: int = 0
    waited_s: float = 0.0  # wall time spent waiting for it
    longest_wait_s: float = 0.0
    timeouts: int = 0
    last_timeout: str = ""


@dataclass
class LockstepMonitor:
    """Waits for acknowledgements with deadlines, and keeps the account of who made the rig wait."""

    timeout: float = 10.0  # s of wall time before a silent node is named in an error
    resend_period: float = 0.5  # s of wall time between re-sends of what may have been lost
    log_error: Callable[[str], None] = lambda _message: None
    participants: dict[str, Participant] = field(default_factory=dict)
    waiting_for: str = ""  # what the rig waits for now ("" when it runs)
    waiting_since: float | None = None
    _condition: threading.Condition = field(default_factory=threading.Condition, repr=False)
    _stopped: bool = False

    def __post_init__(self) -> None:
        for role in ("tracker", "controller", "driver"):
            self.participants.setdefault(role, Participant(role))

    def notify(self) -> None:
        """An acknowledgement may have arrived: re-check what is awaited (any thread)."""
        with self._condition:
            self._condition.notify_all()

    def stop(self) -> None:
        with self._condition:
            self._stopped = True
            self._condition.notify_all()

    @property
    def stopped(self) -> bool:
        return self._stopped

    def wait(
        self,
        role: str,
        what: str,
        done: Callable[[], bool],
        resend: Callable[[], None] | None = None,
        timeout: float | None = None,
        who: Callable[[], str] | None = None,
    ) -> bool:
        """Block until ``done()`` (True), the deadline (False: counted, logged) or stop() (False)."""
        if done():
            self.participants[role].acknowledgements += 1
            return True
        limit = self.timeout if timeout is None else timeout
        start = time.monotonic()
        deadline, next_resend = start + limit, start + self.resend_period
        self.waiting_for, self.waiting_since = f"{role}: {what}", start
        try:
            with self._condition:
                while not done():
                    now = time.monotonic()
                    if self._stopped:
                        return False
                    if now >= deadline:
                        name = who() if who is not None else role
                        message = f"lockstep: {name} ({role}) did not answer within {limit:g} s: {what}"
                        participant = self.participants[role]
                        participant.timeouts += 1
                        participant.last_timeout = message
                        self.log_error(message)
                        return False
                    if resend is not None and now >= next_resend:
                        resend()
                        next_resend = now + self.resend_period
                    self._condition.wait(min(deadline, next_resend) - now)
            self.participants[role].acknowledgements += 1
            return True
        finally:
            waited = time.monotonic() - start
            participant = self.participants[role]
            participant.waited_s += waited
            participant.longest_wait_s = max(participant.longest_wait_s, waited)
            self.waiting_for, self.waiting_since = "", None

    @property
    def timeouts(self) -> int:
        return sum(p.timeouts for p in self.participants.values())

    def report(self) -> dict[str, str]:
        """Diagnostics values: per participant, acknowledgements, wall time waited, timeouts."""
        values = {}
        for role, p in self.participants.items():
            values[f"{role}_acknowledgements"] = str(p.acknowledgements)
            values[f"{role}_wait_total_s"] = f"{p.waited_s:.3f}"
            values[f"{role}_wait_longest_s"] = f"{p.longest_wait_s:.3f}"
            values[f"{role}_timeouts"] = str(p.timeouts)
        values["lockstep_timeouts"] = str(self.timeouts)
        return values
