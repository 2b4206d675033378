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
   executed by the firmware emulator); then (:class:`MotorStateLockstep`), while the device is enabled, it
   waits for the driver's /wrist/motor_state stamped t_k: the driver polls STATUS on its node clock at every
   /clock (status_clock node, status_period = clock_period) and stamps the reply with the poll's time, and
   the rig holds the plant and the firmware at t_k until it has it, so its positions and velocities are the
   device's at t_k whichever of the poll and that tick's command reached the device first (a command
   changes targets only, and those command_latency later; STATUS reports positions and speeds). The
   controller, which subscribes to it too, has it before its tick at t_(k+1);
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
from collections.abc import Callable, Mapping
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


def driver_said(values: Mapping[str, str]) -> tuple[int, str, float | None]:
    """What the driver's /diagnostics ("...: stepper serial link") key/values tell the rig: the publishers of
    commands it matched (``command_publishers``) and how it polls STATUS (``status_clock``, and
    ``status_period_s`` in s: None when not said or not a number), for :meth:`MotorStateLockstep.driver_polls`.
    A ``command_publishers`` that is not an integer raises ValueError."""
    publishers = int(values.get("command_publishers", "0") or 0)
    status_clock, period = values.get("status_clock", ""), values.get("status_period_s", "")
    try:
        return publishers, status_clock, float(period) if period else None
    except ValueError:
        return publishers, status_clock, None


class MotorStateLockstep:
    """The driver's /wrist/motor_state in the cycle (step 3): when the rig waits for one, and the check that
    the controller used it.

    The rig waits at /clock t_k > 0 for the motor state stamped t_k when the driver says (on its
    /diagnostics) that it polls STATUS on its node clock every clock_period, and the emulated device was
    enabled when /clock t_k went out and still is: a device the driver enabled only after that /clock (an
    activation) may have missed that step's poll, and a disabled one (driver inactive, link lost and
    handshaken again) gives none. The wait ends early when the device is disabled meanwhile. After a
    timeout the rig waits for no motor state again until one arrives (a dead driver would cost a timeout
    per step until the firmware watchdog, on sim time, trips).

    At the controller's tick t_(k+1), when the rig had the motor state stamped t_k before its /clock, the
    controller's ``motor_state_stamp`` (when not zero: its estimator fused one) must be t_k: an older one
    reached it after /clock did, a newer one (stamped t_(k+1)) before its own tick ran; either way the run
    would not be reproducible. Such ticks are counted as races. (The driver polls at t_(k+1) as the
    controller ticks, so at its tick t a controller must fuse only motor states stamped before t.)

    ``received`` is called on any thread, the rest on the rig's.
    """

    def __init__(self, clock_period: float) -> None:
        if not clock_period > 0.0:
            raise ValueError(f"clock_period must be > 0 s, got {clock_period}")
        self.clock_period_ns = round(clock_period * NS)
        self.problem = "the driver has not said how it polls STATUS (status_clock on its /diagnostics)"
        self.races = 0
        self.confirmed_ns: int | None = None  # stamp of the motor state the rig waited for and got, last
        self._stamps: set[int] = set()  # stamps (ns) received and not yet past
        self._newest_ns = 0
        self._lock = threading.Lock()
        self._silent = False  # a wait timed out: none until a motor state arrives again ...
        self._silent_since = 0  # ... newer than this (the newest stamp then)

    @property
    def in_lockstep(self) -> bool:
        return not self.problem

    def driver_polls(self, status_clock: str, status_period_s: float | None) -> str:
        """What the driver said it does (its /diagnostics ``status_clock``, ``status_period_s``); returns
        ``problem``: "" when its motor states can be in lockstep, else why not."""
        period_ns = None if status_period_s is None else round(status_period_s * NS)
        if status_clock != "node":
            self.problem = (
                f"the driver polls STATUS on the {status_clock or 'unknown'} clock (status_clock "
                f"{status_clock or '?'}): its /wrist/motor_state follows the machine's load; the lockstep "
                "needs status_clock node"
            )
        elif period_ns != self.clock_period_ns:
            self.problem = (
                f"the driver polls STATUS every {status_period_s:g} s of its node clock; the lockstep needs one "
                f"poll at every /clock: status_period = clock_period ({self.clock_period_ns / NS:g} s)"
            )
        else:
            self.problem = ""
        return self.problem

    def received(self, stamp_ns: int) -> None:
        """A /wrist/motor_state stamped stamp_ns arrived (any thread)."""
        with self._lock:
            self._stamps.add(stamp_ns)
            self._newest_ns = max(self._newest_ns, stamp_ns)

    def has(self, stamp_ns: int) -> bool:
        with self._lock:
            return stamp_ns in self._stamps

    def due(self, t_ns: int, enabled_at_clock: bool, enabled: bool) -> bool:
        """Wait at /clock t_ns for the motor state stamped t_ns?"""
        with self._lock:
            if self._silent and self._newest_ns > self._silent_since:
                self._silent = False  # it answers again
        return self.in_lockstep and t_ns > 0 and enabled_at_clock and enabled and not self._silent

    def at_clock(
        self,
        monitor: LockstepMonitor,
        t_ns: int,
        enabled_at_clock: bool,
        enabled: Callable[[], bool],
        resend: Callable[[], None] | None = None,
        who: Callable[[], str] | None = None,
    ) -> bool | None:
        """The step at /clock t_ns: wait for its motor state if :meth:`due`. None: no wait; True: it came;
        False: not (the device was disabled meanwhile, the rig stopped, or the timeout, counted)."""
        with self._lock:
            self._stamps = {s for s in self._stamps if s >= t_ns}  # older ones came late: no longer awaited
        self.confirmed_ns = None
        if not self.due(t_ns, enabled_at_clock, enabled()):
            return None
        before = monitor.participants["driver"].timeouts
        monitor.wait(
            "driver",
            f"its /wrist/motor_state stamped {t_ns / NS:.3f} s (the emulated device's state then: a STATUS "
            "polled on its node clock)",
            lambda: self.has(t_ns) or not enabled(),
            resend=resend,
            who=who,
        )
        if monitor.participants["driver"].timeouts > before:
            with self._lock:
                self._silent, self._silent_since = True, self._newest_ns
        got = self.has(t_ns)
        self.confirmed_ns = t_ns if got else None
        return got

    def check_tick(self, tick_ns: int, used_ns: int, confirmed_ns: int | None) -> str | None:
        """The controller's tick at tick_ns fused the motor state stamped used_ns (0: none); confirmed_ns is
        what :attr:`confirmed_ns` was when /clock tick_ns went out. The race, described (and counted), or None."""
        if not used_ns or confirmed_ns is None or confirmed_ns != tick_ns - self.clock_period_ns:
            return None
        if used_ns == confirmed_ns:
            return None
        self.races += 1
        if used_ns < confirmed_ns:
            when = "an older one: the newest reached it after /clock did"
        else:
            when = "a newer one: it took the motor state of its own tick, which may or may not come first"
        return (
            f"lockstep: the controller's tick at {tick_ns / NS:.3f} s fused the motor state stamped "
            f"{used_ns / NS:.3f} s, not the one stamped {confirmed_ns / NS:.3f} s the rig had before that "
            f"tick's /clock ({when}); this run is not reproducible ({self.races} so far)"
        )
