"""wrist_sim sim_node: the simulated rig: the Arduino emulated on a pty, the camera rendered, and /clock.

With ``lockstep`` (the default) /clock advances only when the nodes in the loop have handled what the rig
gave them (wrist_sim.lockstep has the cycle): the tracker each frame, the controller each tick, the driver
each command and each /clock's motor state. The tracker's joint states (on tracker_joint_states) are
relayed to /wrist/joint_states at their release time. The loop's delays are the sim parameters
camera_latency, tracking_latency and command_latency, in sim time, so a run gives the same numbers on a
quiet or a busy machine and at any real_time_factor. Without lockstep the rig free-runs on its pacing
alone (nothing in it waits).

Services  ~/pause (std_srvs/SetBool): true stops /clock at the next step boundary (answered "pausing" until
          it has, then "paused at <sec>.<nanosec> s"), false lets it run; start_paused holds it at 0.
"""

from __future__ import annotations

import sys
import threading
import time
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_srvs.srv import SetBool

from aruco_tracker.camera_info import camera_info_fields
from aruco_tracker.image_conversion import array_to_image
from wrist_interfaces.msg import ArucoMarkers, ControllerState
from wrist_model.description import JOINT_NAMES
from wrist_parameters.ros import declare, package_defaults
from wrist_sim.lockstep import NS, LockstepMonitor, LoopTiming, MotorStateLockstep, Schedule, driver_said
from wrist_sim.parameters import RULES, SPECS, plant_mismatch
from wrist_sim.report import HARDWARE_ID, NAME, LockstepStatus, RigStatus, rig_report
from wrist_sim.rig import PortInUseError, RigConfig, SimulatedRig
from wrist_sim.sim_clock import SimClock

RECORDED = 2000  # history depth of the streams a recorder keeps (about 15 s of the rig's output)


@dataclass
class Frame:
    """An exposed camera frame on its way: rendered on the camera worker, published, released."""

    release_step: int
    stamp: int  # ns, the exposure
    rendering: Future
    published: bool = False


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _stamp(nanoseconds: int):
    from builtin_interfaces.msg import Time

    return Time(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


class SimNode(Node):
    def __init__(self) -> None:
        super().__init__("wrist_sim")
        # Only the pacing and the lockstep's deadlines change at run time (the rest is read-only): checked
        # whole against the specs and RULES, then applied at once (apply_pacing).
        self.parameters = p = declare(
            self,
            SPECS,
            package_defaults("wrist_sim", "wrist_sim", SPECS),
            rules=RULES,
            apply=self.apply_pacing,
        )
        self.timing = LoopTiming(
            step=p["step"],
            camera_rate=p["camera_rate"],
            camera_latency=p["camera_latency"],
            tracking_latency=p["tracking_latency"],
            command_latency=p["command_latency"],
            control_period=p["control_period"],
            clock_period=p["clock_period"],
        )
        self.rig = SimulatedRig(
            RigConfig(
                dt=p["step"],
                camera_rate=p["camera_rate"],
                link_path=p["link_path"],
                wrist_config=p["wrist_config"] or None,
                layout_path=p["layout"] or None,
                mismatch=plant_mismatch(p),
                noise_sigma=p["noise_sigma"],
                seed=p["seed"],
                firmware_watchdog=p["firmware_watchdog"],
                command_latency=p["command_latency"],
                payload_mass=p["payload_mass"],
            )
        ).start()
        self.schedule = Schedule(self.timing)
        self.camera = ThreadPoolExecutor(max_workers=1, thread_name_prefix="wrist-sim-camera")
        self.clock_state = SimClock(step=p["step"], real_time_factor=p["real_time_factor"])
        self.monitor = LockstepMonitor(
            timeout=p["lockstep_timeout"],
            resend_period=p["resend_period"],
            log_error=lambda message: self.get_logger().error(message),
        )
        self.rig.emulator.on_frames = self.monitor.notify
        self.camera_info = CameraInfo(**camera_info_fields(self.rig.renderer.camera))
        self.camera_info.header.frame_id = self.rig.renderer.camera.frame_id or "camera_optical_frame"

        self.clock_publisher = self.create_publisher(ClockMsg, "/clock", 10)
        self.image_publisher = self.create_publisher(Image, "camera/image_raw", qos_profile_sensor_data)
        self.info_publisher = self.create_publisher(CameraInfo, "camera/camera_info", qos_profile_sensor_data)
        # Deep histories: a reliable recorder that lags (a loaded machine) still gets every sample.
        self.truth_publisher = self.create_publisher(JointState, "sim/ground_truth", RECORDED)
        self.joint_state_publisher = self.create_publisher(JointState, "wrist/joint_states", RECORDED)
        self.tendons_publisher = self.create_publisher(JointState, "sim/tendons", RECORDED)
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, "diagnostics", 10)

        # Acknowledgements of the loop, received on the executor's threads, read by the rig's thread.
        self._acknowledged_frames: set[int] = set()  # image stamps (ns) the tracker has handled
        # tick (ns) -> (commanded, feedback ns, motor state ns: the stamps of what that tick used)
        self._controller_states: dict[int, tuple[bool, int, int]] = {}
        self._latest_joint_state = 0  # stamp (ns) of the newest /wrist/joint_states seen
        self.feedback_races = 0  # ticks that did not use the newest joint state released before them
        # The driver's /wrist/motor_state at every /clock, and the controller's use of it (lockstep step 3).
        self.motor_states = MotorStateLockstep(self.timing.clock_period)
        # The tracker's joint states come in on tracker_joint_states (the sim graph remaps the tracker's
        # output there) and go out on /wrist/joint_states at their release time: the tracker works on a
        # frame while the loop runs, and the controller sees its result exactly when the latency says.
        # Subscribed first: the executor serves ready subscriptions in creation order, and the tracker
        # publishes a frame's joint state before its markers.
        self._tracked: dict[int, JointState] = {}  # image stamp (ns) -> the tracker's joint state
        self.create_subscription(JointState, p["tracker_joint_states"], self.on_tracked, 50)
        self.create_subscription(ArucoMarkers, "aruco/markers", self.on_markers, 50)
        self.create_subscription(
            ControllerState,
            "wrist/controller_state",
            self.on_controller_state,
            50,
        )
        self.create_subscription(JointState, "wrist/motor_state", self.on_motor_state, 50)
        self._states_lock = threading.Lock()
        self._frame_lock = threading.Lock()
        self._driver_command_publishers = 0  # from the driver's /diagnostics
        self._driver_polls: tuple[str, float | None] | None = None  # (status_clock, status_period_s) said
        self.create_subscription(DiagnosticArray, "diagnostics", self.on_diagnostics, 10)
        self._pause_requested = p["start_paused"]
        self._paused = threading.Event()
        self._resume = threading.Event()
        self.create_service(SetBool, "~/pause", self.on_pause)
        # Diagnostics pace with the wall: a stopped /clock must still show.
        self.create_timer(
            p["diagnostics_period"],
            self.publish_diagnostics,
            clock=Clock(clock_type=ClockType.STEADY_TIME),
        )
        self.failure = ""
        self.phase = "starting"
        self._stop = threading.Event()
        self._loop = threading.Thread(target=self.run, name="wrist-sim-rig", daemon=True)
        self._loop.start()
        loop = (
            "lockstep with the tracker, the controller and the driver"
            if p["lockstep"]
            else "free-running (no lockstep)"
        )
        self.get_logger().info(
            f"simulated rig on {self.rig.port}, {loop}; real_time_factor {p['real_time_factor']:g}; "
            f"latencies camera {self.timing.camera_latency:g} s + tracking {self.timing.tracking_latency:g} s, "
            f"command {self.timing.command_latency:g} s; waiting for the driver to enable the motors"
        )

    # -- parameters and services ----------------------------------------------------------------------
    def apply_pacing(self, candidate: dict) -> None:
        """Put an accepted batch in force (startup_timeout is read at each wait of the start)."""
        if candidate["real_time_factor"] != self.clock_state.real_time_factor:
            self.clock_state.real_time_factor = candidate["real_time_factor"]
            self.clock_state.restart_pacing()
        # Read by the rig's thread at each wait: plain attribute stores, each one whole.
        self.monitor.timeout = candidate["lockstep_timeout"]
        self.monitor.resend_period = candidate["resend_period"]

    def on_pause(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        """Pause (true) or run (false). A pause takes effect at the next step boundary: until it has, the
        answer is "pausing"; call again (it is idempotent) until it says "paused at <sec>.<nanosec> s"."""
        response.success = True
        if not request.data:
            self._pause_requested = False
            self._resume.set()
            response.message = "running"
            return response
        self._resume.clear()
        self._pause_requested = True
        if self._paused.is_set():
            ns = self.rig.time_ns
            response.message = f"paused at {ns // 1_000_000_000}.{ns % 1_000_000_000:09d} s"
        else:
            response.message = f"pausing ({self.phase})"
        return response

    # -- acknowledgements ----------------------------------------------------------------------------
    def on_markers(self, message: ArucoMarkers) -> None:
        self._acknowledged_frames.add(_ns(message.header.stamp))
        self.monitor.notify()

    def on_tracked(self, message: JointState) -> None:
        self._tracked[_ns(message.header.stamp)] = message

    def on_controller_state(self, message: ControllerState) -> None:
        with self._states_lock:
            self._controller_states[_ns(message.header.stamp)] = (
                len(message.tensions) > 0,
                _ns(message.feedback_stamp),
                _ns(message.motor_state_stamp),
            )
        self.monitor.notify()

    def on_motor_state(self, message: JointState) -> None:
        self.motor_states.received(_ns(message.header.stamp))
        self.monitor.notify()

    def _publishers_of(self, topic: str, fallback: str) -> str:
        topic = self.resolve_topic_name(topic)
        names = sorted({info.node_name for info in self.get_publishers_info_by_topic(topic)})
        return ", ".join(names) or f"{fallback} (no publisher on {topic})"

    # -- the rig's loop ------------------------------------------------------------------------------
    def run(self) -> None:
        try:
            if self.parameters["lockstep"]:
                self.wait_for_the_loop()
            self.phase = "running"
            self.loop()
        except Exception as error:  # the rig's thread must not die silently: say why, on /diagnostics too
            if rclpy.ok(context=self.context) and not self._stop.is_set():
                self.failure = f"{type(error).__name__}: {error}"
                self.get_logger().error(f"the simulated rig stopped: {self.failure}")

    def wait_for_the_loop(self) -> None:
        """Hold the clock at 0 until the driver has enabled the motors and the tracker and controller are up."""
        emulator = self.rig.emulator
        checks = (
            ("driver", "enable the motors of the emulated Arduino", lambda: emulator.enabled, None),
            (
                "tracker",
                "subscribe to /camera/image_raw",
                lambda: self.image_publisher.get_subscription_count() > 0,
                "aruco/markers",
            ),
            (
                "controller",
                "publish /wrist/controller_state and /wrist/tendon_command, subscribe to /clock",
                lambda: (
                    self.count_publishers(self.resolve_topic_name("wrist/controller_state")) > 0
                    and self.count_publishers(self.resolve_topic_name("wrist/tendon_command")) > 0
                    and self.clock_publisher.get_subscription_count() > 0
                ),
                "wrist/controller_state",
            ),
            ("driver", "subscribe to /wrist/tendon_command", self._driver_subscribed, None),
            (
                "driver",
                "match the controller's /wrist/tendon_command (command_publishers on its /diagnostics)",
                lambda: self._driver_command_publishers > 0,
                None,
            ),
            (
                "controller",
                "be matched to /clock and /wrist/joint_states",
                lambda: (
                    self._matched_all(self.clock_publisher) and self._matched_all(self.joint_state_publisher)
                ),
                None,
            ),
        )
        for role, what, done, topic in checks:
            while not self._stop.is_set():
                who = (lambda t=topic, r=role: self._publishers_of(t, r)) if topic else None
                timeout = self.parameters["startup_timeout"]
                if self.monitor.wait(role, what, done, resend=self.publish_clock, timeout=timeout, who=who):
                    break
        # The rig sees every endpoint; give the others a moment to finish discovering each other too (a
        # command sent before the driver matched the controller would be lost).
        settle = time.monotonic() + self.parameters["discovery_settle"]
        while not self._stop.is_set() and time.monotonic() < settle:
            self.publish_clock()
            self._stop.wait(0.05)
        self.publish_clock()

    def on_diagnostics(self, message: DiagnosticArray) -> None:
        for status in message.status:
            if status.name.endswith(": stepper serial link"):
                publishers, status_clock, period = driver_said({kv.key: kv.value for kv in status.values})
                self._driver_command_publishers = publishers
                self._note_driver_polls(status_clock, period)

    def _note_driver_polls(self, status_clock: str, period: float | None) -> None:
        """How the driver says it polls STATUS decides whether the rig waits for its motor states."""
        said = (status_clock, period)
        if said == self._driver_polls:
            return
        self._driver_polls = said
        problem = self.motor_states.driver_polls(*said)
        if problem:
            self.get_logger().warning(f"lockstep: /wrist/motor_state is not waited for: {problem}")
        else:
            self.get_logger().info(
                f"lockstep: the driver polls STATUS at every /clock ({said[1]:g} s of its node clock): the rig "
                "waits for each /wrist/motor_state"
            )

    def _matched_all(self, publisher) -> bool:
        """Every node that subscribes to the publisher's topic (as the rig sees the graph) is matched to it."""
        subscribers = len(self.get_subscriptions_info_by_topic(publisher.topic_name))
        return subscribers > 0 and publisher.get_subscription_count() >= subscribers

    def _driver_subscribed(self) -> bool:
        """The node that publishes /wrist/motor_state (the driver) subscribes to /wrist/tendon_command."""
        drivers = {
            (i.node_namespace, i.node_name) for i in self.get_publishers_info_by_topic("wrist/motor_state")
        }
        return any(
            (i.node_namespace, i.node_name) in drivers
            for i in self.get_subscriptions_info_by_topic("wrist/tendon_command")
        )

    def publish_clock(self) -> None:
        self.clock_publisher.publish(ClockMsg(clock=_stamp(self.rig.time_ns)))

    def loop(self) -> None:
        lockstep = self.parameters["lockstep"]
        monitor, rig, schedule = self.monitor, self.rig, self.schedule
        releases: deque[Frame] = deque()  # the exposed frames, oldest first
        commands_expected = rig.emulator.targets_received
        watchdog_ms = self.rig.device_config.watchdog_ms
        margin_ms = 2 * self.timing.step * 1000.0
        self.clock_state.restart_pacing()
        k = rig.steps
        while not self._stop.is_set() and rclpy.ok(context=self.context):
            t_ns = rig.time_ns
            exposed = schedule.exposure_due(k)
            if exposed:
                # Rendered on a worker while the loop goes on (one worker, in order: the noise stays seeded
                # frame by frame), published as soon as it is ready and every earlier frame was handled.
                rendering = self.camera.submit(self.frame, rig.camera_pose(), t_ns)
                releases.append(Frame(schedule.release_step(k), t_ns, rendering))
            if exposed or schedule.clock_due(k):
                self.publish_truth(t_ns)
            self.publish_ready_frames(releases)
            while releases and releases[0].release_step <= k:
                frame = releases.popleft()
                image = frame.rendering.result()
                if not frame.published:
                    self.publish_frame(image)
                if lockstep:
                    monitor.wait(
                        "tracker",
                        f"its /aruco/markers for the frame stamped {frame.stamp * 1e-9:.3f} s",
                        lambda s=frame.stamp: s in self._acknowledged_frames,
                        resend=lambda i=image: self.publish_frame(i),
                        who=lambda: self._publishers_of("aruco/markers", "aruco_tracker"),
                    )
                    self._acknowledged_frames.discard(frame.stamp)
                tracked = self._tracked.pop(frame.stamp, None)
                if tracked is not None:  # none when the tracker did not find both bodies in the frame
                    self.joint_state_publisher.publish(tracked)
                    self._latest_joint_state = frame.stamp
                self.publish_ready_frames(releases)
            newest_feedback = self._latest_joint_state  # the tracker published it before acknowledging
            clock_due = schedule.clock_due(k)
            if clock_due:
                # As /clock goes out: a device enabled only after it may have missed this step's poll, and the
                # motor state the controller's tick must have used is the one the rig had by now.
                enabled_at_clock = rig.emulator.enabled
                confirmed_motor_state = self.motor_states.confirmed_ns
                self.publish_clock()
            if lockstep and schedule.tick_due(k):
                acknowledged = monitor.wait(
                    "controller",
                    f"its /wrist/controller_state stamped {t_ns * 1e-9:.3f} s (its tick at that sim time)",
                    lambda t=t_ns: t in self._controller_states,
                    resend=self.publish_clock,
                    who=lambda: self._publishers_of("wrist/controller_state", "wrist_controller"),
                )
                with self._states_lock:
                    commanded, used, used_motor_state = self._controller_states.pop(t_ns, (False, 0, 0))
                    for stale in [s for s in self._controller_states if s < t_ns]:
                        del self._controller_states[stale]
                if acknowledged and used < newest_feedback:
                    self.feedback_races += 1
                    self.get_logger().error(
                        f"lockstep: the controller's tick at {t_ns * 1e-9:.3f} s used the joint state stamped "
                        f"{used * 1e-9:.3f} s, not the newest ({newest_feedback * 1e-9:.3f} s): it reached the "
                        f"controller after /clock did; this run is not reproducible ({self.feedback_races} so far)",
                        throttle_duration_sec=5.0,
                    )
                race = (
                    self.motor_states.check_tick(t_ns, used_motor_state, confirmed_motor_state)
                    if acknowledged
                    else None
                )
                if race:
                    self.get_logger().error(race, throttle_duration_sec=5.0)
                # A driver that disabled the motors (deactivated, or lost the link) forwards nothing: no wait.
                if acknowledged and commanded and rig.emulator.enabled:
                    commands_expected += 1
                    reached = monitor.wait(
                        "driver",
                        f"the command stamped {t_ns * 1e-9:.3f} s to reach the emulated Arduino "
                        "(refused? see the driver's /diagnostics)",
                        lambda n=commands_expected: rig.emulator.targets_received >= n,
                        who=lambda: self._publishers_of("wrist/motor_state", "wrist_driver"),
                    )
                    if not reached:  # refused or lost: named in the error; wait for the next one only
                        commands_expected = rig.emulator.targets_received
                commands_expected = max(commands_expected, rig.emulator.targets_received)
            if lockstep and clock_due:
                self.wait_for_motor_state(t_ns, enabled_at_clock)
            if lockstep and rig.emulator.enabled:
                next_ms = (t_ns + self.timing.step_ns) * 1e-6
                if next_ms - rig.emulator.last_frame_ms > watchdog_ms - margin_ms:
                    last = rig.emulator.last_frame_ms
                    monitor.wait(
                        "driver",
                        "any frame (heartbeat, status poll or command) before the firmware watchdog expires",
                        lambda ms=last: rig.emulator.last_frame_ms != ms or not rig.emulator.enabled,
                        who=lambda: self._publishers_of("wrist/motor_state", "wrist_driver"),
                    )
            self.hold_while_paused()
            self._stop.wait(self.clock_state.wall_delay())
            rig.step()
            self.clock_state.advance()
            k += 1

    def wait_for_motor_state(self, t_ns: int, enabled_at_clock: bool) -> None:
        """Hold the rig at t_ns until the driver's motor state stamped t_ns came (lockstep step 3)."""
        emulator = self.rig.emulator
        got = self.motor_states.at_clock(
            self.monitor,
            t_ns,
            enabled_at_clock,
            lambda: emulator.enabled,
            resend=self.publish_clock,  # should /clock t_ns have been lost on the way to the driver
            who=lambda: self._publishers_of("wrist/motor_state", "wrist_driver"),
        )
        if got is False and emulator.enabled and not self.monitor.stopped:
            served = emulator.last_status_time
            asked = served is not None and round(served * NS) == t_ns
            self.get_logger().error(
                f"lockstep: no /wrist/motor_state stamped {t_ns / NS:.3f} s: the emulated Arduino "
                + (
                    "answered a STATUS at that sim time, but the driver published no motor state for it"
                    if asked
                    else "got no STATUS request at that sim time (is the driver's status_clock node?)"
                )
                + "; the rig waits for the driver's motor states again once one arrives"
            )

    def publish_ready_frames(self, releases: deque[Frame]) -> None:
        """Publish the rendered frames in order, each only once the one before it was handled: a frame lost
        on the way (sensor-data QoS) is sent again before any later one, so the tracker sees them in order."""
        for index, frame in enumerate(releases):
            if frame.published:
                continue
            if index > 0 and releases[index - 1].stamp not in self._acknowledged_frames:
                return
            if not frame.rendering.done():
                return
            self.publish_frame(frame.rendering.result())
            frame.published = True

    def hold_while_paused(self) -> None:
        if not self._pause_requested:
            return
        self.phase = "paused"
        self._paused.set()
        while self._pause_requested and not self._stop.is_set():
            self._resume.wait(0.1)
        self._paused.clear()
        self.phase = "running"
        self.clock_state.restart_pacing()

    # -- outputs -------------------------------------------------------------------------------------
    def frame(self, pose, t_ns: int) -> Image:
        """The camera image of the plant's true pose exposed at t_ns (stamped with it)."""
        fields = array_to_image(self.rig.render(pose), "mono8")
        image = Image(
            height=fields.height,
            width=fields.width,
            encoding=fields.encoding,
            is_bigendian=fields.is_bigendian,
            step=fields.step,
            data=fields.data,
        )
        image.header.stamp = _stamp(t_ns)
        image.header.frame_id = self.camera_info.header.frame_id
        return image

    def publish_frame(self, image: Image) -> None:
        if not rclpy.ok(context=self.context):
            return
        with self._frame_lock:  # the camera worker and the loop's resends share camera_info
            self.camera_info.header.stamp = image.header.stamp
            self.info_publisher.publish(self.camera_info)
            self.image_publisher.publish(image)

    def publish_truth(self, t_ns: int) -> None:
        angles, rates = self.rig.true_angles()
        truth = JointState(name=list(JOINT_NAMES), position=angles.tolist(), velocity=rates.tolist())
        truth.header.stamp = _stamp(t_ns)
        truth.header.frame_id = "wrist_base"
        self.truth_publisher.publish(truth)
        names, tensions, reeled = self.rig.tendon_state()
        tendons = JointState(name=names, position=reeled.tolist(), effort=tensions.tolist())
        tendons.header = truth.header
        self.tendons_publisher.publish(tendons)

    def publish_diagnostics(self) -> None:
        """The rig's status (wrist_sim.report computes it) as a DiagnosticArray stamped with sim time."""
        emulator = self.rig.emulator
        angles, _ = self.rig.true_angles()
        rig = RigStatus(
            sim_time=self.rig.time,
            phase=self.phase,
            lockstep=self.parameters["lockstep"],
            real_time_factor=self.clock_state.real_time_factor,
            port=self.rig.port,
            failure=self.failure,
            handshaken=emulator.handshaken,
            motors_enabled=emulator.enabled,
            watchdog_trips=emulator.watchdog_trips,
            targets_received=emulator.targets_received,
            status_replies=emulator.status_replies,
            motor_steps=emulator.shaft_steps,
            motor_velocities=emulator.velocities,
            true_angles=angles,
        )
        lockstep = LockstepStatus.of(self.monitor, self.motor_states, self.feedback_races, time.monotonic())
        report = rig_report(rig, lockstep)
        status = DiagnosticStatus(
            level=bytes([int(report.level)]),
            name=NAME,
            hardware_id=HARDWARE_ID,
            message=report.message,
            values=[KeyValue(key=key, value=value) for key, value in report.values],
        )
        array = DiagnosticArray(status=[status])
        array.header.stamp = _stamp(self.rig.time_ns)
        if rclpy.ok(context=self.context):
            self.diagnostics_publisher.publish(array)

    def destroy_node(self) -> None:
        self._stop.set()
        self.monitor.stop()
        self._loop.join(timeout=5.0)
        self.camera.shutdown(wait=True, cancel_futures=True)
        self.rig.stop()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    node = None
    # Single-threaded: rclpy's multi-threaded executor spins on the GIL and starves the rig's threads.
    executor = SingleThreadedExecutor()
    failed = False
    try:
        try:
            node = SimNode()
        except ValueError as error:  # parameters it cannot start with (RULES, the loop's timing): say why
            rclpy.logging.get_logger("wrist_sim").fatal(f"cannot start: {error}")
            raise SystemExit(1) from None
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except PortInUseError as error:  # a stop with its reason, not a traceback
        rclpy.logging.get_logger("wrist_sim").fatal(str(error))
        failed = True
    except RuntimeError:
        # Stopped mid-callback: rclpy raises from a handle the shutdown already invalidated (seen:
        # "Unable to convert call argument" in take_message). After a shutdown that is a stop, not a failure.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        executor.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown()
    if failed:
        sys.exit(1)
