"""What the model node reports on /diagnostics, computed without ROS from the service's counters and limits.

One status, ``NAME``: OK ("ready") while no request has been refused, WARN once any has, with the count and
the last reason in the message (a refusal is the caller's fault, never the node's, so never an ERROR). Every
counter and limit is among the values, so nothing refused goes unseen.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from .service import RequestLimits, ServiceStats

NAME = "wrist_model: model service"
HARDWARE_ID = "gvs_model"


class Level(enum.IntEnum):
    """diagnostic_msgs/DiagnosticStatus levels."""

    OK = 0
    WARN = 1


@dataclass(frozen=True)
class Report:
    level: Level
    message: str
    values: list[tuple[str, str]]


def service_report(stats: ServiceStats, limits: RequestLimits, n_dof: int) -> Report:
    """Level, one-line message and key/values (durations in ms, limits in N, kg and s) of the service."""
    refused = sum(stats.refused.values())
    message = "ready" if not refused else f"ready; {refused} request(s) refused, last: {stats.last_error}"
    values = {
        "n_dof": n_dof,
        "dynamics_calls": stats.calls["compute_dynamics"],
        "statics_calls": stats.calls["compute_statics"],
        "dynamics_refused": stats.refused["compute_dynamics"],
        "statics_refused": stats.refused["compute_statics"],
        "last_dynamics_ms": 1e3 * stats.last_duration.get("compute_dynamics", float("nan")),
        "last_statics_ms": 1e3 * stats.last_duration.get("compute_statics", float("nan")),
        "max_tension_N": limits.max_tension,
        "max_payload_kg": limits.max_payload_mass,
        "statics_time_budget_s": limits.statics_time_budget,
    }
    level = Level.WARN if refused else Level.OK
    return Report(level, message, [(key, str(value)) for key, value in values.items()])
