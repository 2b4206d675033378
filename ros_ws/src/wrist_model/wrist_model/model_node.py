"""ROS 2 shell of the wrist model: the GVS model as services, the wrist's shape as RViz markers.

Services   /wrist_model/compute_dynamics (wrist_interfaces/ComputeDynamics): q, q̇, tensions -> M, C, K, D, B,
           F, tendon lengths, tip pose; /wrist_model/compute_statics (wrist_interfaces/ComputeStatics):
           tensions, payload -> q, tip pose, wrist angles, tendon lengths. Bad requests get success=false and
           a message (wrist_model.service); they are counted in /diagnostics.
Publishes  /wrist_model/markers (visualization_msgs/MarkerArray: discs, backbone, tendons of the last
           computed configuration), /diagnostics (diagnostic_msgs/DiagnosticArray).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rclpy
import yaml
from ament_index_python.packages import get_package_share_directory
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, Pose
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from visualization_msgs.msg import Marker, MarkerArray

from wrist_interfaces.msg import Matrix
from wrist_interfaces.srv import ComputeDynamics, ComputeStatics
from wrist_model import compiled
from wrist_model.se3 import log_so3
from wrist_model.service import ModelService
from wrist_model.wrist import WristModel

NODE_NAME = "wrist_model"


def installed_defaults() -> dict:
    """The ros__parameters of the installed config/wrist_model.yaml."""
    path = Path(get_package_share_directory("wrist_model")) / "config" / "wrist_model.yaml"
    return yaml.safe_load(path.read_text())[NODE_NAME]["ros__parameters"]


def _descriptor(description: str, floating=None) -> ParameterDescriptor:
    descriptor = ParameterDescriptor(description=description)
    if floating is not None:
        descriptor.floating_point_range = [FloatingPointRange(from_value=floating[0], to_value=floating[1])]
    return descriptor


PARAMETERS = {
    "wrist_config": _descriptor("wrist description YAML; empty = the package's config/wrist.yaml"),
    "base_frame": _descriptor("frame_id of the markers (the centre of disc 1)"),
    "markers_period": _descriptor("/wrist_model/markers period (s)", floating=(0.02, 10.0)),
    "diagnostics_period": _descriptor("/diagnostics period (s)", floating=(0.05, 1.0)),
    "statics_tolerance": _descriptor("statics residual tolerance (relative)", floating=(1e-14, 1e-3)),
}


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
        defaults = installed_defaults()
        for name, descriptor in PARAMETERS.items():
            self.declare_parameter(name, defaults[name], descriptor)
        self.service_core = ModelService(
            self._load_model(self.get_parameter("wrist_config").value),
            self.get_parameter("statics_tolerance").value,
        )
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.create_service(ComputeDynamics, "/wrist_model/compute_dynamics", self._compute_dynamics)
        self.create_service(ComputeStatics, "/wrist_model/compute_statics", self._compute_statics)
        self.markers_publisher = self.create_publisher(MarkerArray, "/wrist_model/markers", 10)
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.markers_timer = self.create_timer(
            self.get_parameter("markers_period").value, self._publish_markers
        )
        self.diagnostics_timer = self.create_timer(
            self.get_parameter("diagnostics_period").value, self._publish_diagnostics
        )
        self.get_logger().info(
            f"wrist model ready: {self.service_core.model.n_dof} DOF, 5 tendons, "
            f"numerics {compiled.describe()}"
        )

    @staticmethod
    def _load_model(path: str) -> WristModel:
        return WristModel.from_yaml(path or None)

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        for parameter in parameters:
            if parameter.name == "wrist_config":
                try:
                    model = self._load_model(parameter.value)
                except (ValueError, OSError) as error:
                    return SetParametersResult(successful=False, reason=f"wrist_config: {error}")
                self.service_core.model = model
                self.service_core.last_q = np.zeros(model.n_dof)
            elif parameter.name == "base_frame":
                if not str(parameter.value).strip():
                    return SetParametersResult(
                        successful=False, reason="base_frame must be a non-empty frame id"
                    )
            elif parameter.name == "statics_tolerance":
                self.service_core.statics_tolerance = float(parameter.value)
            elif parameter.name == "markers_period":
                self._reset_timer("markers_timer", parameter.value, self._publish_markers)
            elif parameter.name == "diagnostics_period":
                self._reset_timer("diagnostics_timer", parameter.value, self._publish_diagnostics)
        return SetParametersResult(successful=True)

    def _reset_timer(self, attribute: str, period: float, callback) -> None:
        self.destroy_timer(getattr(self, attribute))
        setattr(self, attribute, self.create_timer(float(period), callback))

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
            self.get_logger().warning(f"compute_dynamics refused: {answer.message}")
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
            self.get_logger().warning(f"compute_statics refused: {answer.message}")
        return response

    # -- publications -----------------------------------------------------------------------------------
    def _publish_markers(self) -> None:
        geometry = self.service_core.geometry()
        frame = self.get_parameter("base_frame").value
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
        }
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        message = DiagnosticArray(status=[status])
        message.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_publisher.publish(message)


def main(args=None) -> None:
    rclpy.init(args=args)
    node = None
    try:
        node = ModelNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, OSError) as error:  # a wrist_config that does not load: say which and why, exit 1
        rclpy.logging.get_logger(NODE_NAME).fatal(f"cannot start: {error}")
        raise SystemExit(1) from None
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()


if __name__ == "__main__":
    main()
