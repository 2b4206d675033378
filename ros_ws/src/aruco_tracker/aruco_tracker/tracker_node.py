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

What is done with an image and a camera_info, and what /diagnostics says, is ROS-free: ``frames`` (the checks
before tracking, the counters), ``report`` (levels, messages, key/values), ``debug_view`` (the drawing) and
``settings`` (parameters, the tracker they build). aruco/markers goes out for every handled frame, after its
joint state when there is one: the simulated rig's lockstep takes it, with the image's stamp, as the frame's
acknowledgement.
"""

from __future__ import annotations

import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Pose
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, CompressedImage, Image, JointState

from aruco_tracker.debug_view import debug_view
from aruco_tracker.frames import FrameHandler
from aruco_tracker.geometry import quaternion_from_rotation
from aruco_tracker.image_conversion import (
    ImageFormatError,
    compressed_to_array,
    decoded_encoding,
    image_to_array,
    to_gray,
)
from aruco_tracker.layout import LayoutError
from aruco_tracker.report import Level
from aruco_tracker.settings import NODE_NAME, RULES, SPECS, build_tracker, installed_defaults
from aruco_tracker.tracker import TrackResult
from wrist_interfaces.msg import ArucoMarkers
from wrist_model.description import JOINT_NAMES
from wrist_parameters.ros import declare


def _steady() -> Clock:
    # Under use_sim_time a stopped /clock must still show on /diagnostics.
    return Clock(clock_type=ClockType.STEADY_TIME)


class TrackerNode(Node):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        # A change is checked whole (SPECS, RULES), a new tracker built from it, and only then swapped in.
        self.parameters = declare(
            self, SPECS, installed_defaults(), rules=RULES, build=self._build, apply=self._apply
        )
        transport = self.parameters["image_transport"]
        tracker = build_tracker(self.parameters)  # raises with a clear reason on a bad layout/setting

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
        self.frames = FrameHandler(tracker, self.image_topic, self.camera_info_topic)
        self.diagnostics_timer = self.create_timer(
            self.parameters["diagnostics_period"], self._publish_diagnostics, clock=_steady()
        )
        # The camera is this node's peer: its silence is watched at 10 Hz and reported when it starts.
        self.create_timer(0.1, self._watch_images, clock=_steady())
        self.get_logger().info(
            f"tracking the wrist's marker bodies in {self.image_topic} ({transport} transport, "
            f"{subscription.msg_type.__name__}); waiting for {self.camera_info_topic} and images; publishing "
            f"{self.joint_pub.topic_name}"
        )

    # -- parameters ---------------------------------------------------------------------------------------
    def _build(self, values: dict) -> tuple:
        return values, build_tracker(values)

    def _apply(self, built: tuple) -> None:
        values, self.frames.tracker = built
        if values["diagnostics_period"] != self.parameters["diagnostics_period"]:
            self.destroy_timer(self.diagnostics_timer)
            self.diagnostics_timer = self.create_timer(
                values["diagnostics_period"], self._publish_diagnostics, clock=_steady()
            )

    # -- callbacks ----------------------------------------------------------------------------------------
    def _on_camera_info(self, info: CameraInfo) -> None:
        refusal = self.frames.camera_info(
            info, self.parameters["image_is_rectified"], self.parameters["max_principal_point_offset"]
        )
        self._warn(refusal)

    def _watch_images(self) -> None:
        line = self.frames.watch.check(time.monotonic(), self.parameters["image_timeout"])
        if line is not None:
            level, text = line
            if level == Level.ERROR:
                self.get_logger().error(text)
            else:
                self.get_logger().info(text)
            self._publish_diagnostics()

    def _on_image(self, message: Image) -> None:
        self._on_frame(message, lambda: (image_to_array(message), message.encoding))

    def _on_compressed_image(self, message: CompressedImage) -> None:
        def decode():
            pixels = compressed_to_array(message.format, message.data)
            return pixels, decoded_encoding(pixels)

        self._on_frame(message, decode)

    def _on_frame(self, message, decode) -> None:
        """One image of either transport; ``decode()`` gives its pixels and their encoding."""
        started = time.perf_counter()  # the latency's origin: decoding counts
        self.frames.arrived(time.monotonic())
        try:
            pixels, encoding = decode()
            gray = to_gray(pixels, encoding)
        except ImageFormatError as error:
            self._warn(self.frames.refuse_image(error))
            return
        header = message.header
        stamp_ns = header.stamp.sec * 1_000_000_000 + header.stamp.nanosec
        frame = self.frames.track(gray, stamp_ns, time.monotonic())
        self._warn(frame.warning)
        if frame.tracked:
            self.joint_pub.publish(self._joint_state(header, frame.result))
        # After the joint state, always: the simulated rig's lockstep takes /aruco/markers as the frame's
        # acknowledgement, and publishing is synchronous, so the joint state is on its way to every
        # subscriber before the markers (and the /clock they release) are.
        if frame.acknowledge:
            self.markers_pub.publish(self._markers(header, frame.result))
        if frame.result is None:
            return
        debug = self.debug_pub.get_subscription_count() > 0
        if debug:
            canvas = debug_view(pixels, encoding, frame.result, self.frames.camera)
            image = Image(height=canvas.shape[0], width=canvas.shape[1], encoding="bgr8", is_bigendian=0)
            image.header, image.step, image.data = header, canvas.shape[1] * 3, canvas.tobytes()
            self.debug_pub.publish(image)
        self.frames.published(time.perf_counter() - started, debug)

    def _warn(self, text: str | None) -> None:
        # One call site for every refusal: rclpy throttles per call site, so they share the 2 s throttle.
        if text is not None:
            self.get_logger().warn(text, throttle_duration_sec=2.0)

    # -- outputs ------------------------------------------------------------------------------------------
    @staticmethod
    def _joint_state(header, result: TrackResult) -> JointState:
        joint_state = JointState(name=list(JOINT_NAMES))
        joint_state.header.stamp = header.stamp
        joint_state.header.frame_id = header.frame_id
        joint_state.position = [float(value) for value in result.filtered]
        joint_state.velocity = [float(value) for value in result.rates]
        return joint_state

    def _markers(self, header, result: TrackResult | None) -> ArucoMarkers:
        message = ArucoMarkers()
        message.header.stamp = header.stamp
        message.header.frame_id = header.frame_id or self.frames.camera.frame_id
        for marker in result.markers if result is not None else ():
            pose = Pose()
            pose.position.x, pose.position.y, pose.position.z = (float(v) for v in marker.T_cam_marker[:3, 3])
            x, y, z, w = quaternion_from_rotation(marker.T_cam_marker[:3, :3])
            pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = x, y, z, w
            message.ids.append(int(marker.id))
            message.poses.append(pose)
            message.reprojection_errors.append(float(marker.reprojection_error))
        return message

    def _publish_diagnostics(self) -> None:
        report = self.frames.report(
            time.monotonic(), self.parameters["image_timeout"], self.parameters["lost_warn_after"]
        )
        status = DiagnosticStatus(
            level=bytes([int(report.level)]),
            name=f"{NODE_NAME}: tracking",
            message=report.message,
            hardware_id="camera",
            values=[KeyValue(key=key, value=value) for key, value in report.values],
        )
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_pub.publish(array)


def main(args=None) -> None:
    rclpy.init(args=args)
    node = None
    # Before the node (a SIGINT while the node is built is then a stop, not a half-made executor).
    executor = SingleThreadedExecutor()
    try:
        node = TrackerNode()
        executor.add_node(node)
        executor.spin()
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
        executor.shutdown(timeout_sec=1.0)
        if rclpy.ok():
            rclpy.shutdown()


if __name__ == "__main__":
    main()
