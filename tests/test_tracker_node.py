"""Topic-level tests of aruco_tracker's tracker_node: rendered camera images in (raw or image_transport's
compressed), wrist joint states out, every name relative to the node's namespace."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from harness import wait_until

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from sensor_msgs.msg import CameraInfo, CompressedImage, Image, JointState  # noqa: E402

from aruco_tracker.camera_info import camera_info_fields  # noqa: E402
from aruco_tracker.image_conversion import array_to_image  # noqa: E402
from aruco_tracker.layout import default_layout_path, load_layout  # noqa: E402
from aruco_tracker.renderer import MarkerRenderer  # noqa: E402
from wrist_interfaces.msg import ArucoMarkers  # noqa: E402

FLEXION, DEVIATION = math.radians(20.0), math.radians(-15.0)


@pytest.fixture(scope="module")
def renderer() -> MarkerRenderer:
    return MarkerRenderer(load_layout(default_layout_path()))


def camera_info(renderer: MarkerRenderer) -> CameraInfo:
    info = CameraInfo(**camera_info_fields(renderer.camera))
    info.header.frame_id = "camera_optical_frame"
    return info


def image_message(pixels: np.ndarray, encoding: str, stamp_ns: int, row_padding: int = 0) -> Image:
    fields = array_to_image(pixels, encoding, row_padding)
    message = Image(
        height=fields.height,
        width=fields.width,
        encoding=fields.encoding,
        is_bigendian=fields.is_bigendian,
        step=fields.step,
        data=fields.data,
    )
    message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    message.header.frame_id = "camera_optical_frame"
    return message


def compressed_message(pixels: np.ndarray, codec: str, stamp_ns: int, quality: int = 95) -> CompressedImage:
    """What compressed_image_transport publishes for ``pixels`` (mono8 or bgr8) with ``codec``, "png" or
    "jpeg" (at ``quality``), formats included ("mono8; png compressed ", "bgr8; jpeg compressed bgr8")."""
    encoding = "mono8" if pixels.ndim == 2 else "bgr8"
    params = [cv2.IMWRITE_JPEG_QUALITY, quality] if codec == "jpeg" else []
    ok, data = cv2.imencode(".jpg" if codec == "jpeg" else ".png", pixels, params)
    assert ok
    stored = "" if codec == "png" and encoding == "mono8" else encoding  # its mono PNGs name none
    message = CompressedImage(format=f"{encoding}; {codec} compressed {stored}", data=data.tobytes())
    message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    message.header.frame_id = "camera_optical_frame"
    return message


class Camera:
    """The probe's camera: publishes camera_info and images on the tracker's inputs (sensor-data QoS).

    ``transports``: raw (``<namespace>/camera/image_raw``) and/or compressed (``.../image_raw/compressed``);
    ``trackers``: how many trackers read its camera_info.
    """

    def __init__(self, probe, renderer, namespace: str = "", transports=("raw",), trackers: int = 1):
        self.renderer = renderer
        self.info_pub = probe.publisher(
            CameraInfo, f"{namespace}/camera/camera_info", qos_profile_sensor_data
        )
        self.image_pubs = {}
        for transport in transports:
            msg_type, suffix = {"raw": (Image, ""), "compressed": (CompressedImage, "/compressed")}[transport]
            self.image_pubs[msg_type] = probe.publisher(
                msg_type, f"{namespace}/camera/image_raw{suffix}", qos_profile_sensor_data
            )
            probe.wait_for_subscribers(self.image_pubs[msg_type], timeout=20.0)
        probe.wait_for_subscribers(self.info_pub, count=trackers, timeout=20.0)
        self.stamp_ns = 1_000_000_000
        self.info = camera_info(renderer)

    def publish(self, *images) -> None:
        """camera_info, then each image (an Image or a CompressedImage) on its transport's topic."""
        self.info_pub.publish(self.info)
        for image in images:
            self.image_pubs[type(image)].publish(image)

    def next_stamp(self) -> int:
        self.stamp_ns += 33_333_333
        return self.stamp_ns


def publish_until(camera: Camera, make_image, condition, what: str, timeout: float = 20.0):
    """Publish a fresh image every poll until ``condition()`` holds (best-effort QoS may drop the first
    ones)."""

    def step():
        camera.publish(make_image())
        return condition()

    return wait_until(step, timeout, what, interval=0.05)


@pytest.fixture
def tracker(launch_node, ros_node, renderer):
    node = launch_node("aruco_tracker", "tracker_node")
    return node, Camera(ros_node, renderer)


def test_joint_states_carry_the_rendered_angles_stamped_with_the_image(tracker, ros_node, renderer):
    node, camera = tracker
    joint_states = ros_node.collect(JointState, "/wrist/joint_states")
    stamps = []

    def make_image():
        stamps.append(camera.next_stamp())
        return image_message(renderer.render(FLEXION, DEVIATION), "mono8", stamps[-1])

    publish_until(camera, make_image, lambda: len(joint_states.snapshot()) >= 3, "3 joint states")
    message = joint_states.snapshot()[-1]
    assert list(message.name) == ["wrist_flexion", "wrist_deviation"]
    assert message.position[0] == pytest.approx(FLEXION, abs=math.radians(0.5))
    assert message.position[1] == pytest.approx(DEVIATION, abs=math.radians(0.5))
    assert len(message.velocity) == 2
    stamp_ns = message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec
    assert stamp_ns in stamps
    assert node.alive


def test_marker_poses_are_published_for_every_visible_marker(tracker, ros_node, renderer):
    _, camera = tracker
    markers = ros_node.collect(ArucoMarkers, "/aruco/markers")

    colour = renderer.with_options(encoding="bgr8")

    def make_image():
        return image_message(colour.render(0.0, 0.0), "bgr8", camera.next_stamp())

    publish_until(camera, make_image, lambda: bool(markers.snapshot()), "an ArucoMarkers message")
    message = markers.snapshot()[-1]
    assert sorted(message.ids) == sorted(renderer.layout.markers)
    assert len(message.poses) == len(message.ids) == len(message.reprojection_errors)
    assert all(pose.position.z > 0.2 for pose in message.poses)


def test_lost_bodies_give_no_angles_and_a_warning(tracker, ros_node, renderer):
    _, camera = tracker
    joint_states = ros_node.collect(JointState, "/wrist/joint_states")
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    blank = np.full((renderer.height, renderer.width), 90, np.uint8)

    def warned():
        return any(
            status.level == DiagnosticStatus.WARN and "lost" in status.message
            for array in diagnostics.snapshot()
            for status in array.status
        )

    publish_until(
        camera, lambda: image_message(blank, "mono8", camera.next_stamp()), warned, "a WARN about lost bodies"
    )
    assert joint_states.snapshot() == []


def test_malformed_images_are_refused_and_the_node_keeps_tracking(tracker, ros_node, renderer):
    node, camera = tracker
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    joint_states = ros_node.collect(JointState, "/wrist/joint_states")
    good = image_message(renderer.render(FLEXION, DEVIATION), "mono8", camera.next_stamp())
    truncated = image_message(renderer.render(0.0, 0.0), "mono8", camera.next_stamp())
    truncated.data = bytes(truncated.data)[:1000]
    unsupported = image_message(renderer.render(0.0, 0.0), "mono8", camera.next_stamp())
    unsupported.encoding = "32FC1"

    def refused_count():
        for array in diagnostics.snapshot()[::-1]:
            for status in array.status:
                values = {value.key: value.value for value in status.values}
                if "refused_images" in values:
                    return int(values["refused_images"])
        return 0

    def make_bad():
        camera.publish(truncated)
        return unsupported

    publish_until(camera, make_bad, lambda: refused_count() >= 2, "2 refused images in /diagnostics")
    assert node.alive

    def make_good():
        good.header.stamp.sec, good.header.stamp.nanosec = divmod(camera.next_stamp(), 1_000_000_000)
        return good

    publish_until(
        camera, make_good, lambda: bool(joint_states.snapshot()), "joint states after the bad images"
    )


def test_padded_rgb_rows_are_tracked(tracker, ros_node, renderer):
    _, camera = tracker
    joint_states = ros_node.collect(JointState, "/wrist/joint_states")
    rgb = np.repeat(renderer.render(FLEXION, DEVIATION)[:, :, None], 3, axis=2)

    publish_until(
        camera,
        lambda: image_message(rgb, "rgb8", camera.next_stamp(), row_padding=13),
        lambda: bool(joint_states.snapshot()),
        "joint states from a padded rgb8 image",
    )
    assert joint_states.snapshot()[-1].position[0] == pytest.approx(FLEXION, abs=math.radians(0.5))


def test_debug_image_flows_only_to_a_subscriber(tracker, ros_node, renderer):
    _, camera = tracker
    debug = ros_node.collect(Image, "/aruco/debug_image", qos_profile_sensor_data)

    publish_until(
        camera,
        lambda: image_message(renderer.render(0.0, 0.0), "mono8", camera.next_stamp()),
        lambda: bool(debug.snapshot()),
        "an annotated debug image",
    )
    message = debug.snapshot()[-1]
    assert (message.encoding, message.width, message.height) == ("bgr8", renderer.width, renderer.height)


def test_bad_parameter_values_are_refused_with_a_reason(tracker, ros_node):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    request = SetParameters.Request()
    request.parameters = [
        Parameter(
            name="corner_refinement",
            value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="magic"),
        )
    ]
    response = ros_node.call(SetParameters, "/aruco_tracker/set_parameters", request, timeout=20.0)
    assert not response.results[0].successful
    assert "corner_refinement 'magic'" in response.results[0].reason


def test_invalid_camera_info_is_refused_and_counted(tracker, ros_node, renderer):
    node, camera = tracker
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    camera.info.k = [0.0] * 9

    def refused():
        for array in diagnostics.snapshot():
            for status in array.status:
                values = {value.key: value.value for value in status.values}
                if int(values.get("refused_camera_info", "0")) > 0:
                    return values
        return None

    values = publish_until(
        camera,
        lambda: image_message(renderer.render(0.0, 0.0), "mono8", camera.next_stamp()),
        refused,
        "a refused camera_info in /diagnostics",
    )
    assert "intrinsics" in values["last_refused_camera_info"]
    assert node.alive


def test_rectified_images_use_the_projection_matrix(launch_node, ros_node, renderer):
    """With image_is_rectified, P (here the undistorted camera's K) is used and D ignored."""
    from aruco_tracker.layout import CameraModel

    launch_node("aruco_tracker", "tracker_node", parameters={"image_is_rectified": True})
    pinhole = MarkerRenderer(renderer.layout, camera=CameraModel(renderer.K, np.zeros(5), 640, 480))
    camera = Camera(ros_node, pinhole)
    camera.info.d = [0.3, -0.2, 0.0, 0.0, 0.0]  # wrong on purpose: a rectified image has no distortion
    joint_states = ros_node.collect(JointState, "/wrist/joint_states")
    publish_until(
        camera,
        lambda: image_message(pinhole.render(FLEXION, DEVIATION), "mono8", camera.next_stamp()),
        lambda: bool(joint_states.snapshot()),
        "joint states from a rectified image",
    )
    assert joint_states.snapshot()[-1].position[0] == pytest.approx(FLEXION, abs=math.radians(0.5))


def diagnostic_values(diagnostics) -> dict | None:
    """Key/values of the tracker's latest status in the collected /diagnostics arrays."""
    for array in diagnostics.snapshot()[::-1]:
        for status in array.status:
            if status.name.startswith("aruco_tracker"):
                return {
                    "level": status.level,
                    "message": status.message,
                    **{v.key: v.value for v in status.values},
                }
    return None


def test_tracking_reports_ok_with_its_detection_rate(tracker, ros_node, renderer):
    _, camera = tracker
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")

    def ok():
        values = diagnostic_values(diagnostics)
        return values if values and values["level"] == DiagnosticStatus.OK else None

    values = publish_until(
        camera,
        lambda: image_message(renderer.render(FLEXION, DEVIATION), "mono8", camera.next_stamp()),
        ok,
        "an OK tracking status",
    )
    assert float(values["detection_rate"]) > 0.5
    assert float(values["reprojection_error_px"]) < 0.5


def test_no_debug_image_is_made_without_a_subscriber(tracker, ros_node, renderer):
    _, camera = tracker
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")

    def tracked_a_while():
        values = diagnostic_values(diagnostics)
        return values if values and int(values["tracked"]) >= 5 else None

    values = publish_until(
        camera,
        lambda: image_message(renderer.render(0.0, 0.0), "mono8", camera.next_stamp()),
        tracked_a_while,
        "5 tracked frames in /diagnostics",
    )
    assert values["debug_images"] == "0"


def test_a_camera_info_of_another_image_size_is_refused_with_the_reason(tracker, ros_node, renderer):
    """1280x720 intrinsics (consistent in themselves) on 640x480 images: nothing is tracked with them."""
    node, camera = tracker
    joint_states = ros_node.collect(JointState, "/wrist/joint_states")
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    camera.info.width, camera.info.height = 1280, 720
    camera.info.k = [1200.0, 0.0, 639.5, 0.0, 1200.0, 359.5, 0.0, 0.0, 1.0]
    camera.info.p = [1200.0, 0.0, 639.5, 0.0, 0.0, 1200.0, 359.5, 0.0, 0.0, 0.0, 1.0, 0.0]

    def refused():
        values = diagnostic_values(diagnostics)
        return values if values and int(values.get("camera_mismatch", "0")) >= 3 else None

    values = publish_until(
        camera,
        lambda: image_message(renderer.render(FLEXION, DEVIATION), "mono8", camera.next_stamp()),
        refused,
        "3 images refused for the camera_info's size in /diagnostics",
    )
    assert values["level"] == DiagnosticStatus.ERROR
    assert "640x480" in values["message"] and "1280x720" in values["message"]
    assert "1280x720" in values["last_camera_mismatch"]
    assert values["tracked"] == "0"
    assert joint_states.snapshot() == []
    assert node.alive


def test_a_camera_info_whose_intrinsics_do_not_fit_its_size_is_refused(tracker, ros_node, renderer):
    """640x480 as the size, 1280x720 intrinsics (principal point at the right edge): refused, not used."""
    _, camera = tracker
    joint_states = ros_node.collect(JointState, "/wrist/joint_states")
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    camera.info.k = [1200.0, 0.0, 639.5, 0.0, 1200.0, 359.5, 0.0, 0.0, 1.0]

    def refused():
        values = diagnostic_values(diagnostics)
        return values if values and int(values.get("refused_camera_info", "0")) > 0 else None

    values = publish_until(
        camera,
        lambda: image_message(renderer.render(FLEXION, DEVIATION), "mono8", camera.next_stamp()),
        refused,
        "a refused camera_info in /diagnostics",
    )
    assert "principal point" in values["last_refused_camera_info"]
    assert values["level"] == DiagnosticStatus.WARN and "camera_info" in values["message"]
    assert joint_states.snapshot() == []


def test_a_rejected_fit_gives_no_joint_state_but_its_markers_and_a_named_warning(tracker, ros_node, renderer):
    """A jump no wrist makes (-45/-45 deg to +45/+40 deg in 33 ms): the frames are rejected by the jump gate
    (no joint state with their stamps), still acknowledged on /aruco/markers, and named on /diagnostics."""
    _, camera = tracker
    joint_states = ros_node.collect(JointState, "/wrist/joint_states")
    markers = ros_node.collect(ArucoMarkers, "/aruco/markers")
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    before = renderer.render(math.radians(-45.0), math.radians(-45.0))
    after = renderer.render(math.radians(45.0), math.radians(40.0))
    stamps = []

    def make(pixels):
        def image():
            stamps.append(camera.next_stamp())
            return image_message(pixels, "mono8", stamps[-1])

        return image

    publish_until(camera, make(before), lambda: bool(joint_states.snapshot()), "a joint state at -45/-45 deg")
    accepted = {_stamp_ns(message) for message in joint_states.snapshot()}
    last_accepted = max(accepted)
    first_after = len(stamps)

    def rejected():
        values = diagnostic_values(diagnostics)
        return values if values and int(values.get("rejected_jump", "0")) >= 1 else None

    values = publish_until(camera, make(after), rejected, "a jump rejection in /diagnostics")
    assert "jump" in values["last_rejected_jump"]
    assert any(
        status.level == DiagnosticStatus.WARN and "jump" in status.message
        for array in diagnostics.snapshot()
        for status in array.status
    )
    # every frame of the jump processed within 0.3 s (at 5 rad/s, 1.55 rad + 3 deg: still too far) was
    # acknowledged and gave no joint state
    too_soon = {s for s in stamps[first_after:] if s - last_accepted < 300_000_000}
    acknowledged = {_stamp_ns(message) for message in markers.snapshot()} & too_soon
    assert acknowledged, "no /aruco/markers for the rejected frames"
    assert not acknowledged & {_stamp_ns(message) for message in joint_states.snapshot()}


def _stamp_ns(message) -> int:
    return message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec


# -- image_transport: compressed ------------------------------------------------------------------------------


@pytest.fixture
def compressed_tracker(launch_node, ros_node, renderer):
    node = launch_node("aruco_tracker", "tracker_node", parameters={"image_transport": "compressed"})
    return node, Camera(ros_node, renderer, transports=("compressed",))


def _stamps(collector) -> set[int]:
    return {_stamp_ns(message) for message in collector.snapshot()}


def _track_in_lockstep(camera: Camera, pixels: np.ndarray, codec: str, joint_states: dict, frames: int):
    """Publish ``frames`` frames of ``pixels``, each raw and compressed with ``codec`` under one stamp, the
    next only once every tracker's joint state (``joint_states``: name -> collector) carries the stamp. A
    frame is republished until then: a tracker that has it drops the repeat (same stamp: a duplicate frame),
    one that missed it (best-effort QoS, or no camera_info yet) takes it, so every tracker's filter sees the
    same frames in the same order. Returns {name: {stamp: (flexion, deviation)}}."""
    for _ in range(frames):
        stamp = camera.next_stamp()
        raw = image_message(pixels, "mono8", stamp)
        compressed = compressed_message(pixels, codec, stamp)
        wait_until(
            lambda raw=raw, compressed=compressed, stamp=stamp: (
                camera.publish(raw, compressed)
                or all(stamp in _stamps(collector) for collector in joint_states.values())
            ),
            20.0,
            f"every tracker's joint state stamped {stamp}",
            interval=0.1,
        )
    return {
        name: {_stamp_ns(message): tuple(message.position) for message in collector.snapshot()}
        for name, collector in joint_states.items()
    }


def _raw_and_compressed_trackers(launch_node, ros_node, renderer):
    """Two trackers on one camera: ``compressed`` (image_transport:=compressed, the default names) and
    ``raw``, the reference, under another node name with its joint states moved to /raw/wrist/joint_states."""
    compressed = launch_node("aruco_tracker", "tracker_node", parameters={"image_transport": "compressed"})
    raw = launch_node(
        "aruco_tracker",
        "tracker_node",
        name="raw_tracker",
        remappings={"wrist/joint_states": "/raw/wrist/joint_states"},
    )
    joint_states = {
        "compressed": ros_node.collect(JointState, "/wrist/joint_states"),
        "raw": ros_node.collect(JointState, "/raw/wrist/joint_states"),
    }
    camera = Camera(ros_node, renderer, transports=("raw", "compressed"), trackers=2)
    return (compressed, raw), camera, joint_states


def test_png_compressed_images_are_tracked_exactly_like_raw_ones(launch_node, ros_node, renderer):
    """PNG is lossless: the compressed tracker decodes the very pixels of the raw one and, frame for frame
    (12 frames: a full search and tracked frames), publishes the same angles with the same stamps."""
    nodes, camera, joint_states = _raw_and_compressed_trackers(launch_node, ros_node, renderer)
    pixels = renderer.render(FLEXION, DEVIATION)
    angles = _track_in_lockstep(camera, pixels, "png", joint_states, frames=12)
    assert angles["compressed"].keys() == angles["raw"].keys() and len(angles["raw"]) == 12
    for stamp, raw in angles["raw"].items():
        assert angles["compressed"][stamp] == pytest.approx(raw, abs=1e-9)
    assert angles["raw"][max(angles["raw"])] == pytest.approx((FLEXION, DEVIATION), abs=math.radians(0.5))
    assert all(node.alive for node in nodes)
    assert "/camera/image_raw/compressed (compressed transport, CompressedImage)" in nodes[0].log()
    assert "/camera/image_raw (raw transport, Image)" in nodes[1].log()


def test_jpeg_compressed_images_are_tracked_within_a_tenth_of_a_degree_of_raw_ones(
    launch_node, ros_node, renderer
):
    """JPEG at quality 95 (compressed_image_transport's default, OpenCV's too) moves the marker edges a
    little. Measured with the node's settings, the same frames raw and as JPEG: at most
    0.015 deg here (this pose, 12 frames), 0.027 deg over 5 poses from -45 to +45 deg x 30 frames; that is
    about what one raw image gives between a full search and a tracked frame (0.028 deg). Bound: 0.1 deg
    per frame, a fifth of the tracker's 0.5 deg accuracy checks above, several times the measured worst."""
    nodes, camera, joint_states = _raw_and_compressed_trackers(launch_node, ros_node, renderer)
    pixels = renderer.render(FLEXION, DEVIATION)
    angles = _track_in_lockstep(camera, pixels, "jpeg", joint_states, frames=12)
    assert angles["compressed"].keys() == angles["raw"].keys()
    for stamp, raw in angles["raw"].items():
        assert angles["compressed"][stamp] == pytest.approx(raw, abs=math.radians(0.1))
    assert all(node.alive for node in nodes)


def test_corrupt_compressed_images_are_refused_and_the_node_keeps_tracking(
    compressed_tracker, ros_node, renderer
):
    """A truncated PNG, then PNG bytes said to be JPEG: each refused, counted and named on /diagnostics
    (refused_images, as a bad raw Image is); the next good image is tracked."""
    node, camera = compressed_tracker
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    joint_states = ros_node.collect(JointState, "/wrist/joint_states")
    pixels = renderer.render(FLEXION, DEVIATION)
    truncated = compressed_message(pixels, "png", camera.next_stamp())
    truncated.data = bytes(truncated.data)[: len(truncated.data) // 2]
    mislabelled = compressed_message(pixels, "png", camera.next_stamp())
    mislabelled.format = "mono8; jpeg compressed mono8"

    for count, bad, reason in (
        (1, truncated, "did not decode as PNG: truncated or corrupt"),
        (2, mislabelled, "names JPEG but the data is a PNG stream"),
    ):

        def refused(count=count, reason=reason):
            values = diagnostic_values(diagnostics)
            if values and int(values.get("refused_images", "0")) >= count:
                return values if reason in values["last_refused_images"] else None
            return None

        values = publish_until(
            camera, lambda bad=bad: bad, refused, f"a refused image ({reason}) on /diagnostics"
        )
        assert values["last_refused_images"].startswith("/camera/image_raw/compressed refused: ")
    assert values["image_topic"] == "/camera/image_raw/compressed"
    assert values["tracked"] == "0" and joint_states.snapshot() == []
    assert node.alive

    publish_until(
        camera,
        lambda: compressed_message(pixels, "png", camera.next_stamp()),
        lambda: bool(joint_states.snapshot()),
        "joint states after the corrupt compressed images",
    )
    assert joint_states.snapshot()[-1].position[0] == pytest.approx(FLEXION, abs=math.radians(0.5))


def test_a_duplicate_compressed_frame_is_processed_once(compressed_tracker, ros_node, renderer):
    """The same stamp again is a duplicate whatever the transport: one joint state, counted on /diagnostics."""
    _, camera = compressed_tracker
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    joint_states = ros_node.collect(JointState, "/wrist/joint_states")
    frame = compressed_message(renderer.render(FLEXION, DEVIATION), "jpeg", camera.next_stamp())

    def duplicates():
        values = diagnostic_values(diagnostics)
        return values if values and int(values.get("duplicate_frames", "0")) >= 2 else None

    publish_until(camera, lambda: frame, duplicates, "2 duplicate frames in /diagnostics")
    assert [_stamp_ns(message) for message in joint_states.snapshot()] == [_stamp_ns(frame)]


def test_image_transport_is_read_only_and_checked_at_start(compressed_tracker, launch_node, ros_node):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    request = SetParameters.Request()
    request.parameters = [
        Parameter(
            name="image_transport",
            value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="raw"),
        )
    ]
    response = ros_node.call(SetParameters, "/aruco_tracker/set_parameters", request, timeout=20.0)
    assert not response.results[0].successful
    assert "read-only" in response.results[0].reason

    bad = launch_node(
        "aruco_tracker", "tracker_node", name="theora_tracker", parameters={"image_transport": "theora"}
    )
    wait_until(lambda: not bad.alive, 30.0, "the tracker with image_transport theora to stop")
    assert bad.popen.returncode == 2
    assert "image_transport 'theora' is not supported; expected one of raw, compressed" in bad.log()


def test_a_remapped_image_topic_takes_its_compressed_sibling_along(launch_node, ros_node, renderer):
    """As image_transport names it: the base topic resolved (here remapped to /usb_cam/image_raw) plus
    /compressed."""
    node = launch_node(
        "aruco_tracker",
        "tracker_node",
        parameters={"image_transport": "compressed"},
        remappings={"camera/image_raw": "/usb_cam/image_raw"},
    )
    joint_states = ros_node.collect(JointState, "/wrist/joint_states")
    info_pub = ros_node.publisher(CameraInfo, "/camera/camera_info", qos_profile_sensor_data)
    image_pub = ros_node.publisher(CompressedImage, "/usb_cam/image_raw/compressed", qos_profile_sensor_data)
    ros_node.wait_for_subscribers(image_pub, timeout=20.0)
    info, stamp = camera_info(renderer), [1_000_000_000]
    pixels = renderer.render(FLEXION, DEVIATION)

    def step():
        stamp[0] += 33_333_333
        info_pub.publish(info)
        image_pub.publish(compressed_message(pixels, "png", stamp[0]))
        return joint_states.snapshot()

    wait_until(step, 20.0, "joint states from /usb_cam/image_raw/compressed", interval=0.05)
    assert "/usb_cam/image_raw/compressed (compressed transport" in node.log()


# -- names ---------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("transport", "image_topic", "msg_type"),
    [
        ("raw", "/left/camera/image_raw", "Image"),
        ("compressed", "/left/camera/image_raw/compressed", "CompressedImage"),
    ],
)
def test_a_namespace_moves_every_topic_of_the_tracker(
    launch_node, ros_node, renderer, transport, image_topic, msg_type
):
    """Every name is relative: under __ns:=/left the tracker reads /left/camera/image_raw (or its
    /compressed sibling) and /left/camera/camera_info, publishes /left/wrist/joint_states, /left/aruco/markers
    and /left/diagnostics, nothing at the root, and its start line says where it waits for images."""
    node = launch_node(
        "aruco_tracker",
        "tracker_node",
        parameters={"image_transport": transport},
        remappings={"__ns": "/left"},
    )
    joint_states = ros_node.collect(JointState, "/left/wrist/joint_states")
    markers = ros_node.collect(ArucoMarkers, "/left/aruco/markers")
    diagnostics = ros_node.collect(DiagnosticArray, "/left/diagnostics")
    root_joint_states = ros_node.collect(JointState, "/wrist/joint_states")
    camera = Camera(ros_node, renderer, namespace="/left", transports=(transport,))
    pixels = renderer.render(FLEXION, DEVIATION)

    def make_image():
        if transport == "compressed":
            return compressed_message(pixels, "png", camera.next_stamp())
        return image_message(pixels, "mono8", camera.next_stamp())

    publish_until(
        camera,
        make_image,
        lambda: joint_states.snapshot() and markers.snapshot(),
        "joint states and markers under /left",
    )
    assert joint_states.snapshot()[-1].position[0] == pytest.approx(FLEXION, abs=math.radians(0.5))
    values = diagnostic_values(diagnostics) or wait_until(
        lambda: diagnostic_values(diagnostics), 10.0, "/left/diagnostics"
    )
    assert values["image_topic"] == image_topic
    graph = ros_node.node
    for topic in (image_topic, "/left/camera/camera_info"):
        found = [(s.node_namespace, s.node_name) for s in graph.get_subscriptions_info_by_topic(topic)]
        assert found == [("/left", "aruco_tracker")], f"{topic}: {found}"
    for topic in (
        "/left/wrist/joint_states",
        "/left/aruco/markers",
        "/left/aruco/debug_image",
        "/left/diagnostics",
    ):
        found = [(p.node_namespace, p.node_name) for p in graph.get_publishers_info_by_topic(topic)]
        assert found == [("/left", "aruco_tracker")], f"{topic}: {found}"
    tracker_topics = {
        name
        for name, _ in graph.get_publisher_names_and_types_by_node("aruco_tracker", "/left")
        + graph.get_subscriber_names_and_types_by_node("aruco_tracker", "/left")
    }
    assert all(name.startswith("/left/") for name in tracker_topics - {"/rosout", "/parameter_events"}), (
        sorted(tracker_topics)
    )
    assert root_joint_states.snapshot() == []
    start_line = f"tracking the wrist's marker bodies in {image_topic} ({transport} transport, {msg_type})"
    assert start_line in node.log()
    assert "waiting for /left/camera/camera_info" in node.log()


def test_a_camera_that_stops_is_an_error_on_diagnostics_within_a_second(tracker, ros_node, renderer):
    """Issue 13: a dead peer shows as ERROR within 1 s. The tracker's peer is the camera (under sim time, the
    simulator): once images have come, image_timeout (0.5 s) without one is reported at once, not at the next
    diagnostics period, with how long the silence had lasted when it was reported."""
    import re

    node, camera = tracker
    joint_states = ros_node.collect(JointState, "/wrist/joint_states")
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")

    def make_image():
        return image_message(renderer.render(FLEXION, DEVIATION), "mono8", camera.next_stamp())

    publish_until(camera, make_image, lambda: len(joint_states.snapshot()) >= 3, "3 joint states")
    seen = len(diagnostics.snapshot())

    def tracker_status(array):
        return next((s for s in array.status if s.name.startswith("aruco_tracker:")), None)

    def first_error():
        for array in diagnostics.snapshot()[seen:]:
            status = tracker_status(array)
            if status is not None and status.level == DiagnosticStatus.ERROR:
                return status
        return None

    error = wait_until(first_error, 10.0, "an ERROR from the tracker once the images stop")
    assert "no image on /camera/image_raw for" in error.message, error.message
    silence = float(re.search(r"for ([0-9.]+) s", error.message).group(1))
    assert 0.5 <= silence < 1.0, error.message  # reported when the silence began to count, not a period later
    assert node.alive
    # The camera comes back: the error clears.
    seen = len(diagnostics.snapshot())

    def recovered():
        camera.publish(make_image())
        statuses = [tracker_status(a) for a in diagnostics.snapshot()[seen:]]
        return any(s is not None and s.level != DiagnosticStatus.ERROR for s in statuses)

    wait_until(
        recovered, 10.0, "the tracker's diagnostics out of ERROR once images come again", interval=0.05
    )


def test_a_wrist_description_that_does_not_load_is_named_at_start_and_refused_at_run_time(
    launch_node, ros_node, tmp_path
):
    """The tracker's discs come from the wrist description (wrist_config): a missing file stops the start with
    its name and why; a bad one set at run time is refused with the reason and nothing changes."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, SetParameters

    missing = tmp_path / "no_such_wrist.yaml"
    bad = launch_node(
        "aruco_tracker", "tracker_node", name="bad_wrist", parameters={"wrist_config": str(missing)}
    )
    wait_until(lambda: not bad.alive, 30.0, "the tracker with a missing wrist_config to stop")
    assert bad.popen.returncode == 2, bad.log()
    assert f"wrist configuration {missing}: cannot be read" in bad.log()
    assert "Traceback" not in bad.log()

    launch_node("aruco_tracker", "tracker_node")
    broken = tmp_path / "broken.yaml"
    broken.write_text("geometry: {n_discs: 1}\n")
    request = SetParameters.Request(
        parameters=[
            Parameter(
                name="wrist_config",
                value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=str(broken)),
            )
        ]
    )
    response = ros_node.call(SetParameters, "/aruco_tracker/set_parameters", request, timeout=30.0)
    assert not response.results[0].successful
    assert "n_discs must be >= 2" in response.results[0].reason, response.results[0].reason
    values = ros_node.call(
        GetParameters,
        "/aruco_tracker/get_parameters",
        GetParameters.Request(names=["wrist_config"]),
        timeout=20.0,
    )
    assert values.values[0].string_value == ""
