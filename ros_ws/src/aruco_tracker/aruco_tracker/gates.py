"""Gates on every frame's fits (ROS-free): a pose that fails one is rejected, never reported as the wrist's.

``WristTracker.process`` applies them in this order and gives the first failure as ``TrackResult.rejection``:

- ``reprojection``: a body's ``BodyPose.fit_error`` (its markers' RMS reprojection error, weighted as in the
  fit and corrected for the six fitted pose parameters, px) above ``max_reprojection_error``: corners that
  no rigid pose of the body explains (a partly hidden marker, a camera model that does not fit the image);
- ``range``: flexion or deviation beyond ``wrist_limit + range_margin``, or a torsion (ω_z, which the wrist
  barely has) beyond ``max_torsion``: the other solution of an ambiguous single-marker view lands there
  (tens of degrees of torsion, 80–110° of bend on the renders);
- ``jump``: the wrist's rotation since the last accepted measurement larger than ``max_wrist_rate`` times
  the time between them plus ``jump_tolerance``. The allowance grows with the time since that measurement, so
  after a run of rejections any pose is accepted again (after π / max_wrist_rate at most): a wrong accepted
  pose cannot lock the tracker out.

A rejected frame gives no angles (no joint state), does not feed the filter, and its poses seed nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aruco_tracker.angles import WristAngles
from aruco_tracker.pose import BodyPose, rotation_between

#: rejection reasons, in the order the gates are applied
REASONS = ("reprojection", "range", "jump")


@dataclass(frozen=True)
class GateSettings:
    """Thresholds of the gates (px, rad, rad/s); the node's parameters of the same names."""

    max_reprojection_error: float = 1.0  # px, BodyPose.fit_error
    wrist_limit: float = float(np.radians(50.0))  # rad: the wrist's range (wrist_control.trajectories.LIMIT)
    range_margin: float = float(np.radians(25.0))  # rad beyond wrist_limit still accepted (overshoot)
    max_torsion: float = float(np.radians(10.0))  # rad of |ω_z|
    max_wrist_rate: float = 5.0  # rad/s: the fastest rotation of the wrist between frames
    jump_tolerance: float = float(np.radians(3.0))  # rad added to max_wrist_rate · Δt (measurement noise)


def validate_gates(settings: GateSettings) -> None:
    """Raise ValueError naming the first setting out of its range."""
    positive = {
        "max_reprojection_error": settings.max_reprojection_error,
        "wrist_limit": settings.wrist_limit,
        "max_torsion": settings.max_torsion,
        "max_wrist_rate": settings.max_wrist_rate,
    }
    for name, value in positive.items():
        if not (np.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} {value}: expected a finite value > 0")
    for name, value in {
        "range_margin": settings.range_margin,
        "jump_tolerance": settings.jump_tolerance,
    }.items():
        if not (np.isfinite(value) and value >= 0.0):
            raise ValueError(f"{name} {value}: expected a finite value >= 0")


@dataclass(frozen=True)
class Rejection:
    """Why a frame's fit was rejected: ``reason`` (one of ``REASONS``) and what was measured."""

    reason: str
    detail: str

    def __str__(self) -> str:
        return f"{self.reason}: {self.detail}"


def check_body(pose: BodyPose, settings: GateSettings) -> Rejection | None:
    """The reprojection gate of one body's fit."""
    error = pose.fit_error
    if error <= settings.max_reprojection_error:
        return None
    return Rejection(
        "reprojection",
        f"{pose.name} fit error {error:.2f} px over markers {list(pose.marker_ids)} "
        f"> max_reprojection_error {settings.max_reprojection_error:.2f} px",
    )


def check_range(angles: WristAngles, settings: GateSettings) -> Rejection | None:
    """The range gate of a wrist measurement."""
    limit = settings.wrist_limit + settings.range_margin
    for name, value in (("flexion", angles.flexion), ("deviation", angles.deviation)):
        if not abs(value) <= limit:
            return Rejection(
                "range",
                f"{name} {np.degrees(value):+.1f} deg beyond the wrist's ±{np.degrees(limit):.1f} deg "
                "(wrist_limit + range_margin)",
            )
    if not abs(angles.torsion) <= settings.max_torsion:
        return Rejection(
            "range",
            f"torsion {np.degrees(angles.torsion):+.1f} deg beyond max_torsion "
            f"{np.degrees(settings.max_torsion):.1f} deg",
        )
    return None


def check_jump(
    angles: WristAngles,
    stamp: float,
    previous: WristAngles | None,
    previous_stamp: float,
    settings: GateSettings,
) -> Rejection | None:
    """The consistency gate against the last accepted measurement (``previous``, at ``previous_stamp``); none
    when there is none, or when time went back (a replay restarted, a simulation reset): nothing to judge by."""
    if previous is None or stamp < previous_stamp:
        return None
    interval = stamp - previous_stamp
    allowed = settings.max_wrist_rate * interval + settings.jump_tolerance
    turned = rotation_between(previous.T_base_tip[:3, :3], angles.T_base_tip[:3, :3])  # |log(R_prevᵀ R)|
    if turned <= allowed:
        return None
    return Rejection(
        "jump",
        f"wrist turned {np.degrees(turned):.1f} deg in {interval * 1e3:.0f} ms since the last accepted pose "
        f"> {np.degrees(allowed):.1f} deg (max_wrist_rate {settings.max_wrist_rate:g} rad/s + jump_tolerance)",
    )
