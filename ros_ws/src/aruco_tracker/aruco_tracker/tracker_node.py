"""ROS 2 shell of the wrist tracker: camera images in, marker poses and wrist joint states out.

Every name is relative, so ``__ns`` and remappings place the node as usual (``-r __ns:=/left``: the
/left/camera/... inputs and /left/wrist/... outputs).

Subscribes  camera/image_raw (sensor_msgs/Image; image_transport:=raw, the default) or its image_transport
            sibling camera/image_raw/compressed (sensor_msgs/CompressedImage, JPEG or PNG;
            image_transport:=compressed), and camera/camera_info (sensor_msgs/CameraInfo); sensor-data QoS.
            The compressed topic is the raw one's resolved name plus /compressed, as image_transport names it,
            so a remapping of camera/image_raw moves both.
Publishes   wrist/joint_states (sensor_msgs/JointState, stamped with the image's stamp; Kalman angles and
            rates),
            aruco/markers (wrist_interfaces/ArucoMarkers), aruco/debug_image (bgr8, only while subscribed),
            diagnostics (diagnostic_msgs/DiagnosticArray).

Both transports are handled alike after decoding: an image that cannot be converted is refused and counted
(refused_images, named on /diagnostics), and the stamp (duplicate frames, the joint state's stamp) and the
latency (from the callback's start, decoding included) are the same.

A frame whose fit fails one of the tracker's gates (aruco_tracker.gates: reprojection, range, jump) gives no
joint state; it is counted by reason (rejected_<reason>) and named on /diagnostics (WARN). aruco/markers is
still published for it, after the joint state when there is one: the simulated rig's lockstep takes it, with
the image's stamp, as the frame's acknowledgement. A camera_info whose intrinsics do not fit its own size is
refused (and the last model dropped); images of another size than the camera_info are not tracked
(camera_mismatch, ERROR on /diagnostics).
"""

from __future__ import annotations

import time
from collections import deque

import cv2
import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Pose
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, CompressedImage, Image, JointState

from aruco_tracker.camera_info import CameraInfoError, CameraMismatchError, camera_model_from_info
from aruco_tracker.detection import CORNER_REFINEMENT, DetectorSettings
from aruco_tracker.gates import REASONS, GateSettings
from aruco_tracker.geometry import log_so3, quaternion_from_rotation
from aruco_tracker.image_conversion import (
    ImageFormatError,
    compressed_to_array,
    decoded_encoding,
    image_to_array,
    to_gray,
)
from aruco_tracker.layout import LayoutError, default_layout_path, load_layout
from aruco_tracker.tracker import FilterSettings, WristTracker
from wrist_interfaces.msg import ArucoMarkers
from wrist_model.description import JOINT_NAMES, WristDescription
from wrist_parameters.ros import declare
from wrist_parameters.specs import ParameterSpec, load_defaults, ordered

NODE_NAME = "aruco_tracker"
#: image_transport's transports the node can subscribe with (the parameter's name and values are
#: image_transport's own: raw is camera/image_raw, compressed its camera/image_raw/compressed sibling)
IMAGE_TRANSPORTS = ("raw", "compressed")


def _installed_defaults() -> dict:
    """The package's config/aruco_tracker.yaml (installed share copy, else source), checked against SPECS."""
    return load_defaults(default_layout_path().parent / "aruco_tracker.yaml", NODE_NAME, SPECS)


def _transport_supported(values) -> str | None:
    transport = values["image_transport"]
    if transport in IMAGE_TRANSPORTS:
        return None
    return f"image_transport '{transport}' is not supported; expected one of {', '.join(IMAGE_TRANSPORTS)}"


SPECS = (
    ParameterSpec(
        "image_transport",
        "subscribe to camera/image_raw (raw: sensor_msgs/Image) or to camera/image_raw/compressed "
        "(compressed: sensor_msgs/CompressedImage, JPEG or PNG, decoded with OpenCV); read-only: set at start",
        kind="string",
        read_only=True,
        constraints=f"one of {', '.join(IMAGE_TRANSPORTS)}",
    ),
    ParameterSpec(
        "layout_file", "marker layout YAML; empty for the package's config/marker_layout.yaml", kind="string"
    ),
    ParameterSpec(
        "wrist_config",
        "wrist description YAML (wrist_model's format: the discs the markers sit on); empty for wrist_model's "
        "config/wrist.yaml, the one the controller and the driver read too",
        kind="string",
    ),
    ParameterSpec(
        "image_is_rectified", "image already rectified: use camera_info.p and no distortion", kind="bool"
    ),
    # Checked by the detector's settings (detection.validate_settings), which name the choices.
    ParameterSpec(
        "corner_refinement", f"corner refinement, one of {sorted(CORNER_REFINEMENT)}", kind="string"
    ),
    ParameterSpec(
        "corner_refinement_window",
        "half window of OpenCV sub-pixel refinement (px)",
        kind="int",
        minimum=1,
        maximum=20,
    ),
    ParameterSpec(
        "adaptive_threshold_window_min",
        "OpenCV adaptiveThreshWinSizeMin (px)",
        kind="int",
        minimum=3,
        maximum=99,
    ),
    ParameterSpec(
        "adaptive_threshold_window_max",
        "OpenCV adaptiveThreshWinSizeMax (px)",
        kind="int",
        minimum=3,
        maximum=199,
    ),
    ParameterSpec(
        "adaptive_threshold_window_step",
        "OpenCV adaptiveThreshWinSizeStep (px)",
        kind="int",
        minimum=1,
        maximum=100,
    ),
    ParameterSpec(
        "min_marker_perimeter_rate",
        "smallest marker perimeter / larger image side",
        minimum=0.001,
        maximum=1.0,
    ),
    ParameterSpec(
        "acceleration_density", "Kalman white-acceleration density q (rad^2/s^3)", minimum=1e-6, maximum=1e4
    ),
    ParameterSpec("measurement_std", "Kalman one-frame angle noise sigma (rad)", minimum=1e-6, maximum=0.5),
    ParameterSpec(
        "max_gap", "gap without both bodies after which the filter restarts (s)", minimum=0.0, maximum=60.0
    ),
    ParameterSpec(
        "lost_warn_after",
        "time without both bodies before diagnostics turn WARN (s)",
        minimum=0.0,
        maximum=60.0,
    ),
    ParameterSpec("diagnostics_period", "diagnostics publishing period (s)", minimum=0.05, maximum=1.0),
    ParameterSpec(
        "image_timeout",
        "once images have come, this long without one (steady time, s) is an ERROR on /diagnostics, "
        "reported at once: the camera (or, under sim time, the simulator) has stopped",
        minimum=0.05,
        maximum=60.0,
    ),
    ParameterSpec(
        "max_principal_point_offset",
        "camera_info refused if K's principal point is farther than this fraction of the width (height) "
        "from the image's centre (intrinsics of another image size)",
        minimum=0.01,
        maximum=1.0,
    ),
    ParameterSpec(
        "max_reprojection_error",
        "a body fit is rejected beyond this reprojection error (px; weighted RMS over its markers' corners, "
        "corrected for the 6 fitted pose parameters)",
        minimum=0.01,
        maximum=100.0,
    ),
    ParameterSpec(
        "wrist_limit",
        "the wrist's range of flexion and deviation (rad; wrist_control's reference limit)",
        minimum=0.01,
        maximum=3.1416,
    ),
    ParameterSpec(
        "range_margin",
        "angles up to wrist_limit + range_margin are accepted, beyond rejected (rad)",
        minimum=0.0,
        maximum=3.1416,
    ),
    ParameterSpec(
        "max_torsion",
        "a measurement with |torsion| beyond this is rejected (rad)",
        minimum=0.001,
        maximum=3.1416,
    ),
    ParameterSpec(
        "max_wrist_rate",
        "fastest wrist rotation: a turn beyond max_wrist_rate * dt + jump_tolerance since the last accepted "
        "pose is rejected (rad/s)",
        minimum=0.01,
        maximum=1000.0,
    ),
    ParameterSpec(
        "jump_tolerance",
        "turn allowed on top of max_wrist_rate * dt (rad; measurement noise)",
        minimum=0.0,
        maximum=3.1416,
    ),
)
#: What must hold between them (image_transport's choice is checked at start: it is read-only).
RULES = (
    _transport_supported,
    ordered("adaptive_threshold_window_min", "adaptive_threshold_window_max", strict=False, unit="px"),
)


class TrackerNode(Node):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        # A change is checked whole (SPECS, RULES), a new tracker built from it, and only then swapped in.
        self.parameters = declare(
            self, SPECS, _installed_defaults(), rules=RULES, build=self._build, apply=self._apply
        )
        transport = self.parameters["image_transport"]
        self.tracker = self._build_tracker(
            self.parameters
        )  # raises with a clear reason on a bad layout/setting

        self.camera = None
        self.counts = {
            "frames": 0,
            "tracked": 0,
            "refused_images": 0,
            "refused_camera_info": 0,
            "no_camera_info": 0,
            "camera_mismatch": 0,
            "tracking_errors": 0,
            "duplicate_frames": 0,
            "debug_images": 0,
            **{f"rejected_{reason}": 0 for reason in REASONS},
        }
        self.camera_mismatch: str | None = None  # why the last image was not tracked with the camera model
        self.rejections_since_report: dict[
            str, int
        ] = {}  # reason -> rejected frames since the last diagnostics
        self.last_errors: dict[str, str] = {}  # counter -> the last message that incremented it
        self.latencies = deque(maxlen=100)
        self.reprojection = deque(maxlen=100)
        self.window = deque(maxlen=100)  # 1 if both bodies were found in a frame
        self.last_tracked_wall = None
        self.last_result = None
        self.last_stamp_ns: int | None = None  # stamp of the last image processed

        self.joint_pub = self.create_publisher(JointState, "wrist/joint_states", 10)
        self.markers_pub = self.create_publisher(ArucoMarkers, "aruco/markers", 10)
        self.debug_pub = self.create_publisher(Image, "aruco/debug_image", qos_profile_sensor_data)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        self.camera_info_topic = self.create_subscription(
            CameraInfo, "camera/camera_info", self._on_camera_info, qos_profile_sensor_data
        ).topic_name
        if transport == "compressed":
            # image_transport's name for the transport: the base topic resolved (remapped), then /compressed
            topic = self.resolve_topic_name("camera/image_raw") + "/compressed"
            subscription = self.create_subscription(
                CompressedImage, topic, self._on_compressed_image, qos_profile_sensor_data
            )
        else:
            subscription = self.create_subscription(
                Image, "camera/image_raw", self._on_image, qos_profile_sensor_data
            )
        self.image_topic = subscription.topic_name  # fully qualified, as logged and on /diagnostics
        # On the steady clock: under use_sim_time a stopped /clock must still show on /diagnostics.
        self.diagnostics_timer = self.create_timer(
            self.parameters["diagnostics_period"],
            self._publish_diagnostics,
            clock=Clock(clock_type=ClockType.STEADY_TIME),
        )
        # The camera is this node's peer: its silence is watched at 10 Hz and reported when it starts.
        self.last_image_steady: float | None = None
        self.images_stopped = False
        self.create_timer(0.1, self._watch_images, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f"tracking the wrist's marker bodies in {self.image_topic} ({transport} transport, "
            f"{subscription.msg_type.__name__}); waiting for {self.camera_info_topic} and images; publishing "
            f"{self.joint_pub.topic_name}"
        )

    # -- parameters ---------------------------------------------------------------------------------------
    def _build_tracker(self, values: dict) -> WristTracker:
        layout_path = values["layout_file"] or str(default_layout_path())
        layout = load_layout(layout_path, WristDescription.load(values["wrist_config"] or None))
        detector = DetectorSettings(
            dictionary=layout.dictionary,
            corner_refinement=values["corner_refinement"],
            corner_refinement_window=values["corner_refinement_window"],
            adaptive_threshold_window_min=values["adaptive_threshold_window_min"],
            adaptive_threshold_window_max=values["adaptive_threshold_window_max"],
            adaptive_threshold_window_step=values["adaptive_threshold_window_step"],
            min_marker_perimeter_rate=values["min_marker_perimeter_rate"],
        )
        filtering = FilterSettings(
            values["acceleration_density"], values["measurement_std"], values["max_gap"]
        )
        gates = GateSettings(
            max_reprojection_error=values["max_reprojection_error"],
            wrist_limit=values["wrist_limit"],
            range_margin=values["range_margin"],
            max_torsion=values["max_torsion"],
            max_wrist_rate=values["max_wrist_rate"],
            jump_tolerance=values["jump_tolerance"],
        )
        return WristTracker(layout, detector, filtering, gates, values["max_principal_point_offset"])

    def _build(self, values: dict) -> tuple[dict, WristTracker]:
        try:
            return values, self._build_tracker(values)
        except TypeError as error:  # a setting of the wrong type deep in OpenCV's parameters
            raise ValueError(str(error)) from None

    def _apply(self, built: tuple[dict, WristTracker]) -> None:
        values, self.tracker = built
        if values["diagnostics_period"] != self.parameters["diagnostics_period"]:
            self.destroy_timer(self.diagnostics_timer)
            self.diagnostics_timer = self.create_timer(
                values["diagnostics_period"],
                self._publish_diagnostics,
                clock=Clock(clock_type=ClockType.STEADY_TIME),
            )

    # -- callbacks ----------------------------------------------------------------------------------------
    def _on_camera_info(self, info: CameraInfo) -> None:
        try:
            self.camera = camera_model_from_info(
                info,
                rectified=self.parameters["image_is_rectified"],
                max_principal_point_offset=self.parameters["max_principal_point_offset"],
            )
        except CameraInfoError as error:
            # the camera's model is no longer known: no tracking with an older one until a valid one comes
            self.camera = None
            self._refuse("refused_camera_info", f"{self.camera_info_topic} refused: {error}")

    def _images_silent_for(self) -> float | None:
        """Seconds since the last image, if images have come and stopped for longer than image_timeout."""
        if self.last_image_steady is None:
            return None
        silent = time.monotonic() - self.last_image_steady
        return silent if silent > self.parameters["image_timeout"] else None

    def _watch_images(self) -> None:
        silent = self._images_silent_for()
        if silent is not None and not self.images_stopped:
            self.images_stopped = True
            self.get_logger().error(
                f"no image on {self.image_topic} for {silent:.2f} s: is the camera (or the simulator) running?"
            )
            self._publish_diagnostics()
        elif silent is None and self.images_stopped:
            self.images_stopped = False
            self.get_logger().info(f"images on {self.image_topic} again")
            self._publish_diagnostics()

    def _on_image(self, message: Image) -> None:
        started = time.perf_counter()
        self.last_image_steady = time.monotonic()
        self.counts["frames"] += 1
        try:
            pixels = image_to_array(message)
            gray = to_gray(pixels, message.encoding)
        except ImageFormatError as error:
            self._refuse("refused_images", f"{self.image_topic} refused: {error}")
            return
        self._track(message.header, pixels, message.encoding, gray, started)

    def _on_compressed_image(self, message: CompressedImage) -> None:
        started = time.perf_counter()
        self.last_image_steady = time.monotonic()
        self.counts["frames"] += 1
        try:
            pixels = compressed_to_array(message.format, message.data)
            encoding = decoded_encoding(pixels)
            gray = to_gray(pixels, encoding)
        except ImageFormatError as error:
            self._refuse("refused_images", f"{self.image_topic} refused: {error}")
            return
        self._track(message.header, pixels, encoding, gray, started)

    def _track(self, header, pixels: np.ndarray, encoding: str, gray: np.ndarray, started: float) -> None:
        """One decoded image of either transport: ``header`` is its message's, ``started`` when its
        callback began (the latency's origin)."""
        if self.camera is None:
            self._refuse(
                "no_camera_info",
                f"{self.image_topic} dropped: no valid {self.camera_info_topic} received yet",
            )
            return
        if (gray.shape[1], gray.shape[0]) != (self.camera.width, self.camera.height):
            self.camera_mismatch = (
                f"{self.image_topic} is {gray.shape[1]}x{gray.shape[0]} but {self.camera_info_topic} is "
                f"{self.camera.width}x{self.camera.height}: not tracking with intrinsics of another image size"
            )
            self._refuse("camera_mismatch", self.camera_mismatch)
            return
        self.camera_mismatch = None
        stamp_ns = header.stamp.sec * 1_000_000_000 + header.stamp.nanosec
        if stamp_ns == self.last_stamp_ns:
            # The same frame again (a publisher re-sending what it thinks was lost): processed once only, so
            # the filter sees each image once.
            self.counts["duplicate_frames"] += 1
            return
        self.last_stamp_ns = stamp_ns
        try:
            result = self.tracker.process(gray, stamp_ns * 1e-9, self.camera)
        except CameraMismatchError as error:  # checked above; the core checks again
            self.camera_mismatch = f"{self.image_topic} not tracked: {error}"
            self._refuse("camera_mismatch", self.camera_mismatch)
            return
        except (cv2.error, ValueError, np.linalg.LinAlgError) as error:
            # OpenCV or the solver failing on an odd frame must not take the node down: count it, go on
            self._refuse("tracking_errors", f"tracking failed on an image: {error}")
            self._publish_markers(header, None)  # the frame was handled: no markers from it
            return
        tracked = result.angles is not None
        self.window.append(1 if tracked else 0)
        if tracked:
            self.counts["tracked"] += 1
            self.last_tracked_wall = time.monotonic()
            joint_state = JointState(name=list(JOINT_NAMES))
            joint_state.header.stamp = header.stamp
            joint_state.header.frame_id = header.frame_id
            joint_state.position = [float(value) for value in result.filtered]
            joint_state.velocity = [float(value) for value in result.rates]
            self.joint_pub.publish(joint_state)
            self.reprojection.append(max(body.reprojection_error for body in result.bodies.values()))
        elif result.rejection is not None:  # a fit the gates refused: no joint state, counted by reason
            reason = result.rejection.reason
            self.rejections_since_report[reason] = self.rejections_since_report.get(reason, 0) + 1
            self._refuse(
                f"rejected_{reason}", f"fit rejected ({result.rejection}): no joint state for the frame"
            )
        # After the joint state, always: the simulated rig's lockstep takes /aruco/markers as the frame's
        # acknowledgement, and publishing is synchronous, so the joint state is on its way to every
        # subscriber before the markers (and the /clock they release) are.
        self._publish_markers(header, result)
        self.last_result = result
        if self.debug_pub.get_subscription_count() > 0:
            self._publish_debug(header, pixels, encoding, result)
        self.latencies.append(time.perf_counter() - started)

    def _refuse(self, counter: str, text: str) -> None:
        self.counts[counter] += 1
        self.last_errors[counter] = text
        self.get_logger().warn(text, throttle_duration_sec=2.0)

    # -- outputs ------------------------------------------------------------------------------------------
    def _publish_markers(self, header, result) -> None:
        message = ArucoMarkers()
        message.header.stamp = header.stamp
        message.header.frame_id = header.frame_id or self.camera.frame_id
        for marker in result.markers if result is not None else ():
            pose = Pose()
            pose.position.x, pose.position.y, pose.position.z = (float(v) for v in marker.T_cam_marker[:3, 3])
            x, y, z, w = quaternion_from_rotation(marker.T_cam_marker[:3, :3])
            pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = x, y, z, w
            message.ids.append(int(marker.id))
            message.poses.append(pose)
            message.reprojection_errors.append(float(marker.reprojection_error))
        self.markers_pub.publish(message)

    def _publish_debug(self, header, pixels: np.ndarray, encoding: str, result) -> None:
        to_bgr = {"rgb8": cv2.COLOR_RGB2BGR, "bgra8": cv2.COLOR_BGRA2BGR, "rgba8": cv2.COLOR_RGBA2BGR}
        if pixels.ndim == 2:
            canvas = cv2.cvtColor(pixels, cv2.COLOR_GRAY2BGR)
        elif encoding in to_bgr:
            canvas = cv2.cvtColor(pixels, to_bgr[encoding])
        else:
            canvas = pixels.copy()
        if result.markers:
            corners = [marker.corners.reshape(1, 4, 2).astype(np.float32) for marker in result.markers]
            ids = np.array([[marker.id] for marker in result.markers], dtype=np.int32)
            cv2.aruco.drawDetectedMarkers(canvas, corners, ids)
        for body in result.bodies.values():
            rvec = log_so3(body.T_cam_body[:3, :3])
            cv2.drawFrameAxes(canvas, self.camera.K, self.camera.D, rvec, body.T_cam_body[:3, 3], 0.02)
        if result.filtered is not None:
            text = f"flex {np.degrees(result.filtered[0]):+.2f} dev {np.degrees(result.filtered[1]):+.2f} deg"
            cv2.putText(canvas, text, (10, 25), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (0, 255, 0), 2)
        elif result.rejection is not None:
            text = f"rejected: {result.rejection.reason}"
            cv2.putText(canvas, text, (10, 25), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (0, 0, 255), 2)
        image = Image(height=canvas.shape[0], width=canvas.shape[1], encoding="bgr8", is_bigendian=0)
        image.header = header
        image.step = canvas.shape[1] * 3
        image.data = canvas.tobytes()
        self.debug_pub.publish(image)
        self.counts["debug_images"] += 1

    def _publish_diagnostics(self) -> None:
        status = DiagnosticStatus(name=f"{NODE_NAME}: tracking", hardware_id="camera")
        lost_for = None if self.last_tracked_wall is None else time.monotonic() - self.last_tracked_wall
        rejected = ", ".join(f"{reason} {count}" for reason, count in self.rejections_since_report.items())
        self.rejections_since_report = {}
        last = self.last_result
        silent = self._images_silent_for()
        if silent is not None:
            status.level = DiagnosticStatus.ERROR
            status.message = (
                f"no image on {self.image_topic} for {silent:.2f} s: is the camera (or the simulator) running? "
                "No wrist angles published"
            )
        elif self.camera is None:
            status.level = DiagnosticStatus.WARN
            status.message = f"waiting for a valid {self.camera_info_topic}"
            if "refused_camera_info" in self.last_errors:
                status.message += f" (last {self.last_errors['refused_camera_info']})"
        elif self.camera_mismatch is not None:
            status.level, status.message = DiagnosticStatus.ERROR, self.camera_mismatch
        elif self.counts["frames"] == 0:
            status.level, status.message = DiagnosticStatus.WARN, f"no images on {self.image_topic} yet"
        elif lost_for is None or lost_for > self.parameters["lost_warn_after"]:
            status.level = DiagnosticStatus.WARN
            if last is not None and last.rejection is not None:
                status.message = f"fit rejected ({last.rejection}): no wrist angles published"
            else:
                lost = last.lost_bodies if last is not None else ["base", "hand"]
                status.message = (
                    f"body lost ({', '.join(lost) or 'image refused'}): no wrist angles published"
                )
        elif rejected:
            status.level = DiagnosticStatus.WARN
            status.message = (
                f"tracking, but fits rejected since the last report ({rejected}): "
                "no joint state for those frames"
            )
        else:
            status.level, status.message = DiagnosticStatus.OK, "tracking base and hand"
        latencies = np.array(self.latencies) * 1e3 if self.latencies else np.zeros(1)
        mean_reprojection = np.mean(self.reprojection) if self.reprojection else float("nan")
        torsion = f"{last.angles.torsion:.5f}" if last is not None and last.angles is not None else "unknown"
        values = {
            "image_topic": self.image_topic,
            "torsion_rad": torsion,  # ω_z of the last measurement (DESIGN.md §2: reported separately)
            "detection_rate": f"{np.mean(self.window) if self.window else 0.0:.3f}",
            "reprojection_error_px": f"{mean_reprojection:.3f}",
            "latency_mean_ms": f"{latencies.mean():.2f}",
            "latency_max_ms": f"{latencies.max():.2f}",
            **{key: str(value) for key, value in self.counts.items()},
            **{f"last_{counter}": text for counter, text in self.last_errors.items()},
        }
        status.values = [KeyValue(key=key, value=value) for key, value in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_pub.publish(array)


def main(args=None) -> None:
    rclpy.init(args=args)
    node = None
    try:
        node = TrackerNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # Stopped mid-callback: rclpy raises from a handle the shutdown already invalidated (seen:
        # "Unable to convert call argument" in take_message). After a shutdown that is a stop, not a failure.
        if rclpy.ok():
            raise
    except (LayoutError, ValueError, OSError) as error:
        # a bad layout file or setting at start-up: say what is wrong and exit non-zero rather than a
        # traceback
        print(f"aruco_tracker: cannot start: {error}", flush=True)
        raise SystemExit(2) from None
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


if __name__ == "__main__":
    main()
