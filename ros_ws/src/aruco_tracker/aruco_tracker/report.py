"""What the tracker reports on /diagnostics, as plain data: computed without ROS from its counters and windows.

Levels, the first that applies:

- ERROR: images came and then stopped for longer than image_timeout (steady time: the camera, or under sim
  time the simulator, has stopped); the last image is of another size than the camera model.
- WARN: no valid camera_info yet (or the last one was refused: it is named); no image yet; both bodies not
  tracked for longer than lost_warn_after (or never), saying whether the last fit was rejected or which
  bodies were lost; fits rejected by the gates since the last report (counted by reason).
- OK otherwise: tracking base and hand.

Every counter is reported (``COUNTERS``), and for each that counts a refusal the last message that
incremented it (``last_<counter>``), so nothing refused goes unseen. :class:`ImageWatch` decides when the
camera's silence starts and ends (the node logs both and reports at once).
"""

from __future__ import annotations

import enum
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from aruco_tracker.gates import REASONS
from aruco_tracker.tracker import TrackResult

#: every counter on /diagnostics, in its order there
COUNTERS = (
    "frames",
    "tracked",
    "refused_images",
    "refused_camera_info",
    "no_camera_info",
    "camera_mismatch",
    "tracking_errors",
    "duplicate_frames",
    "debug_images",
    *(f"rejected_{reason}" for reason in REASONS),
)
#: frames the detection rate, the mean reprojection error and the latencies are taken over
WINDOW = 100


class Level(enum.IntEnum):
    """diagnostic_msgs/DiagnosticStatus's levels (the same numbers)."""

    OK = 0
    WARN = 1
    ERROR = 2


@dataclass(frozen=True)
class Report:
    level: Level
    message: str
    values: list[tuple[str, str]]  # key/values in their order on /diagnostics


def _window() -> deque:
    return deque(maxlen=WINDOW)


@dataclass
class TrackingStats:
    """What the node has seen since it started: counters, the last refusals, windows of the last frames."""

    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(COUNTERS, 0))
    last_errors: dict[str, str] = field(
        default_factory=dict
    )  # counter -> the last message that incremented it
    rejections: dict[str, int] = field(
        default_factory=dict
    )  # reason -> frames rejected since the last report
    latencies: deque = field(default_factory=_window)  # s from an image's callback to its outputs
    reprojection: deque = field(default_factory=_window)  # px: the worse body's fit error of a tracked frame
    detections: deque = field(default_factory=_window)  # 1 if both bodies were found in a frame, else 0
    last_tracked: float | None = None  # steady time (s) of the last frame with both bodies
    last_result: TrackResult | None = None
    camera_mismatch: str | None = None  # why the last image was not tracked with the camera model

    def refuse(self, counter: str, text: str) -> str:
        """Count a refusal under ``counter`` (one of COUNTERS) and keep ``text`` as its last; returns it."""
        self.counts[counter] += 1
        self.last_errors[counter] = text
        return text

    def take_rejections(self) -> dict[str, int]:
        """The rejections by reason since the last call (each report covers those since the one before)."""
        rejections, self.rejections = self.rejections, {}
        return rejections


class ImageWatch:
    """Whether images have stopped: they came, then none for longer than a timeout (steady time, s)."""

    def __init__(self, image_topic: str) -> None:
        self.image_topic = image_topic
        self.last_image: float | None = None
        self.stopped = False

    def image(self, now: float) -> None:
        self.last_image = now

    def silent_for(self, now: float, timeout: float) -> float | None:
        """Seconds since the last image, if images have come and stopped for longer than ``timeout``."""
        if self.last_image is None:
            return None
        silent = now - self.last_image
        return silent if silent > timeout else None

    def check(self, now: float, timeout: float) -> tuple[Level, str] | None:
        """The line to log when the silence starts (ERROR) or ends (OK), else None."""
        silent = self.silent_for(now, timeout)
        if silent is not None and not self.stopped:
            self.stopped = True
            return Level.ERROR, (
                f"no image on {self.image_topic} for {silent:.2f} s: is the camera (or the simulator) running?"
            )
        if silent is None and self.stopped:
            self.stopped = False
            return Level.OK, f"images on {self.image_topic} again"
        return None


def _status(
    stats: TrackingStats,
    lost_for: float | None,
    silent_for: float | None,
    camera_known: bool,
    lost_warn_after: float,
    rejected: str,
    image_topic: str,
    camera_info_topic: str,
) -> tuple[Level, str]:
    """The level and message: the first of the module docstring's cases that applies."""
    if silent_for is not None:
        return Level.ERROR, (
            f"no image on {image_topic} for {silent_for:.2f} s: is the camera (or the simulator) running? "
            "No wrist angles published"
        )
    if not camera_known:
        message = f"waiting for a valid {camera_info_topic}"
        if "refused_camera_info" in stats.last_errors:
            message += f" (last {stats.last_errors['refused_camera_info']})"
        return Level.WARN, message
    if stats.camera_mismatch is not None:
        return Level.ERROR, stats.camera_mismatch
    if stats.counts["frames"] == 0:
        return Level.WARN, f"no images on {image_topic} yet"
    last = stats.last_result
    if lost_for is None or lost_for > lost_warn_after:
        if last is not None and last.rejection is not None:
            return Level.WARN, f"fit rejected ({last.rejection}): no wrist angles published"
        lost = last.lost_bodies if last is not None else ["base", "hand"]
        return Level.WARN, f"body lost ({', '.join(lost) or 'image refused'}): no wrist angles published"
    if rejected:
        return Level.WARN, (
            f"tracking, but fits rejected since the last report ({rejected}): no joint state for those frames"
        )
    return Level.OK, "tracking base and hand"


def tracker_report(
    stats: TrackingStats,
    now: float,
    *,
    image_topic: str,
    camera_info_topic: str,
    camera_known: bool,
    silent_for: float | None,
    lost_warn_after: float,
    rejections: Mapping[str, int],
) -> Report:
    """Level, one-line message and key/values for the tracker's DiagnosticStatus.

    ``now`` and ``stats.last_tracked`` are on the steady clock (s); ``silent_for`` is ImageWatch's;
    ``rejections`` the gates' rejections by reason since the last report (``stats.take_rejections()``).
    """
    lost_for = None if stats.last_tracked is None else now - stats.last_tracked
    rejected = ", ".join(f"{reason} {count}" for reason, count in rejections.items())
    level, message = _status(
        stats, lost_for, silent_for, camera_known, lost_warn_after, rejected, image_topic, camera_info_topic
    )
    last = stats.last_result
    latencies = np.array(stats.latencies) * 1e3 if stats.latencies else np.zeros(1)
    mean_reprojection = np.mean(stats.reprojection) if stats.reprojection else float("nan")
    torsion = f"{last.angles.torsion:.5f}" if last is not None and last.angles is not None else "unknown"
    values = [
        ("image_topic", image_topic),
        ("torsion_rad", torsion),  # ω_z of the last measurement (DESIGN.md §2: reported separately)
        ("detection_rate", f"{np.mean(stats.detections) if stats.detections else 0.0:.3f}"),
        ("reprojection_error_px", f"{mean_reprojection:.3f}"),
        ("latency_mean_ms", f"{latencies.mean():.2f}"),
        ("latency_max_ms", f"{latencies.max():.2f}"),
        *((key, str(value)) for key, value in stats.counts.items()),
        *((f"last_{counter}", text) for counter, text in stats.last_errors.items()),
    ]
    return Report(level, message, values)
