"""ROS 2 shell of the wrist model: the GVS model as services, the wrist's shape as RViz markers.

Services   /wrist_model/compute_dynamics (wrist_interfaces/ComputeDynamics): q, q̇, tensions -> M, C, K, D, B,
           F, tendon lengths, tip pose; /wrist_model/compute_statics (wrist_interfaces/ComputeStatics):
           tensions, payload -> q, tip pose, wrist angles, tendon lengths. Bad requests get success=false and
           a message (wrist_model.service): malformed ones, ones outside the wrist's physical domain
           (service.RequestLimits: tensions up to the stall tension, payload up to twice the design payload,
           configurations whose disc rims neither touch nor gape), results that are not finite or leave that
           domain, statics over their time budget. They are counted in /diagnostics.
           Both services take a deep request queue (SERVICE_QUEUE_DEPTH; rclpy's default keeps only the last
           10 and silently drops the rest of a burst) and run in their own callback groups on a
           multi-threaded executor, so a long statics solve blocks neither dynamics, markers nor diagnostics.
Publishes  /wrist_model/markers (visualization_msgs/MarkerArray: discs, backbone, tendons of the last
           computed configuration), /diagnostics (diagnostic_msgs/DiagnosticArray).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, Pose
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from visualization_msgs.msg import Marker, MarkerArray

from wrist_interfaces.msg import Matrix
from wrist_interfaces.srv import ComputeDynamics, ComputeStatics
from wrist_model import compiled
from wrist_model.se3 import log_so3
from wrist_model.service import ModelService, RequestLimits
from wrist_model.wrist import WristModel
from wrist_parameters.ros import declare, package_defaults
from wrist_parameters.specs import ParameterSpec

NODE_NAME = "wrist_model"
# Requests a service keeps queued (and responses it keeps until delivered): a burst of this many concurrent
# calls is answered in full; rclpy's default service QoS keeps the last 10 and drops the rest silently.
SERVICE_QUEUE_DEPTH = 1000
SERVICE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=SERVICE_QUEUE_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


def _base_frame_named(values) -> str | None:
    return None if str(values["base_frame"]).strip() else "base_frame must be a non-empty frame id"


SPECS = (
    ParameterSpec(
        "wrist_config", "wrist description YAML; empty = the package's config/wrist.yaml", kind="string"
    ),
    ParameterSpec("base_frame", "frame_id of the markers (the centre of disc 1)", kind="string"),
    ParameterSpec("markers_period", "/wrist_model/markers period (s)", minimum=0.02, maximum=10.0),
    ParameterSpec("diagnostics_period", "/diagnostics period (s)", minimum=0.05, maximum=1.0),
    ParameterSpec("statics_tolerance", "statics residual tolerance (relative)", minimum=1e-14, maximum=1e-3),
    ParameterSpec(
        "statics_time_budget",
        "wall time (s) a statics request may take; beyond it the answer is a failure saying how far it got",
        minimum=0.001,
        maximum=10.0,
    ),
    ParameterSpec(
        "max_tension",
        "largest tendon tension (N) a request may carry; 0 = the motors' stall tension of the wrist "
        "description (motors.max_torque / motors.spool_radius)",
        minimum=0.0,
        maximum=10000.0,
    ),
    ParameterSpec(
        "max_payload_mass",
        "largest statics payload (kg); 0 = twice the wrist description's hand.max_payload",
        minimum=0.0,
        maximum=1000.0,
    ),
)
#: What must hold between them; max_tension against wrist_config's motors is checked with the model loaded
#: (ModelNode._build).
RULES = (_base_frame_named,)
LIMIT_PARAMETERS = ("statics_time_budget", "max_tension", "max_payload_mass")


def tension_problem(model: WristModel, values: Mapping) -> str | None:
    """Why ``values["max_tension"]`` (0 = derived) does not fit the motors of ``model``'s description, or None:
    a bound at or below the pretension refuses the tensions every tendon rests at, one above the stall
    tension admits tensions no motor can pull."""
    limit = values["max_tension"]
    if limit == 0.0:
        return None
    motors = model.config["motors"]
    pretension = float(motors["pretension"])
    stall = float(motors["max_torque"]) / float(motors["spool_radius"])
    if pretension < limit <= stall:
        return None
    wrist = values["wrist_config"] or "wrist_model's config/wrist.yaml"
    return (
        f"max_tension ({limit} N) must be above the pretension ({pretension:g} N, motors.pretension) and at "
        f"most the stall tension ({stall:.2f} N, motors.max_torque / motors.spool_radius) of wrist_config "
        f"({wrist}); 0 = the stall tension"
    )


def matrix_msg(array: np.ndarray) -> Matrix:
    """A row-major wrist_interfaces/Matrix."""
    array = np.atleast_2d(np.asarray(array, dtype=float))
    return Matrix(rows=array.shape[0], cols=array.shape[1], data=array.ravel().tolist())


def pose_msg(g: np.ndarray) -> Pose:
    """geometry_msgs/Pose of a 4×4 transform (quaternion from the rotation vector)."""
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in g[:3, 3])
    omega = log_so3(g[:3, :3])
    angle = float(np.linalg.norm(omega))
    axis = omega / angle if angle > 1e-12 else np.zeros(3)
    pose.orientation.w = float(np.cos(angle / 2))
    pose.orientation.x, pose.orientation.y, pose.orientation.z = (float(v) for v in axis * np.sin(angle / 2))
    return pose


class ModelNode(Node):
    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        self.service_core: ModelService | None = None
        # A change is checked whole (SPECS, RULES), then built (the model reloaded if wrist_config changed,
        # the request limits derived), and only then swapped in (_apply).
        self.parameters = declare(
            self,
            SPECS,
            package_defaults("wrist_model", NODE_NAME, SPECS),
            rules=RULES,
            build=self._build,
            apply=self._apply,
        )
        values, model, limits = self._build(dict(self.parameters))
        self.service_core = ModelService(model, values["statics_tolerance"], limits)
        # dynamics and the markers (the dynamics model) / statics (its own model) / the rest (default group)
        self.dynamics_group = MutuallyExclusiveCallbackGroup()
        self.statics_group = MutuallyExclusiveCallbackGroup()
        self.create_service(
            ComputeDynamics,
            "~/compute_dynamics",
            self._compute_dynamics,
            qos_profile=SERVICE_QOS,
            callback_group=self.dynamics_group,
        )
        self.create_service(
            ComputeStatics,
            "~/compute_statics",
            self._compute_statics,
            qos_profile=SERVICE_QOS,
            callback_group=self.statics_group,
        )
        self.markers_publisher = self.create_publisher(MarkerArray, "~/markers", 10)
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        self.markers_timer = self._markers_timer(self.parameters["markers_period"])
        self.diagnostics_timer = self.create_timer(
            self.parameters["diagnostics_period"], self._publish_diagnostics
        )
        self._markers_withheld = False
        limits = self.service_core.limits
        self.get_logger().info(
            f"wrist model ready: {model.n_dof} DOF, 5 tendons, numerics {compiled.describe()}; requests "
            f"refused beyond {limits.max_tension:.4g} N, {limits.max_payload_mass:.4g} kg, statics budget "
            f"{limits.statics_time_budget:.3g} s"
        )

    @staticmethod
    def _load_model(path: str) -> WristModel:
        return WristModel.from_yaml(path or None)

    @staticmethod
    def _limits(model: WristModel, values: dict) -> RequestLimits:
        """The request limits of ``model``, with the parameters that are set (0 = derived) in place."""
        return RequestLimits.from_wrist(model, **{k: (v if v > 0.0 else None) for k, v in values.items()})

    def _markers_timer(self, period: float):
        return self.create_timer(float(period), self._publish_markers, callback_group=self.dynamics_group)

    def _build(self, values: dict) -> tuple[dict, WristModel, RequestLimits]:
        """The model (the one in use unless wrist_config changed) and request limits ``values`` make; a
        ValueError names what is wrong."""
        core = self.service_core
        if core is not None and values["wrist_config"] == self.parameters["wrist_config"]:
            model = core.model
        else:
            try:
                model = self._load_model(values["wrist_config"])
            except (ValueError, OSError) as error:
                raise ValueError(f"wrist_config: {error}") from None
        try:
            problem = tension_problem(model, values)
            limits = self._limits(model, {name: values[name] for name in LIMIT_PARAMETERS})
        except (ValueError, KeyError) as error:
            raise ValueError(f"request limits: {error}") from None
        if problem:
            raise ValueError(problem)
        return values, model, limits

    def _apply(self, built: tuple[dict, WristModel, RequestLimits]) -> None:
        values, model, limits = built
        core = self.service_core
        core.statics_tolerance = values["statics_tolerance"]
        if values["markers_period"] != self.parameters["markers_period"]:
            self.destroy_timer(self.markers_timer)
            self.markers_timer = self._markers_timer(values["markers_period"])
        if values["diagnostics_period"] != self.parameters["diagnostics_period"]:
            self.destroy_timer(self.diagnostics_timer)
            self.diagnostics_timer = self.create_timer(
                values["diagnostics_period"], self._publish_diagnostics
            )
        if model is not core.model:
            core.set_model(model, limits)
        else:
            core.limits = limits

    # -- services ---------------------------------------------------------------------------------------
    def _compute_dynamics(self, request, response):
        answer = self.service_core.compute_dynamics(request.q, request.qd, request.tensions)
        response.success, response.message = answer.success, answer.message
        response.n_dof = self.service_core.model.n_dof
        if answer.success:
            response.mass, response.coriolis = matrix_msg(answer.M), matrix_msg(answer.C)
            response.stiffness, response.damping = matrix_msg(answer.K), matrix_msg(answer.D)
            response.actuation = matrix_msg(answer.B)
            response.generalized_force = answer.F.tolist()
            response.tendon_lengths = answer.tendon_lengths.tolist()
            response.tip_pose = pose_msg(answer.tip_pose)
        else:
            self.get_logger().warning(  # a burst of bad requests: one line a second, all counted
                f"compute_dynamics refused: {answer.message}", throttle_duration_sec=1.0
            )
        return response

    def _compute_statics(self, request, response):
        answer = self.service_core.compute_statics(request.tensions, request.payload_mass)
        response.success, response.message = answer.success, answer.message
        if answer.success:
            response.q = answer.q.tolist()
            response.tip_pose = pose_msg(answer.tip_pose)
            response.wrist_flexion, response.wrist_deviation, response.wrist_torsion = answer.angles
            response.tendon_lengths = answer.tendon_lengths.tolist()
        else:
            self.get_logger().warning(f"compute_statics refused: {answer.message}", throttle_duration_sec=1.0)
        return response

    # -- publications -----------------------------------------------------------------------------------
    def _publish_markers(self) -> None:
        geometry = self.service_core.geometry()
        if geometry is None:  # never publish a non-finite point; say so once per episode
            if not self._markers_withheld:
                self.get_logger().warning("markers withheld: the configuration's geometry is not finite")
            self._markers_withheld = True
            return
        self._markers_withheld = False
        frame = self.parameters["base_frame"]
        stamp = self.get_clock().now().to_msg()
        radius = float(self.service_core.model.config["geometry"]["disc_radius"])
        thickness = float(self.service_core.model.config["geometry"]["disc_thickness"])
        markers = MarkerArray()

        def marker(namespace: str, identifier: int, kind: int) -> Marker:
            m = Marker()
            m.header.frame_id, m.header.stamp = frame, stamp
            m.ns, m.id, m.type, m.action = namespace, identifier, kind, Marker.ADD
            m.pose.orientation.w = 1.0
            return m

        for i, g in enumerate(geometry["discs"]):
            disc = marker("discs", i, Marker.CYLINDER)
            disc.pose = pose_msg(g)
            disc.scale.x = disc.scale.y = 2 * radius
            disc.scale.z = thickness
            disc.color.r, disc.color.g, disc.color.b, disc.color.a = 0.9, 0.9, 0.85, 0.8
            markers.markers.append(disc)
        backbone = marker("backbone", 0, Marker.LINE_STRIP)
        backbone.scale.x = 0.003
        backbone.color.r, backbone.color.a = 0.2, 1.0
        backbone.points = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in geometry["backbone"]]
        markers.markers.append(backbone)
        for i, path in enumerate(geometry["tendons"]):
            tendon = marker("tendons", i, Marker.LINE_STRIP)
            tendon.scale.x = 0.0015
            tendon.color.r, tendon.color.g, tendon.color.b, tendon.color.a = 0.9, 0.3, 0.1, 1.0
            tendon.points = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in path]
            markers.markers.append(tendon)
        self.markers_publisher.publish(markers)

    def _publish_diagnostics(self) -> None:
        stats = self.service_core.stats
        refused = sum(stats.refused.values())
        status = DiagnosticStatus(
            name="wrist_model: model service",
            hardware_id="gvs_model",
            level=DiagnosticStatus.OK,
            message="ready"
            if not refused
            else f"ready; {refused} request(s) refused, last: {stats.last_error}",
        )
        if refused:
            status.level = DiagnosticStatus.WARN
        values = {
            "n_dof": self.service_core.model.n_dof,
            "dynamics_calls": stats.calls["compute_dynamics"],
            "statics_calls": stats.calls["compute_statics"],
            "dynamics_refused": stats.refused["compute_dynamics"],
            "statics_refused": stats.refused["compute_statics"],
            "last_dynamics_ms": 1e3 * stats.last_duration.get("compute_dynamics", float("nan")),
            "last_statics_ms": 1e3 * stats.last_duration.get("compute_statics", float("nan")),
            "max_tension_N": self.service_core.limits.max_tension,
            "max_payload_kg": self.service_core.limits.max_payload_mass,
            "statics_time_budget_s": self.service_core.limits.statics_time_budget,
        }
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        message = DiagnosticArray(status=[status])
        message.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_publisher.publish(message)


def main(args=None) -> None:
    rclpy.init(args=args)
    node = executor = None
    try:
        node = ModelNode()
        executor = MultiThreadedExecutor(num_threads=3)  # dynamics, statics and the rest side by side
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, OSError) as error:  # a wrist_config that does not load: say which and why, exit 1
        rclpy.logging.get_logger(NODE_NAME).fatal(f"cannot start: {error}")
        raise SystemExit(1) from None
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=5.0)
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()


if __name__ == "__main__":
    main()
