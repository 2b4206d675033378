"""What the model node draws in RViz, as plain geometry (ROS-free): the discs, the backbone and the tendons
of one configuration of the wrist. ``model_node`` turns each ``Shape`` into a visualization_msgs/Marker in
its base frame; nothing here knows ROS.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .se3 import log_so3

CYLINDER, LINE_STRIP = "cylinder", "line_strip"  # the kinds of shape (Marker.CYLINDER, Marker.LINE_STRIP)
DISC_COLOR = (0.9, 0.9, 0.85, 0.8)  # r, g, b, a in [0, 1]
BACKBONE_COLOR, BACKBONE_WIDTH = (0.2, 0.0, 0.0, 1.0), 0.003  # m
TENDON_COLOR, TENDON_WIDTH = (0.9, 0.3, 0.1, 1.0), 0.0015  # m


@dataclass(frozen=True)
class Shape:
    """One marker: a cylinder at ``pose``, or a line strip through ``points`` (the pose then the identity)."""

    namespace: str
    id: int
    kind: str  # CYLINDER or LINE_STRIP
    scale: tuple[float, float, float]  # m: a cylinder's diameters x, y and height z; a line's width in x
    color: tuple[float, float, float, float]  # r, g, b, a in [0, 1]
    pose: np.ndarray = field(default_factory=lambda: np.eye(4))  # 4×4 in the base frame
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # (m, 3) in the base frame, m


def wrist_geometry(model, q: np.ndarray) -> dict[str, np.ndarray] | None:
    """Disc poses (n, 4, 4), backbone points (N, 3) at the grid nodes and tendon paths (5, N, 3) of ``model``
    (a ``WristModel``) at ``q``, in the base frame (m); None if any of it is not finite (or q is not), so
    that no marker ever carries a non-finite point."""
    try:
        kin = model.kinematics(q)
        backbone = kin.g[:, :3, 3]
        offsets = [t.offset(model.grid.s) for t in model.tendons]  # (N, 3) each, section frame
        paths = np.stack([backbone + np.einsum("nij,nj->ni", kin.g[:, :3, :3], d) for d in offsets])
        geometry = {"discs": model.disc_poses(q), "backbone": backbone, "tendons": paths}
    except (ValueError, ArithmeticError):  # a q that is not finite
        return None
    return geometry if all(np.all(np.isfinite(v)) for v in geometry.values()) else None


def wrist_shapes(geometry: dict[str, np.ndarray], disc_radius: float, disc_thickness: float) -> list[Shape]:
    """The markers of ``wrist_geometry``: a cylinder per disc (namespace "discs", diameter 2 × disc_radius,
    height disc_thickness, m), the backbone (one line strip, "backbone") and a line strip per tendon
    ("tendons"), numbered from 0 in each namespace."""
    diameter = 2.0 * float(disc_radius)
    shapes = [
        Shape("discs", i, CYLINDER, (diameter, diameter, float(disc_thickness)), DISC_COLOR, pose=g)
        for i, g in enumerate(geometry["discs"])
    ]
    shapes.append(
        Shape(
            "backbone", 0, LINE_STRIP, (BACKBONE_WIDTH, 0.0, 0.0), BACKBONE_COLOR, points=geometry["backbone"]
        )
    )
    shapes += [
        Shape("tendons", i, LINE_STRIP, (TENDON_WIDTH, 0.0, 0.0), TENDON_COLOR, points=path)
        for i, path in enumerate(geometry["tendons"])
    ]
    return shapes


def quaternion(rotation: np.ndarray) -> tuple[float, float, float, float]:
    """(w, x, y, z) of a rotation matrix, by its rotation vector ω = θ a: (cos θ/2, sin θ/2 a)."""
    omega = log_so3(rotation)
    angle = float(np.linalg.norm(omega))
    axis = omega / angle if angle > 1e-12 else np.zeros(3)
    x, y, z = (float(v) for v in axis * np.sin(angle / 2))
    return float(np.cos(angle / 2)), x, y, z
