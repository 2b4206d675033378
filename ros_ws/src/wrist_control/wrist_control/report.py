"""What the controller reports on /diagnostics, computed without ROS from its last step (ROS-free).

Levels, the first that applies:

- ERROR: no control step for STALL_ERROR s of steady time (the loop ticks every 10 ms of its clock: /clock
  stopped, or the node is stuck); holding because a peer is gone (no motor state: the driver; stale joint
  states: the tracker): the loop is open.
- WARN: any other reason the loop is not controlling normally (no joint state yet).
- OK otherwise, holding on request (~/hold) included.

Every counter is reported, and so are the adaptation's and the state estimator's figures when they run.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

OK, WARN, ERROR = 0, 1, 2  # diagnostic_msgs/DiagnosticStatus levels
STALL_ERROR = 0.5  # s (steady) without a control step before it is an ERROR


@dataclass(frozen=True)
class Report:
    level: int
    message: str
    values: list[tuple[str, str]]


def controller_report(
    result,
    law: str,
    counters: Mapping[str, int],
    stalled_for: float | None = None,
    adaptation=None,
    estimator=None,
    last_problem: str = "",
) -> Report:
    """The status of the loop after its last step ``result`` (loop.StepResult, None before the first);
    ``stalled_for``: steady seconds since that step; ``adaptation``/``estimator``: theirs, or None (off)."""
    mode = result.mode if result is not None else "disabled"
    reason = result.reason if result is not None else "no control step yet"
    level = OK if not reason else WARN
    if mode == "hold" and reason:
        # Holding because a peer is gone, not on request (~/hold gives no reason): the loop is open.
        level = ERROR
    if stalled_for is not None and stalled_for > STALL_ERROR:
        level, mode = ERROR, "stalled"
        reason = f"no control step for {stalled_for:.1f} s (is /clock running?)"
    values = [("mode", mode), ("law", law)]
    values += [(key, str(value)) for key, value in counters.items()]
    if result is not None and result.output is not None:
        error = result.desired[0] - result.measured[0]
        values.append(("angle_error_deg", f"{math.degrees(float(np.linalg.norm(error))):.4f}"))
        values.append(("saturated_tendons", str(int(result.output.saturated.sum()))))
    if adaptation is not None:
        estimate = adaptation.estimate
        std = np.sqrt(np.diag(estimate.covariance))
        values += [
            ("spring_rate_scale", f"{estimate.spring_rate_scale:.4f} ± {std[0]:.4f}"),
            ("payload_kg", f"{estimate.payload_mass:.4f} ± {std[1]:.4f}"),
            ("adaptation_samples", str(estimate.samples)),
        ]
    values.append(("estimator", "off" if estimator is None else "on"))
    if estimator is not None:
        counted = estimator.counters
        values += [
            ("estimator_camera_updates", str(counted.camera_updates)),
            ("estimator_motor_updates", str(counted.motor_updates)),
            ("estimator_camera_rejected", str(counted.camera_rejected)),
            ("estimator_camera_too_late", str(counted.camera_too_late)),
            ("estimator_restarts", str(counted.restarts)),
        ]
        if result is not None and result.estimate is not None:
            estimate = result.estimate
            std = np.degrees(np.sqrt(np.diag(estimate.covariance)[:2]))
            values += [
                ("estimate_source", estimate.source),
                ("estimate_angle_std_deg", " ".join(f"{s:.4f}" for s in std)),
                ("proprioception_bias_deg", " ".join(f"{b:.4f}" for b in np.degrees(estimate.bias))),
            ]
        if counted.last_rejection:
            values.append(("estimator_last_rejection", counted.last_rejection))
    if last_problem:
        values.append(("last_refusal", last_problem))
    return Report(level, reason or f"controlling ({mode})", values)
