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
from wrist_model.diagnostics import HARDWARE_ID, NAME, service_report
from wrist_model.markers import CYLINDER, LINE_STRIP, Shape, quaternion, wrist_shapes
from wrist_model.service import ModelService, RequestLimits, tension_problem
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


def matrix_msg(array: np.ndarray) -> Matrix:
    """A row-major wrist_interfaces/Matrix."""
    array = np.atleast_2d(np.asarray(array, dtype=float))
    return Matrix(rows=array.shape[0], cols=array.shape[1], data=array.ravel().tolist())


def pose_msg(g: np.ndarray) -> Pose:
    """geometry_msgs/Pose of a 4×4 transform."""
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in g[:3, 3])
    o = pose.orientation
    o.w, o.x, o.y, o.z = quaternion(g[:3, :3])
    return pose


MARKER_TYPES = {CYLINDER: Marker.CYLINDER, LINE_STRIP: Marker.LINE_STRIP}


def marker_msg(shape: Shape, frame: str, stamp) -> Marker:
    """visualization_msgs/Marker (ADD) of a ``markers.Shape`` in ``frame`` at ``stamp``."""
    m = Marker()
    m.header.frame_id, m.header.stamp = frame, stamp
    m.ns, m.id, m.type, m.action = shape.namespace, shape.id, MARKER_TYPES[shape.kind], Marker.ADD
    m.pose = pose_msg(shape.pose)
    m.scale.x, m.scale.y, m.scale.z = shape.scale
    m.color.r, m.color.g, m.color.b, m.color.a = shape.color
    m.points = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in shape.points]
    return m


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
        # dynamics and the markers / statics / the rest (default group), side by side: the model they share is
        # immutable and every call has its own workspace (wrist_model.rod), so none waits for another's kind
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
        frame, stamp = self.parameters["base_frame"], self.get_clock().now().to_msg()
        geometry_config = self.service_core.model.config["geometry"]
        shapes = wrist_shapes(geometry, geometry_config["disc_radius"], geometry_config["disc_thickness"])
        self.markers_publisher.publish(MarkerArray(markers=[marker_msg(s, frame, stamp) for s in shapes]))

    def _publish_diagnostics(self) -> None:
        core = self.service_core
        report = service_report(core.stats_snapshot(), core.limits, core.model.n_dof)
        level = bytes([int(report.level)])
        status = DiagnosticStatus(name=NAME, hardware_id=HARDWARE_ID, level=level, message=report.message)
        status.values = [KeyValue(key=key, value=value) for key, value in report.values]
        message = DiagnosticArray(status=[status])
        message.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_publisher.publish(message)


def main(args=None) -> None:
    rclpy.init(args=args)
    node = None
    # Before the node (a SIGINT while the node is built is then a stop, not a half-made executor).
    executor = MultiThreadedExecutor(num_threads=3)  # dynamics, statics and the rest side by side
    try:
        node = ModelNode()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, OSError) as error:  # a wrist_config that does not load: say which and why, exit 1
        rclpy.logging.get_logger(NODE_NAME).fatal(f"cannot start: {error}")
        raise SystemExit(1) from None
    finally:
        executor.shutdown(timeout_sec=5.0)
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()


if __name__ == "__main__":
    main()
