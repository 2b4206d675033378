"""wrist_control controller_node: closes the loop from wrist/joint_states to wrist/tendon_command.

Every name is relative (``~/`` for its own services), so ``--ros-args -r __ns:=/left`` moves the whole wrist:
in the root namespace they are /wrist/joint_states, /wrist/tendon_command, /diagnostics...
"""

from __future__ import annotations

import numpy as np
import rclpy
from builtin_interfaces.msg import Time as TimeMsg
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType, JumpThreshold
from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool
from trajectory_msgs.msg import JointTrajectory

from wrist_control.loop import ControlLoop
from wrist_control.reference import ReferenceError, SampledReference
from wrist_control.report import controller_report
from wrist_control.settings import RULES, SPECS
from wrist_control.trajectories import JOINT_NAMES
from wrist_interfaces.msg import ControllerState, ModelEstimate, StateEstimate, TendonCommand
from wrist_parameters.ros import declare, package_defaults


class ControllerNode(Node):
    def __init__(self) -> None:
        super().__init__("wrist_controller")
        from wrist_model.wrist import WristModel

        # A change is checked whole (the specs, RULES, then check_law), then swapped in by the loop itself:
        # ControlLoop.configure builds the new law first and raises before it changes anything.
        self.parameters = declare(
            self,
            SPECS,
            package_defaults("wrist_control", "wrist_controller", SPECS),
            rules=RULES,
            build=self.check_law,
            apply=lambda candidate: self.loop.configure(candidate["mode"], candidate),
        )
        self.model = WristModel.from_yaml(self.parameters["wrist_config"] or None)
        self.loop = ControlLoop(self.model, self.parameters["mode"], self.check_law(dict(self.parameters)))
        self.tendon_names = [self.model.tendons[i].name for i in self.model.motor_tendons]
        self.counters = {
            "references_accepted": 0,
            "references_refused": 0,
            "references_superseded": 0,  # accepted, then replaced by a newer one before their end
            "references_lost": 0,  # reported lost by the middleware (never reached this node)
            "joint_states_refused": 0,
            "tendon_states_refused": 0,
        }
        self.last_problem = ""
        self.last_result = None
        self.feedback_stamp = None  # builtin_interfaces/Time of the latest joint state

        # 1000 deep (10 s at 100 Hz): a reliable recorder that lags on a loaded machine loses no sample.
        self.command_publisher = self.create_publisher(TendonCommand, "wrist/tendon_command", 1000)
        self.state_publisher = self.create_publisher(ControllerState, "wrist/controller_state", 1000)
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        self.estimate_publisher = self.create_publisher(ModelEstimate, "~/model_estimate", 10)
        self.state_estimate_publisher = self.create_publisher(StateEstimate, "wrist/state_estimate", 1000)
        feedback = self.create_subscription(JointState, "wrist/joint_states", self.on_joint_state, 10)
        self.create_subscription(JointState, "wrist/motor_state", self.on_motor_state, 10)
        # The spools' reeled-in cable per driven tendon (the driver's): the estimator's proprioception.
        self.create_subscription(JointState, "wrist/tendon_state", self.on_tendon_state, 10)
        # Keep all: a burst of references is counted one by one (a KEEP_LAST queue overwrote the excess of a
        # 200-reference burst unseen, and the middleware reported none of it lost); a reliable publisher that
        # outruns the node is held back instead.
        references = self.create_subscription(
            JointTrajectory,
            "wrist/reference",
            self.on_reference,
            QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE),
            event_callbacks=SubscriptionEventCallbacks(message_lost=self.on_references_lost),
        )
        self.create_service(SetBool, "~/hold", self.on_hold)
        self.create_timer(1.0 / self.parameters["rate"], self.on_control_timer)
        # On the steady clock: under use_sim_time a stopped /clock must still show on /diagnostics.
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.last_tick_steady: float | None = None
        self.create_timer(0.5, self.publish_diagnostics, clock=self.steady)  # 2 Hz: a stop shows within 1 s
        self.ticks = 0
        # Sim time restarted (backwards) or skipped ahead (forwards by more than a second): start over.
        self.jump_handle = self.get_clock().create_jump_callback(
            JumpThreshold(min_forward=Duration(seconds=1.0), min_backward=Duration(nanoseconds=-1)),
            post_callback=self.on_time_jump,
        )
        clock = "sim time (/clock)" if self.get_parameter("use_sim_time").value else "the wall clock"
        estimator = (
            f"fused with {self.resolve_topic_name('wrist/tendon_state')}"
            if self.loop.estimator is not None
            else "as measured (estimator off)"
        )
        self.get_logger().info(
            f"{self.loop.mode} at {self.parameters['rate']:g} Hz on {clock}; joint states {estimator}; "
            f"waiting for {feedback.topic_name} "
            f"(then holding the first measured pose) and a {references.topic_name}; commanding on "
            f"{self.command_publisher.topic_name}"
        )

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_time_jump(self, jump) -> None:
        if jump.delta.nanoseconds > 0 and not self.loop.last_time:
            return  # the first /clock: time starts, nothing was running on the old one
        self.loop.restart()
        self.feedback_stamp = None
        self.counters["time_jumps"] = self.counters.get("time_jumps", 0) + 1
        self.get_logger().warn(
            f"the clock jumped by {jump.delta.nanoseconds * 1e-9:+.3f} s: reference, hold and integrals dropped; "
            "holding the next measured pose until a new /wrist/reference"
        )

    def check_law(self, candidate: dict) -> dict:
        """``candidate`` if the wrist's motors can give its tensions, else ValueError naming both sides."""
        motors = self.model.config["motors"]
        stall = float(motors["max_torque"]) / float(motors["spool_radius"])
        if candidate["max_tension"] > stall:
            wrist = candidate["wrist_config"] or "wrist_model's config/wrist.yaml"
            raise ValueError(
                f"max_tension ({candidate['max_tension']} N) must be at most the stall tension of the motors "
                f"of wrist_config ({wrist}: motors.max_torque / motors.spool_radius = {stall:.2f} N); the driver "
                "refuses every command beyond it"
            )
        return candidate

    def refuse(self, counter: str, reason: str) -> None:
        self.counters[counter] += 1
        self.last_problem = reason
        if counter == "joint_states_refused":  # a bad stream at the feedback rate: log it once a second
            self.get_logger().error(f"{reason} ({self.counters[counter]} refused)", throttle_duration_sec=1.0)
        else:
            self.get_logger().error(reason)

    def on_joint_state(self, message: JointState) -> None:
        try:
            index = [list(message.name).index(j) for j in JOINT_NAMES]
        except ValueError:
            return self.refuse(
                "joint_states_refused",
                f"/wrist/joint_states: need joints {list(JOINT_NAMES)}, got {list(message.name)}",
            )
        if len(message.position) != len(message.name) or len(message.velocity) not in (0, len(message.name)):
            return self.refuse(
                "joint_states_refused",
                "/wrist/joint_states: position (and velocity, if given) must have one value per name",
            )
        angles = np.array([message.position[i] for i in index])
        rates = np.array([message.velocity[i] for i in index]) if len(message.velocity) else np.zeros(2)
        if not (np.all(np.isfinite(angles)) and np.all(np.isfinite(rates))):
            return self.refuse(
                "joint_states_refused", "/wrist/joint_states: positions and velocities must be finite"
            )
        stamp = message.header.stamp.sec + message.header.stamp.nanosec * 1e-9
        header_stamp = message.header.stamp
        if not stamp > 0.0:
            stamp, header_stamp = self.now(), self.get_clock().now().to_msg()
        # Received, whether fused or refused by the estimator's gate (counted there, on /diagnostics and
        # wrist/state_estimate): the simulated rig checks from it that the newest joint state arrived in time.
        self.feedback_stamp = header_stamp
        self.loop.update_feedback(stamp, angles, rates)

    def on_motor_state(self, message: JointState) -> None:
        self.loop.update_actuation(self.now())

    def on_tendon_state(self, message: JointState) -> None:
        if self.loop.estimator is None:
            return
        try:
            index = [list(message.name).index(name) for name in self.tendon_names]
        except ValueError:
            return self.refuse(
                "tendon_states_refused",
                f"/wrist/tendon_state: need tendons {self.tendon_names}, got {list(message.name)}",
            )
        if len(message.position) != len(message.name):
            return self.refuse(
                "tendon_states_refused", "/wrist/tendon_state: position must have one value per name"
            )
        reeled_in = np.array([message.position[i] for i in index])
        if not np.all(np.isfinite(reeled_in)):
            return self.refuse("tendon_states_refused", "/wrist/tendon_state: positions must be finite")
        stamp = message.header.stamp.sec + message.header.stamp.nanosec * 1e-9
        if not stamp > 0.0:
            return self.refuse("tendon_states_refused", "/wrist/tendon_state: the header stamp must be set")
        self.loop.update_actuation(stamp, reeled_in)

    def on_reference(self, message: JointTrajectory) -> None:
        stamp = message.header.stamp.sec + message.header.stamp.nanosec * 1e-9
        now = self.now()  # one instant: a zero stamp starts the trajectory exactly where its move starts
        try:
            reference = SampledReference(
                message.joint_names,
                [p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in message.points],
                [p.positions for p in message.points],
                [p.velocities for p in message.points],
                [p.accelerations for p in message.points],
                start_time=stamp if stamp > 0.0 else now,
            )
        except ReferenceError as error:
            return self.refuse("references_refused", f"/wrist/reference refused: {error}")
        previous = self.loop.reference
        if previous is not None and previous.end_time > now:
            self.counters["references_superseded"] += 1
        # From the current desired state to the first point over its time_from_start (joint_trajectory_controller).
        self.loop.set_reference(reference, now)
        self.counters["references_accepted"] += 1
        moves = self.loop.reference is not reference  # a start state prepended, see reference.py
        self.get_logger().info(
            f"following a reference of {len(message.points)} points, "
            f"{reference.end_time - reference.start_time:.2f} s"
            f"{' from the current desired state' if moves else ''} "
            f"({self.counters['references_accepted']} accepted, {self.counters['references_superseded']} "
            "superseded so far)",
            throttle_duration_sec=1.0,
        )

    def on_references_lost(self, status) -> None:
        self.counters["references_lost"] += int(status.total_count_change)
        self.last_problem = f"/wrist/reference: {status.total_count} references lost by the middleware"
        self.get_logger().error(self.last_problem, throttle_duration_sec=1.0)

    def on_hold(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        response.message = self.loop.hold(request.data, self.now())
        response.success = True
        return response

    def on_control_timer(self) -> None:
        self.last_tick_steady = self.steady.now().nanoseconds * 1e-9
        now = self.get_clock().now()
        result = self.loop.step(now.nanoseconds * 1e-9)
        self.last_result = result
        stamp = now.to_msg()
        if result.output is not None:
            command = TendonCommand(
                names=self.tendon_names,
                tensions=result.output.tensions.tolist(),
                lengths=result.output.lengths.tolist(),
                length_rates=result.output.length_rates.tolist(),
                tension_rates=result.output.tension_rates.tolist(),
            )
            command.header.stamp = stamp
            command.header.frame_id = "wrist_base"
            self.command_publisher.publish(command)
        # The state goes out at every tick, commanding or not (the simulated rig's lockstep waits for it).
        state = ControllerState(mode=result.mode, joint_names=list(JOINT_NAMES))
        state.header.stamp = stamp
        state.header.frame_id = "wrist_base"
        if result.measured is not None and self.feedback_stamp is not None:
            state.feedback_stamp = self.feedback_stamp
        fused_motor_time = self.loop.fused_motor_time
        if result.estimate is not None and fused_motor_time is not None:
            state.motor_state_stamp = _time_msg(fused_motor_time)
        if result.desired is not None:
            desired = result.desired
            state.desired_positions = desired[0].tolist()
            state.desired_velocities = desired[1].tolist()
            state.desired_accelerations = desired[2].tolist()
        if result.measured is not None:
            measured = result.measured
            state.measured_positions = measured[0].tolist()
            state.measured_velocities = measured[1].tolist()
            if result.desired is not None:
                state.position_errors = (result.desired[0] - measured[0]).tolist()
                state.velocity_errors = (result.desired[1] - measured[1]).tolist()
        if result.output is not None:
            state.generalized_forces = result.output.generalized_force.tolist()
            state.tendon_names = self.tendon_names
            state.tensions = result.output.tensions.tolist()
        self.state_publisher.publish(state)
        if self.loop.estimator is not None:
            self.publish_state_estimate(result, stamp)
        # From the control step itself, not a timer of its own: which step an estimate follows is then fixed.
        if self.ticks % 10 == 0:
            self.publish_estimate(stamp)
        self.ticks += 1

    def adaptation(self):
        return getattr(self.loop.controller, "adaptation", None)

    def publish_estimate(self, stamp) -> None:
        """The adaptation's estimate after the control step stamped ``stamp`` (every 10th tick)."""
        adaptation = self.adaptation()
        message = ModelEstimate(spring_rate_scale=1.0, payload_mass=0.0, active=adaptation is not None)
        if adaptation is not None:
            estimate = adaptation.estimate
            message.spring_rate_scale = estimate.spring_rate_scale
            message.payload_mass = estimate.payload_mass
            message.covariance = estimate.covariance.reshape(-1).tolist()
            message.samples = estimate.samples
        message.header.stamp = stamp
        message.header.frame_id = "wrist_base"
        self.estimate_publisher.publish(message)

    def publish_state_estimate(self, result, stamp) -> None:
        """The joint state this step used, with its covariance (the estimator's, or none yet)."""
        message = StateEstimate(joint_names=list(JOINT_NAMES), source="none")
        message.header.stamp = stamp
        message.header.frame_id = "wrist_base"
        estimate = result.estimate
        if estimate is not None:
            message.positions = result.measured[0].tolist()
            message.velocities = result.measured[1].tolist()
            message.covariance = estimate.covariance.reshape(-1).tolist()
            message.proprioception_bias = estimate.bias.tolist()
            message.source = estimate.source
        counters = self.loop.estimator.counters
        message.camera_updates = counters.camera_updates
        message.motor_updates = counters.motor_updates
        message.camera_rejected = counters.camera_rejected
        if self.feedback_stamp is not None:
            message.camera_stamp = self.feedback_stamp
        if self.loop.fused_motor_time is not None:
            message.motor_state_stamp = _time_msg(self.loop.fused_motor_time)
        self.state_estimate_publisher.publish(message)

    def publish_diagnostics(self) -> None:
        stalled_for = None
        if self.last_tick_steady is not None:
            stalled_for = self.steady.now().nanoseconds * 1e-9 - self.last_tick_steady
        report = controller_report(
            self.last_result,
            self.loop.mode,
            self.counters,
            stalled_for=stalled_for,
            adaptation=self.adaptation(),
            estimator=self.loop.estimator,
            last_problem=self.last_problem,
        )
        status = DiagnosticStatus(
            level=bytes([report.level]),
            name="wrist_controller: loop",
            hardware_id="wrist_control",
            message=report.message,
            values=[KeyValue(key=key, value=value) for key, value in report.values],
        )
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_publisher.publish(array)


def _time_msg(seconds: float) -> TimeMsg:
    """builtin_interfaces/Time of a stamp that came as seconds (whole nanoseconds, rounded back)."""
    sec, nanosec = divmod(round(seconds * 1e9), 1_000_000_000)
    return TimeMsg(sec=sec, nanosec=nanosec)


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    node = None
    # Before the node (a SIGINT while the node is built is then a stop, not a half-made executor).
    executor = SingleThreadedExecutor()
    try:
        try:
            node = ControllerNode()
        except ValueError as error:  # a parameter or a wrist_config it cannot start with: say why, exit 1
            rclpy.logging.get_logger("wrist_controller").fatal(f"cannot start: {error}")
            raise SystemExit(1) from None
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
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
