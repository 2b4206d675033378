"""The sim node's parameters: names, meanings, ranges, the rules between them (the defaults live in
config/wrist_sim.yaml)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from wrist_parameters.specs import ParameterSpec, ordered

SPECS = (
    ParameterSpec(
        "step",
        "plant integration step; /clock advances by it",
        minimum=1e-4,
        maximum=0.02,
        unit="s",
        read_only=True,
    ),
    ParameterSpec(
        "real_time_factor",
        "simulated seconds per wall second (0 = as fast as possible)",
        minimum=0.0,
        maximum=100.0,
    ),
    ParameterSpec(
        "diagnostics_period",
        "period of /diagnostics (wall time)",
        minimum=0.05,
        maximum=1.0,
        unit="s",
        read_only=True,
    ),
    ParameterSpec(
        "camera_rate",
        "camera frames per simulated second",
        minimum=1.0,
        maximum=200.0,
        unit="Hz",
        read_only=True,
    ),
    ParameterSpec("link_path", "stable path of the emulated serial port", kind="string", read_only=True),
    ParameterSpec("wrist_config", "plant's wrist_model YAML; empty = default", kind="string", read_only=True),
    ParameterSpec("layout", "marker layout to render; empty = default", kind="string", read_only=True),
    ParameterSpec(
        "spring_rate_factor", "plant spring rate / nominal", minimum=0.1, maximum=10.0, read_only=True
    ),
    ParameterSpec("hand_mass_factor", "plant hand mass / nominal", minimum=0.0, maximum=10.0, read_only=True),
    ParameterSpec(
        "payload_mass",
        "mass held at the hand's centre of mass (unknown to the controller)",
        minimum=0.0,
        maximum=5.0,
        unit="kg",
        read_only=True,
    ),
    ParameterSpec(
        "noise_sigma", "camera noise", minimum=0.0, maximum=50.0, unit="grey levels", read_only=True
    ),
    ParameterSpec(
        "seed", "seed of the camera noise", kind="int", minimum=0, maximum=2**31 - 1, read_only=True
    ),
    ParameterSpec(
        "lockstep", "advance /clock only when the loop's nodes have answered", kind="bool", read_only=True
    ),
    ParameterSpec(
        "lockstep_timeout",
        "wall time a node in the loop may take to answer before it is named in an error",
        minimum=0.1,
        maximum=600.0,
        unit="s",
    ),
    ParameterSpec(
        "startup_timeout",
        "wall time between errors naming what the rig still waits for at start",
        minimum=1.0,
        maximum=3600.0,
        unit="s",
    ),
    ParameterSpec(
        "discovery_settle",
        "wall time the clock stays at 0 after every node in the loop is seen (they discover each other)",
        minimum=0.0,
        maximum=60.0,
        unit="s",
        read_only=True,
    ),
    ParameterSpec(
        "resend_period",
        "wall time before a frame or /clock possibly lost is sent again",
        minimum=0.01,
        maximum=60.0,
        unit="s",
    ),
    ParameterSpec(
        "tracker_joint_states",
        "topic of the tracker's own joint states (remapped there); relayed to /wrist/joint_states on time",
        kind="string",
        read_only=True,
    ),
    ParameterSpec("start_paused", "hold /clock at 0 until ~/pause false", kind="bool", read_only=True),
    ParameterSpec(
        "camera_latency",
        "sim time from exposure to image (a whole number of steps)",
        minimum=0.0,
        maximum=1.0,
        unit="s",
        read_only=True,
    ),
    ParameterSpec(
        "tracking_latency",
        "sim time from image to joint state (the tracker's compute time on the rig; whole steps)",
        minimum=0.0,
        maximum=1.0,
        unit="s",
        read_only=True,
    ),
    ParameterSpec(
        "command_latency",
        "sim time from a command to its targets in force at the device (whole steps)",
        minimum=0.0,
        maximum=1.0,
        unit="s",
        read_only=True,
    ),
    ParameterSpec(
        "control_period",
        "the controller's timer period, 1/rate (the ticks the lockstep waits for; whole steps)",
        minimum=1e-4,
        maximum=1.0,
        unit="s",
        read_only=True,
    ),
    ParameterSpec(
        "clock_period",
        "sim time between /clock messages (whole steps, a divisor of control_period)",
        minimum=1e-4,
        maximum=1.0,
        unit="s",
        read_only=True,
    ),
    ParameterSpec(
        "firmware_watchdog",
        "watchdog of the emulated firmware (sim time)",
        minimum=0.05,
        maximum=5.0,
        unit="s",
        read_only=True,
    ),
)

#: What must hold between them. A wait re-sends what may have been lost every resend_period until its
#: deadline: with a period as long as the deadline nothing is ever re-sent, and one lost /clock or frame
#: holds the rig until the deadline (at start, where the wait is retried, for good).
RULES = (
    ordered("resend_period", "lockstep_timeout", unit="s"),
    ordered("resend_period", "startup_timeout", unit="s"),
)


def plant_mismatch(parameters: Mapping[str, Any]) -> dict[str, float]:
    """The plant's config entries the rig scales (RigConfig.mismatch) from spring_rate_factor and
    hand_mass_factor; a factor of 1 is the nominal plant and gives no entry."""
    mismatch = {}
    if parameters["spring_rate_factor"] != 1.0:
        mismatch["springs.rate"] = parameters["spring_rate_factor"]
    if parameters["hand_mass_factor"] != 1.0:
        mismatch["hand.mass"] = parameters["hand_mass_factor"]
    return mismatch
