"""ROS 2 lifecycle shell of the stepper driver: tendon commands in, step targets out over the serial link.

Names are relative (issue 12): ``--ros-args -r __ns:=/left`` moves the whole driver, and in the root
namespace they resolve to the names below.
Subscribes  /wrist/tendon_command (wrist_interfaces/TendonCommand): lengths and tensions become step targets,
            their rates (length_rates, tension_rates; empty = zero) the targets' velocities (SET_MOTION),
            within the command envelope (tension, length, travel: wrist_driver.commands; rate:
            wrist_driver.supervision), from one publisher at a time (told apart by their gids:
            wrist_driver.publisher_gid), and held where they are when they stop (the command watchdog).
Publishes   /wrist/motor_state (sensor_msgs/JointState of motor_1..4: shaft angle rad, rad/s; while active):
            with status_clock "node" one per STATUS poll that a node-clock timer asks for every status_period,
            stamped with the node time it asked at (so in the simulated rig's lockstep it is the emulated
            device's state at that sim time); with "wall" the newest reply of the I/O thread's own wall-clock
            polls, republished on a node-clock timer stamped with the node time then,
            /wrist/tendon_state (sensor_msgs/JointState of the driven tendons, tendon_1, 2, 4, 5: the cable each
            spool has reeled in from the zero, m, m/s; the same status and stamp as motor_state, published
            just before it),
            /diagnostics (diagnostic_msgs/DiagnosticArray, in every lifecycle state; ERROR within 1 s of a
            dead peer: sim time that stopped, or the commanding node gone from the graph).
Lifecycle   configure: open the port and handshake (coping with the Mega's reset on open), send the limits;
            activate: enable the motors; deactivate: stop and disable them; cleanup: close the port.
            Transitions through /wrist_driver/change_state (lifecycle_msgs/srv/ChangeState), or by itself at
            start with autostart:=true (configure retried every reconnect_period until the device answers,
            logged once and then at most every 10 s). A request for a transition the current state does not
            have (cleanup while active, configure when finalized) is refused (success false) with a log
            line naming the state and the transitions it allows; the node carries on.
Services    /wrist_driver/zero (std_srvs/Trigger): the motors' current positions become their zero
            (zero_offset_steps), e.g. after tightening the tendons by hand to zero_tension; refused while the
            motors move or the driver is unconfigured.
Parameters  the mapping's (spool, microsteps, zero lengths, compliance, speed, torque) default to what the
            wrist description ``wrist_config`` gives (wrist_driver.wrist_description; the zero lengths from
            the model's statics, once at start); an override that disagrees is named at start (WARN) and in
            /diagnostics (``mapping_overrides``).
The serial I/O runs in its own thread (wrist_driver.connection), which also reconnects after the device
vanishes; the executor only reads its state, so /diagnostics keeps its rate while the device is gone. The
/diagnostics timer runs on the steady clock: it goes on under use_sim_time when /clock stops. The command
watchdog, the rate limit and the release of the commanding source run on the node's clock, the one the
commands are stamped on: sim time under the simulated rig, whose lockstep may hold /clock still (then no
command is due and nothing trips; a wall-clock watchdog would trip whenever the sim pauses). Refusals are
counted by category in /diagnostics. Whether the peers are alive is watched on the steady clock, 20 times a
second (wrist_driver.peers): the node clock under use_sim_time (a /clock that stopped: the simulator died or
paused) and the commanding node (its publisher gone from the graph); /diagnostics is published at once when
either becomes an ERROR, whatever diagnostics_period is.
On SIGINT or SIGTERM (the context shut down, maybe under a callback) the node disables the motors, closes the
port and exits 0.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time

import rclpy
from ament_index_python.packages import get_package_share_directory
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidHandle
from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from wrist_driver.commands import CommandEnvelope, decide
from wrist_driver.connection import (
    STATUS_CLOCKS,
    BootRecord,
    ConnectionSettings,
    ConnectionState,
    DeviceConnection,
    DeviceConnectionError,
)
from wrist_driver.diagnostics import (
    SECOND_SOURCE_WINDOW,
    CommandCounters,
    Level,
    Report,
    RetryLog,
    Supervision,
    clock_stopped,
    driver_report,
)
from wrist_driver.mapping import MOTOR_NAMES, MotorMapping, StepHysteresis
from wrist_driver.messages import Status
from wrist_driver.peers import ClockWatch, CommanderWatch
from wrist_driver.publisher_gid import PublisherAwareExecutor, gid_text, mark, taker
from wrist_driver.stepper import MOTION_LEAD_MS
from wrist_driver.supervision import CommandWatchdog, RateLimiter, SourceArbiter
from wrist_driver.wrist_description import DESCRIBED, DescribedMapping
from wrist_interfaces.msg import TendonCommand
from wrist_parameters.ros import declare, declare_specs
from wrist_parameters.specs import ParameterSpec, load_defaults, ordered

NODE_NAME = "wrist_driver"
# Relative: they resolve under the node's namespace (and remappings). The node's graph queries use the
# resolved names (its endpoints' topic_name).
COMMAND_TOPIC = "wrist/tendon_command"
MOTOR_STATE_TOPIC = "wrist/motor_state"
TENDON_STATE_TOPIC = "wrist/tendon_state"
DIAGNOSTICS_TOPIC = "diagnostics"
ZERO_SERVICE = "~/zero"
CLOCK_TOPIC = "/clock"  # absolute, as rclpy's TimeSource subscribes to it
PEER_WATCH_PERIOD = 0.05  # s (steady) between two looks at the node clock and the commanding node
ONLY_PUBLISHER = "the only publisher"  # the source of a command without a publisher gid (one publisher)
AUTOSTART_LOG_INTERVAL = 10.0  # s between two log lines about autostart's failing configure attempts
# What publishing or answering raises once the context has been shut down under a callback (SIGINT, SIGTERM).
SHUTDOWN_ERRORS = (_rclpy.RCLError, InvalidHandle)


def installed_defaults() -> dict:
    """The ros__parameters of the installed config/wrist_driver.yaml, checked against SPECS (without the
    described parameters: their defaults come from the wrist description, wrist_driver.wrist_description)."""
    path = f"{get_package_share_directory('wrist_driver')}/config/wrist_driver.yaml"
    return load_defaults(path, NODE_NAME, [spec for spec in SPECS if spec.name not in DESCRIBED])


def _spec(name: str, description: str, kind: str = "float", bounds=None, read_only=False) -> ParameterSpec:
    low, high = bounds if bounds is not None else (-math.inf, math.inf)
    return ParameterSpec(name, description, kind=kind, minimum=low, maximum=high, read_only=read_only)


# When each is read: [start-up] once at start (refused at run time: restart the node), [configure] at the
# configure transition (refused while configured), the rest whenever it is used.
STARTUP = (
    _spec("autostart", "configure and activate at start (default false: rig safety)", kind="bool"),
    _spec("diagnostics_period", "/diagnostics period (s)", bounds=(0.05, 1.0)),
    _spec(
        "wrist_config",
        "wrist description YAML the mapping defaults are derived from; empty = wrist_model's config/wrist.yaml",
        kind="string",
        read_only=True,
    ),
)
CONFIGURE = (
    _spec(
        "port",
        "serial device; prefer /dev/serial/by-id/... (reopened by name after re-enumeration)",
        "string",
    ),
    _spec("baud_rate", "serial baud rate (must match the firmware)", "int", (1200, 2_000_000)),
    _spec("reply_timeout", "wait for one reply before retrying (s)", bounds=(0.001, 2.0)),
    _spec("max_retries", "retransmissions before the link counts as lost", "int", (0, 20)),
    _spec("handshake_timeout", "how long configure keeps sending HELLO (s)", bounds=(0.1, 30.0)),
    _spec("reconnect_period", "pause between reconnection attempts (s)", bounds=(0.01, 30.0)),
    ParameterSpec(
        "status_clock",
        "what paces the STATUS polls that become /wrist/motor_state: node = a node-clock timer asks for one "
        "poll every status_period, published stamped with that node time (deterministic in the simulated "
        "rig's lockstep); wall = the I/O thread polls every status_period of wall time and a node-clock timer "
        "republishes the newest reply",
        kind="string",
        choices=STATUS_CLOCKS,
    ),
    _spec(
        "status_period",
        "STATUS poll and /wrist/motor_state period (s; on the clock status_clock names)",
        bounds=(0.002, 0.1),
    ),
    _spec("heartbeat_period", "heartbeat period when idle (s); below the watchdog", bounds=(0.005, 0.15)),
    _spec(
        "restore_positions_after_reset",
        "after a reconnect, carry on with the step counts of the same device boot (never of another boot)",
        "bool",
    ),
    _spec("motor_tendons", "tendon number (1..5) driven by each motor", "int_array"),
    _spec("spool_radius", "spool radius (m)", bounds=(1e-4, 0.1)),
    _spec("microsteps_per_rev", "microsteps per shaft revolution", "int", (1, 256_000)),
    _spec("motor_directions", "+1 if positive steps reel the tendon in, else -1, per motor", "int_array"),
    _spec("zero_offset_steps", "step count at each motor's zero", "int_array"),
    _spec("zero_lengths", "tendon length at the zero (m), per motor", "float_array"),
    _spec("zero_tension", "tendon tension at the zero (N)", bounds=(0.0, 1000.0)),
    _spec("tendon_compliance", "tendon stretch per newton (m/N)", bounds=(0.0, 1.0)),
    _spec("travel_min", "lowest spool angle (rad)", bounds=(-1000.0, 1000.0)),
    _spec("travel_max", "highest spool angle (rad)", bounds=(-1000.0, 1000.0)),
    _spec("max_speed", "shaft speed limit (rad/s)", bounds=(0.01, 500.0)),
    _spec("max_acceleration", "shaft acceleration limit (rad/s^2)", bounds=(0.01, 100_000.0)),
    _spec(
        "motor_torque",
        "torque a motor holds (N m); max tension = motor_torque / spool_radius",
        bounds=(0.001, 100.0),
    ),
    _spec(
        "tendon_shortening_limit",
        "how far a tendon may be commanded below its zero length (m)",
        bounds=(1e-4, 1.0),
    ),
    _spec(
        "tendon_lengthening_limit",
        "how far a tendon may be commanded above its zero length (m)",
        bounds=(1e-4, 1.0),
    ),
    _spec(
        "backbone_shortening_limit",
        "how far the mean of the driven tendons' lengths may be below its zero (m)",
        bounds=(1e-4, 1.0),
    ),
    _spec(
        "backbone_lengthening_limit",
        "how far the mean of the driven tendons' lengths may be above its zero (m)",
        bounds=(1e-4, 1.0),
    ),
    _spec(
        "command_speed_factor",
        "rate limit: a spool moves at most this x max_speed x the stamp interval between two commands",
        bounds=(1.0, 100.0),
    ),
    _spec(
        "step_hysteresis",
        "a spool's step target moves only once its commanded angle is more than 0.5 + this many microsteps "
        "from it (0: plain rounding)",
        bounds=(0.0, 0.99),
    ),
    _spec(
        "command_watchdog",
        "no accepted command for this long (s, node clock) while active: hold the motors, release the source",
        bounds=(0.01, 60.0),
    ),
)
RUNTIME = (
    _spec("command_timeout", "commands older than this are refused as stale (s)", bounds=(0.001, 60.0)),
    _spec("ack_age_warn", "diagnostics WARN when the last reply is older (s)", bounds=(0.001, 60.0)),
)
SPECS = (*STARTUP, *CONFIGURE, *RUNTIME)
STARTUP_NAMES = frozenset(spec.name for spec in STARTUP)
CONFIGURE_NAMES = frozenset(spec.name for spec in CONFIGURE)
PER_MOTOR = ("motor_directions", "zero_offset_steps", "zero_lengths")


def _one_entry_per_motor(values) -> str | None:
    motors = len(values["motor_tendons"])
    wrong = [
        f"{name} has {len(values[name])} entries but motor_tendons has {motors}: one per motor"
        for name in PER_MOTOR
        if len(values[name]) != motors
    ]
    return "; ".join(wrong) or None


#: What must hold between them (the mapping, the connection settings and the envelope check the rest when
#: they are built: build_mapping, build_settings, build_envelope).
RULES = (
    ordered("travel_min", "travel_max", unit="rad"),
    # configure's handshake waits reply_timeout for each HELLO until handshake_timeout: room for one at least
    ordered("reply_timeout", "handshake_timeout", unit="s"),
    _one_entry_per_motor,
)


def build_mapping(values: dict) -> MotorMapping:
    return MotorMapping(
        motor_tendons=tuple(values["motor_tendons"]),
        spool_radius=values["spool_radius"],
        microsteps_per_rev=values["microsteps_per_rev"],
        directions=tuple(values["motor_directions"]),
        zero_offset_steps=tuple(values["zero_offset_steps"]),
        zero_lengths=tuple(values["zero_lengths"]),
        zero_tension=values["zero_tension"],
        tendon_compliance=values["tendon_compliance"],
        travel_min=values["travel_min"],
        travel_max=values["travel_max"],
        max_speed=values["max_speed"],
        max_acceleration=values["max_acceleration"],
        names=MOTOR_NAMES[: len(values["motor_tendons"])],
    )


def build_envelope(values: dict) -> CommandEnvelope:
    return CommandEnvelope(
        max_tension=values["motor_torque"] / values["spool_radius"],
        tendon_shortening=values["tendon_shortening_limit"],
        tendon_lengthening=values["tendon_lengthening_limit"],
        backbone_shortening=values["backbone_shortening_limit"],
        backbone_lengthening=values["backbone_lengthening_limit"],
    )


def build_settings(values: dict) -> ConnectionSettings:
    if not values["port"]:
        raise ValueError("port is empty; expected a serial device path such as /dev/serial/by-id/...")
    return ConnectionSettings(
        port=values["port"],
        baud_rate=values["baud_rate"],
        reply_timeout=values["reply_timeout"],
        max_retries=values["max_retries"],
        handshake_timeout=values["handshake_timeout"],
        reconnect_period=values["reconnect_period"],
        status_period=values["status_period"],
        heartbeat_period=values["heartbeat_period"],
        restore_positions_after_reset=values["restore_positions_after_reset"],
        status_clock=values["status_clock"],
    )


class DriverNode(LifecycleNode):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        defaults = installed_defaults()
        # The mapping's defaults are the wrist description's (its statics for the zero lengths: once, here);
        # an override (params file, -p) still wins, and is named below.
        wrist_config = declare_specs(
            self, [spec for spec in STARTUP if spec.name == "wrist_config"], defaults
        )
        self.described = DescribedMapping.load(wrist_config["wrist_config"])
        # A change is refused by when its parameters are read (_may_change), checked whole (SPECS, RULES) and
        # built (_build) before it is kept: the [configure] ones take effect at the next configure.
        self.parameters = declare(
            self,
            SPECS,
            {**defaults, **self.described.values},
            rules=RULES,
            build=self._build,
            guard=self._may_change,
        )
        self._build(dict(self.parameters))  # a bad YAML or override fails here, naming the field

        self.lifecycle_state = "unconfigured"
        self.connection: DeviceConnection | None = None
        self.mapping: MotorMapping | None = None
        self.configure_error = ""
        self._boot_record: BootRecord | None = None  # the device boot a previous configure knew
        self.commands = CommandCounters()
        # Command supervision (wrist_driver.supervision), set up at configure; times on the node clock.
        self.envelope = build_envelope(self.parameters)
        self.rate_limiter = RateLimiter(
            self.parameters["max_speed"] * self.parameters["command_speed_factor"]
        )
        self.step_targets: StepHysteresis | None = None  # at configure, with the mapping
        self.arbiter = SourceArbiter(self.parameters["command_watchdog"])
        self.watchdog = CommandWatchdog(self.parameters["command_watchdog"])
        self._watchdog_timer = None
        self._last_command_wall: float | None = None  # steady time of the last accepted command
        self._second_source: tuple[str, float] | None = None  # (name, steady time) of the last refused
        self._publisher_names: dict[str, str] = {}  # gid text -> "/namespace/node"
        self.clock_watch = ClockWatch()  # is sim time moving (steady clock)?
        self.commander = CommanderWatch()  # who commanded last, and is it still in the graph?
        self._peer_faults = (False, False)  # (clock stopped, commander gone) at the last look
        self._io_thread: threading.Thread | None = None
        self._io_stop = threading.Event()
        self._published_status_time: float | None = None
        self._status_timer = None  # node clock, status_period: polls (status_clock node) or republishing
        self._motion_lead = (
            MOTION_LEAD_MS / 1000
        )  # s; the firmware's own, from its handshake, once configured
        self.configure_failures = 0
        self._autostart_log = RetryLog(AUTOSTART_LOG_INTERVAL)
        self._autostarting = False
        self._change_state_unchecked = self._service_change_state.callback
        self._service_change_state.callback = self._on_change_state

        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.motor_state_pub = self.create_lifecycle_publisher(JointState, MOTOR_STATE_TOPIC, 10)
        # The same status through the transmission: the cable each driven tendon's spool holds in (the
        # controller's state estimator). Before motor_state, which the simulated rig's lockstep waits for.
        self.tendon_state_pub = self.create_lifecycle_publisher(JointState, TENDON_STATE_TOPIC, 10)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        self.command_subscription = self.create_subscription(
            TendonCommand, COMMAND_TOPIC, self._on_command, 10
        )
        # The resolved name (namespace, remapping): what the graph is asked about, and what logs name.
        self.command_topic = self.command_subscription.topic_name
        mark(self.command_subscription)  # PublisherAwareExecutor hands the callback each publisher's gid
        zero = self.create_service(Trigger, ZERO_SERVICE, self._on_zero)
        # /diagnostics on the steady clock: it must go on when a simulated /clock stops (or never starts).
        self.create_timer(self.parameters["diagnostics_period"], self._publish_diagnostics, clock=steady)
        # The peers on the steady clock too: a stopped /clock stops the node clock with it.
        self.create_timer(PEER_WATCH_PERIOD, self._watch_peers, clock=steady)
        if self.parameters["autostart"]:
            # Retried on the wall clock until the device answers: under the simulated rig the port appears
            # only once wrist_sim is up, and sim time does not run before its first /clock.
            self._autostart_timer = self.create_timer(
                self.parameters["reconnect_period"], self._autostart, clock=steady
            )
            waits_for = (
                f"autostart: configuring (retried every {self.parameters['reconnect_period']} s until the device "
                "answers), then activating"
            )
        else:
            name = self.get_fully_qualified_name()
            waits_for = (
                "unconfigured, waiting for a lifecycle transition: configure, then activate "
                f"(ros2 lifecycle set {name} configure, or {name}/change_state)"
            )
        self.get_logger().info(
            f"stepper driver for {self.parameters['port']} at {self.parameters['baud_rate']} Bd: commands on "
            f"{self.command_topic}, motor state on {self.motor_state_pub.topic_name}, diagnostics on "
            f"{self.diagnostics_pub.topic_name}, zero at {zero.service_name}; {waits_for}"
        )
        self.get_logger().info(self.described.start_line(self.parameters))
        for line in self.described.warnings(self.parameters):
            self.get_logger().warning(line)

    # -- lifecycle ------------------------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        try:
            mapping, settings = build_mapping(self.parameters), build_settings(self.parameters)
            envelope = build_envelope(self.parameters)
            # Built here, so that a setting they refuse fails the configure with its reason.
            rate_limiter = RateLimiter(mapping.max_speed * self.parameters["command_speed_factor"])
            step_targets = StepHysteresis(mapping, self.parameters["step_hysteresis"])
            connection = DeviceConnection(
                settings,
                mapping,
                log=self.get_logger().info,
                warn=self.get_logger().warning,
                previous_boot=self._boot_record,
                on_status=self._publish_polled_status,
            )
            hello = connection.connect()
        except (DeviceConnectionError, ValueError) as error:
            self.configure_error = str(error)
            self.configure_failures += 1
            if not self._autostarting:  # autostart logs its own retries, throttled
                self.get_logger().error(f"configure failed: {error}")
            return TransitionCallbackReturn.FAILURE
        self.get_logger().info(
            f"firmware {hello.firmware_version_text} (protocol {hello.protocol_version}, boot "
            f"{hello.boot_id_text}), {hello.motor_count} motors, {hello.microsteps_per_rev} microsteps/rev, "
            f"watchdog {hello.watchdog_ms} ms, motion lead {hello.motion_lead_ms} ms; commands within "
            f"{envelope.describe()}, {mapping.max_speed} rad/s, command watchdog "
            f"{self.parameters['command_watchdog']} s"
        )
        self.mapping, self.connection, self.configure_error = mapping, connection, ""
        self._motion_lead = hello.motion_lead_ms / 1000
        timeout = self.parameters["command_watchdog"]
        self.envelope = envelope
        self.rate_limiter, self.step_targets = rate_limiter, step_targets
        self.arbiter, self.watchdog = SourceArbiter(timeout), CommandWatchdog(timeout)
        # On the node clock, as the commands' stamps: a sim paused in lockstep trips nothing.
        self._watchdog_timer = self.create_timer(timeout / 4, self._check_command_watchdog)
        # On the node clock too. Under sim time a timer created at a /clock instant with the clock's own
        # period fires once at every /clock, its now() that instant (rcl skips periods it missed, and the
        # lockstep publishes the next /clock only once this one's motor state came): one poll per step.
        node_polls = settings.status_clock == "node"
        self._status_timer = self.create_timer(
            settings.status_period, self._request_status if node_polls else self._publish_motor_state
        )
        self._io_stop.clear()
        self._io_thread = threading.Thread(target=self._io_loop, name="wrist-driver-io", daemon=True)
        self._io_thread.start()
        self.lifecycle_state = "inactive"
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        try:
            self.connection.set_enabled(True)
        except DeviceConnectionError as error:
            self.get_logger().error(f"activate failed: {error}")
            return TransitionCallbackReturn.FAILURE
        self._restart_supervision()
        self.lifecycle_state = "active"
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.lifecycle_state = "inactive"
        self._restart_supervision()
        try:
            self.connection.set_enabled(False)
        except DeviceConnectionError as error:
            # The motors are off either way: the firmware watchdog disables them once we stop talking.
            self.get_logger().warning(f"disable not confirmed: {error}")
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._close()
        self.lifecycle_state = "unconfigured"
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._close()
        self.lifecycle_state = "finalized"
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._close()
        self.lifecycle_state = "unconfigured"
        return TransitionCallbackReturn.SUCCESS

    def _on_change_state(self, request, response):
        """/change_state: refuse a transition the current state does not have, instead of crashing.

        rclpy's own handler raises RCLError ("Transition is not registered") out of the executor for those,
        which kills the node and leaves the caller without an answer; valid requests go to it unchanged.
        """
        state = self._state_machine.current_state[1]
        allowed = {
            label: transition_id for transition_id, label, *_ in self._state_machine.available_transitions
        }
        requested = request.transition.label or self._transition_label(request.transition.id)
        valid = (
            request.transition.label in allowed
            if request.transition.label
            else request.transition.id in allowed.values()
        )
        if not valid:
            self.get_logger().error(
                f"lifecycle transition '{requested}' refused: {NODE_NAME} is {state}; allowed from {state}: "
                f"{', '.join(sorted(allowed)) or 'none'}"
            )
            response.success = False
            return response
        try:
            return self._change_state_unchecked(request, response)
        except _rclpy.RCLError as error:  # the state machine changed under us: refuse, stay up
            self.get_logger().error(f"lifecycle transition '{requested}' failed in {state}: {error}")
            response.success = False
            return response

    def _transition_label(self, transition_id: int) -> str:
        for known_id, label, *_ in self._state_machine.transition_graph:
            if known_id == transition_id:
                return label
        return f"id {transition_id}"

    def _autostart(self) -> None:
        if self.lifecycle_state != "unconfigured":
            self._autostart_timer.cancel()  # configured by hand meanwhile: autostart has nothing left to do
            return
        self._autostarting = True
        try:
            configured = self.trigger_configure() == TransitionCallbackReturn.SUCCESS
        finally:
            self._autostarting = False
        if configured:
            self._autostart_timer.cancel()
            failures = self._autostart_log.succeeded()
            if failures:
                self.get_logger().info(f"autostart: configured after {failures} failed attempts")
            self.trigger_activate()
            return
        line = self._autostart_log.failed(self.configure_error, time.monotonic())
        if line is not None:
            self.get_logger().warning(
                f"autostart: configure failed: {line}; retrying every {self.parameters['reconnect_period']} s "
                f"(logged at most every {AUTOSTART_LOG_INTERVAL:.0f} s; /diagnostics has the latest reason)"
            )

    def _reset_step_targets(self) -> None:
        if self.step_targets is not None:
            self.step_targets.reset()

    def _restart_supervision(self) -> None:
        """A new stream of commands: no source, no watchdog armed, no rate reference, no commander to miss."""
        self.arbiter.release()
        self.watchdog.disarm()
        self.rate_limiter.reset()
        self._reset_step_targets()
        self.commander.forget()

    def _close(self) -> None:
        for timer in (self._watchdog_timer, self._status_timer):
            if timer is not None:
                with contextlib.suppress(*SHUTDOWN_ERRORS):  # closing after SIGINT shut the context down
                    self.destroy_timer(timer)
        self._watchdog_timer = self._status_timer = None
        self._restart_supervision()
        self._io_stop.set()
        if self.connection is not None:
            self._boot_record = self.connection.boot_record() or self._boot_record
            self.connection.close()  # disables the motors first; a reconnect under way gives up
        if self._io_thread is not None:
            self._io_thread.join(timeout=5.0)
            self._io_thread = None
        self.connection = None

    def _io_loop(self) -> None:
        connection = self.connection
        while not self._io_stop.is_set():
            idle = connection.service()
            connection.wait_for_work(min(idle, 0.02))

    # -- parameters -----------------------------------------------------------------------------
    def _may_change(self, names: frozenset[str]) -> str | None:
        """Why parameters ``names`` cannot change now (by when the driver reads them), or None."""
        for name in sorted(names):
            if name in STARTUP_NAMES:
                return f"{name} is read once at start-up; restart the node"
            if name in CONFIGURE_NAMES and self.lifecycle_state not in ("unconfigured", "finalized"):
                return (
                    f"{name} is read at configure; the driver is {self.lifecycle_state}: deactivate and "
                    "cleanup first"
                )
        return None

    @staticmethod
    def _build(values: dict) -> dict:
        """``values`` if a mapping, connection settings and an envelope can be made of them (ValueError)."""
        try:
            build_mapping(values)
            build_settings(values)
            build_envelope(values)
        except TypeError as error:
            raise ValueError(str(error)) from None
        return values

    # -- callbacks ------------------------------------------------------------------------------
    def _on_command(self, message: TendonCommand, info: dict | None = None) -> None:
        """One TendonCommand, with its message info (``publisher_gid`` from PublisherAwareExecutor)."""
        self.commands.received += 1
        if self.lifecycle_state != "active" or self.connection is None:
            self._refuse("inactive", f"{self.command_topic} refused: driver is {self.lifecycle_state}")
            return
        now_ns = self.get_clock().now().nanoseconds
        source = self._source_of(info)
        if source is None:
            count = self.command_subscription.get_publisher_count()
            self._refuse_second_source(
                "an unidentified publisher",
                f"{count} publishers are matched and {taker().problem or 'this rclpy passes no publisher gid'}: "
                "which one sent it is unknown, so none commands",
            )
            return
        if not self.arbiter.admit(source, now_ns * 1e-9):
            self._refuse_second_source(
                self._publisher_name(source),
                f"{self._publisher_name(self.arbiter.active)} commands (one source at a time; released after "
                f"{self.watchdog.timeout:g} s without its commands)",
            )
            return
        stamp_ns = message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec
        age = None if stamp_ns == 0 else (now_ns - stamp_ns) * 1e-9
        decision = decide(
            list(message.names),
            list(message.tensions),
            list(message.lengths),
            age,
            self.mapping,
            self.parameters["command_timeout"],
            length_rates=list(message.length_rates),
            tension_rates=list(message.tension_rates),
            lead=self._motion_lead,
            envelope=self.envelope,
        )
        if not decision.accepted:
            self._refuse(
                decision.category, f"{self.command_topic} refused ({decision.category}): {decision.reason}"
            )
            return
        snapshot = self.connection.snapshot()
        if snapshot.state != ConnectionState.CONNECTED:
            self._refuse("disconnected", f"{self.command_topic} refused: device disconnected, reconnecting")
            return
        if not snapshot.positions_known:
            self._refuse("positions_unknown", f"{self.command_topic} refused: {snapshot.positions_problem}")
            return
        limit = self.rate_limiter.limit(decision.angles, stamp_ns * 1e-9)
        targets = self.step_targets.fine_targets(limit.angles, decision.velocities)
        self.connection.submit_fine_motion(list(targets), list(decision.velocities))
        self.commands.accepted += 1
        self.commands.fastest = max(self.commands.fastest, limit.speed)
        resumed = self.watchdog.fed(now_ns * 1e-9)
        self._last_command_wall = time.monotonic()
        self.commander.commanded(source, source != ONLY_PUBLISHER, self._last_command_wall)
        if resumed is not None:
            self.get_logger().info(f"commands resumed after {resumed:.3f} s without one: the hold ends")
        if limit.limited:
            self.commands.rate_limited += 1
            names = ", ".join(self.mapping.names[i] for i in limit.limited)
            self.get_logger().warning(
                f"{self.command_topic}: {names} asked to move at {limit.speed:.2f} rad/s from the previous command, "
                f"beyond {self.rate_limiter.max_speed:g} rad/s (command_speed_factor x max_speed): moved only "
                "as far as that allows (counted as rate_limited)",
                throttle_duration_sec=1.0,
            )
        if decision.limited:
            self.commands.feedforward_limited += 1
            self.get_logger().warning(
                f"{self.command_topic}: the velocity of {', '.join(decision.limited)} exceeds max_speed "
                f"{self.mapping.max_speed} rad/s; limited to it (counted as feedforward_limited)",
                throttle_duration_sec=1.0,
            )

    def _source_of(self, info: dict | None) -> str | None:
        """The publishing source of a command: its gid; with no gid, the only publisher, or None (unknown)."""
        gid = (info or {}).get("publisher_gid")
        if gid is not None:
            return gid_text(gid)
        return ONLY_PUBLISHER if self.command_subscription.get_publisher_count() <= 1 else None

    def _publisher_name(self, source: str | None) -> str:
        """A source as people know it: the node that owns the publisher, and its gid."""
        if source is None:
            return "nobody"
        if source not in self._publisher_names:
            for endpoint in self.get_publishers_info_by_topic(self.command_topic):
                node = f"{endpoint.node_namespace.rstrip('/')}/{endpoint.node_name}"
                self._publisher_names[gid_text(endpoint.endpoint_gid)] = node
        node = self._publisher_names.get(source)
        return f"{node} (publisher gid {source})" if node else f"publisher gid {source}"

    def _refuse_second_source(self, name: str, why: str) -> None:
        reason = f"{self.command_topic} from {name} refused: {why}"
        self.commands.refused["second_source"] += 1
        self.commands.last_refusal = reason
        self._second_source = (name, time.monotonic())
        self.get_logger().error(reason, throttle_duration_sec=1.0)

    def _check_command_watchdog(self) -> None:
        """On the node clock: no accepted command for command_watchdog while active → hold where they are."""
        if self.lifecycle_state != "active" or self.connection is None:
            return
        now = self.get_clock().now().nanoseconds * 1e-9
        if not self.watchdog.check(now):
            return
        self.arbiter.release()
        self.rate_limiter.reset()
        self._reset_step_targets()
        snapshot = self.connection.snapshot()
        if (
            snapshot.state == ConnectionState.CONNECTED
            and snapshot.status is not None
            and snapshot.positions_known
        ):
            positions = list(snapshot.status.positions)
            # The last positions read (at most a status period old): a motor still moving comes back to them.
            self.connection.submit_motion(positions, [0] * len(positions))
            held = f"at steps {positions}"
        else:
            held = "nothing sent: the motors are off (device disconnected or positions unknown)"
        self.get_logger().warning(
            f"no command for {self.watchdog.silence(now):.3f} s (command_watchdog {self.watchdog.timeout:g} s): "
            f"holding the motors where they are ({held}); the commanding source is released"
        )

    def _on_zero(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if self.connection is None:
            response.success, response.message = False, f"cannot zero: driver is {self.lifecycle_state}"
            return response
        try:
            self.connection.zero(list(self.mapping.zero_offset_steps))
        except DeviceConnectionError as error:
            response.success, response.message = False, str(error)
            return response
        self.rate_limiter.reset()  # the counts changed under the last command's targets
        self._reset_step_targets()
        response.success, response.message = True, f"zeroed at steps {list(self.mapping.zero_offset_steps)}"
        self.get_logger().info(response.message)
        return response

    def _refuse(self, category: str, reason: str) -> None:
        self.commands.refused[category] += 1
        self.commands.last_refusal = reason
        self.get_logger().warning(reason, throttle_duration_sec=1.0)

    def _publish_motor_state(self) -> None:
        """status_clock wall, on the node-clock timer: the newest reply of the I/O thread's own polls."""
        if self.connection is None or self.lifecycle_state != "active":
            return
        snapshot = self.connection.snapshot()
        status = snapshot.status
        if status is None or snapshot.status_time == self._published_status_time:
            return
        self._published_status_time = snapshot.status_time
        self._publish_status(self.get_clock().now().nanoseconds, status)

    def _request_status(self) -> None:
        """status_clock node, on the node-clock timer: one STATUS poll, its reply to be stamped with now."""
        connection = self.connection
        if connection is None or self.lifecycle_state != "active":
            return
        connection.request_status(self.get_clock().now().nanoseconds)

    def _publish_polled_status(self, stamp_ns: int, status: Status) -> None:
        """status_clock node, on the I/O thread: the reply to the poll asked for at node time stamp_ns."""
        if self.lifecycle_state == "active" and self.mapping is not None:
            self._publish_status(stamp_ns, status)

    def _publish_status(self, stamp_ns: int, status: Status) -> None:
        mapping = self.mapping
        tendons = JointState(name=[f"tendon_{i}" for i in mapping.motor_tendons])
        tendons.header.stamp.sec, tendons.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        tendons.position = [float(s) for s in mapping.reeled_in(status.positions)]
        tendons.velocity = [float(v) for v in mapping.reeling_rates(status.velocities)]
        self._publish(self.tendon_state_pub, tendons)
        message = JointState(name=list(self.mapping.names))
        message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        message.position = [float(a) for a in self.mapping.shaft_angles(status.positions)]
        message.velocity = [float(a) for a in self.mapping.shaft_angles(status.velocities)]
        self._publish(self.motor_state_pub, message)

    def _watch_peers(self) -> None:
        """On the steady clock: has sim time stopped, has the commanding node gone? Report it at once."""
        wall = time.monotonic()
        self._observe_clock(wall)
        faults = (
            clock_stopped(self.clock_watch.stalled_for(wall), self.clock_watch.started),
            self._commander_gone(wall),
        )
        previous, self._peer_faults = self._peer_faults, faults
        if faults == previous:
            return
        if any(now and not before for now, before in zip(faults, previous, strict=True)):
            # Not at the next period: a dead peer shows within 1 s whatever diagnostics_period is.
            report = self._publish_diagnostics()
            if report.level == Level.ERROR:
                self.get_logger().error(f"/diagnostics ERROR: {report.message}")
        if previous[0] and not faults[0]:
            self.get_logger().info("sim time runs again")
        if previous[1] and not faults[1]:
            self.get_logger().info(
                f"commanded again, by {self._publisher_name(self.commander.source)}"
                if self.commander.source
                else "no commander to miss any more"
            )

    def _observe_clock(self, wall: float) -> None:
        if self.get_clock().ros_time_is_active:
            self.clock_watch.observe(self.get_clock().now().nanoseconds, wall)
        else:
            self.clock_watch.reset()  # on system time: it runs by itself

    def _commander_gone(self, wall: float) -> bool:
        if self.lifecycle_state != "active":
            return False
        return self.commander.gone(
            self.command_subscription.get_publisher_count(),
            lambda: [gid_text(e.endpoint_gid) for e in self.get_publishers_info_by_topic(self.command_topic)],
            wall,
        )

    def _publish_diagnostics(self) -> Report:
        snapshot = self.connection.snapshot() if self.connection is not None else None
        wall = time.monotonic()
        report = driver_report(
            self.lifecycle_state,
            snapshot,
            self.commands,
            wall,
            self.parameters["ack_age_warn"],
            self.configure_error,
            self.configure_failures,
            self._supervision(wall),
            [*self._polling(), *self.described.diagnostic_values(self.parameters)],
        )
        status = DiagnosticStatus(
            level=bytes([int(report.level)]),
            name=f"{self.get_name()}: stepper serial link",
            message=report.message,
            hardware_id=self.parameters["port"],
            values=[KeyValue(key=key, value=value) for key, value in report.values],
        )
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self._publish(self.diagnostics_pub, array)
        return report

    def _polling(self) -> list[tuple[str, str]]:
        """How /wrist/motor_state is paced (the configured connection's, else the parameters'): the
        simulated rig reads these to know whether to wait for a motor state at each /clock."""
        if self.connection is not None:
            clock, period = self.connection.settings.status_clock, self.connection.settings.status_period
        else:
            clock, period = self.parameters["status_clock"], self.parameters["status_period"]
        return [("status_clock", clock), ("status_period_s", f"{period:g}")]

    def _supervision(self, wall: float) -> Supervision:
        """The command supervision's state for /diagnostics; ``wall`` is the steady time now."""
        now_ns = self.get_clock().now().nanoseconds
        self._observe_clock(wall)
        on_sim_time = self.clock_watch.clock_ns is not None
        second = self._second_source
        if second is not None and wall - second[1] > SECOND_SOURCE_WINDOW:
            second = self._second_source = None
        taken = taker()
        identity = (
            "publisher gid" if taken.available else f"none ({taken.problem}): only a sole publisher commands"
        )
        return Supervision(
            envelope=f"{self.envelope.describe()}; spool speed {self.rate_limiter.max_speed:g} rad/s between commands",
            source=self._publisher_name(self.arbiter.active) if self.arbiter.active else "",
            # Who commands the driver: publishers matched to its command topic (wrist_sim waits for one).
            publishers=self.command_subscription.get_publisher_count(),
            sources_seen=len(self.arbiter.seen),
            identity=identity,
            second_source=second[0] if second else "",
            watchdog_timeout=self.watchdog.timeout,
            holding_for=self.watchdog.silence(now_ns * 1e-9) if self.watchdog.holding else None,
            holds=self.watchdog.holds,
            last_command_age=self.watchdog.silence(now_ns * 1e-9),
            last_command_wall_age=None if self._last_command_wall is None else wall - self._last_command_wall,
            clock_stalled_for=self.clock_watch.stalled_for(wall),
            clock_time=now_ns * 1e-9 if on_sim_time else None,
            clock_publishers=self.count_publishers(CLOCK_TOPIC) if on_sim_time else None,
            command_topic=self.command_topic,
            commander=self._publisher_name(self.commander.source) if self.commander.source else "",
            commander_gone=self._commander_gone(wall),
        )

    def _publish(self, publisher, message) -> None:
        """Publish, unless the context was shut down under this callback (then there is nobody to tell)."""
        try:
            publisher.publish(message)
        except SHUTDOWN_ERRORS:
            if self.context.ok():
                raise


def main(args=None) -> None:
    rclpy.init(args=args)
    node = None
    # Before the node: a SIGINT while the node is built is then a stop, not a half-made executor whose
    # finaliser prints a traceback (seen: "Executor.__del__ ... no attribute '_sigint_gc'").
    executor = PublisherAwareExecutor()  # the commands' publisher gids (wrist_driver.publisher_gid)
    try:
        try:
            node = DriverNode()
        except ValueError as error:  # a wrist_config or a parameter that makes no mapping: say why, exit 1
            rclpy.logging.get_logger(NODE_NAME).fatal(f"cannot start: {error}")
            raise SystemExit(1) from None
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():
            raise
        # A callback in flight when SIGINT/SIGTERM shut the context down: stopping, not failing. Seen: rclpy's
        # RCLError/InvalidHandle from a service answer, and a TypeError from deserialize_message when the
        # KeyboardInterrupt landed inside it (publisher_gid's take).
    finally:
        if node is not None:
            node._close()
            node.destroy_node()
        executor.shutdown(timeout_sec=1.0)
        if rclpy.ok():
            rclpy.try_shutdown()


if __name__ == "__main__":
    main()
