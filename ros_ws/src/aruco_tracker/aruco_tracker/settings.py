"""The tracker node's parameters (ROS-free): the specs, the rules between them, where their defaults live, and
the tracker a set of values builds.

The node declares these (wrist_parameters) and, for every accepted change, runs on a tracker that
:func:`build_tracker` made from the whole candidate (a bad layout or setting raises ValueError with the reason
before anything is swapped).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields
from typing import Any

from aruco_tracker.detection import CORNER_REFINEMENT, DetectorSettings
from aruco_tracker.gates import GateSettings
from aruco_tracker.layout import default_layout_path, load_layout
from aruco_tracker.tracker import FilterSettings, WristTracker
from wrist_model.description import WristDescription
from wrist_parameters.specs import ParameterSpec, load_defaults, ordered

NODE_NAME = "aruco_tracker"
#: image_transport's transports the node can subscribe with (the parameter's name and values are
#: image_transport's own: raw is camera/image_raw, compressed its camera/image_raw/compressed sibling)
IMAGE_TRANSPORTS = ("raw", "compressed")


def _transport_supported(values: Mapping[str, Any]) -> str | None:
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


def installed_defaults() -> dict:
    """The package's config/aruco_tracker.yaml (installed share copy, else source), checked against SPECS."""
    return load_defaults(default_layout_path().parent / "aruco_tracker.yaml", NODE_NAME, SPECS)


def _fields_of(settings_class: type, values: Mapping[str, Any]) -> dict[str, Any]:
    """The values named like ``settings_class``'s fields: its settings are the node's parameters of the same
    names (the others keep their defaults)."""
    return {field.name: values[field.name] for field in fields(settings_class) if field.name in values}


def build_tracker(values: Mapping[str, Any]) -> WristTracker:
    """A tracker of the layout and settings ``values`` name (every spec of SPECS); ValueError (LayoutError
    is one) with the reason when they cannot make one."""
    try:
        layout_path = values["layout_file"] or str(default_layout_path())
        layout = load_layout(layout_path, WristDescription.load(values["wrist_config"] or None))
        detector = DetectorSettings(dictionary=layout.dictionary, **_fields_of(DetectorSettings, values))
        filtering = FilterSettings(**_fields_of(FilterSettings, values))
        gates = GateSettings(**_fields_of(GateSettings, values))
        return WristTracker(layout, detector, filtering, gates, values["max_principal_point_offset"])
    except TypeError as error:  # a setting of the wrong type deep in OpenCV's parameters
        raise ValueError(str(error)) from None
