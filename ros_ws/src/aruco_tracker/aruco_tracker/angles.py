"""Wrist angles from the two bodies' camera-frame poses (DESIGN.md §2).

T_base_tip = (T_cam_base · T_disc1_base⁻¹)⁻¹ · (T_cam_hand · T_disc5_hand⁻¹), using only the relative pose of
the bodies, so an error in the camera's own placement cancels. ω = log(R_base→tip); flexion = ω_y, deviation =
−ω_x, torsion = ω_z (rad).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aruco_tracker.geometry import invert, log_so3
from aruco_tracker.layout import Layout


@dataclass(frozen=True)
class WristAngles:
    flexion: float  # rad, ω_y
    deviation: float  # rad, −ω_x
    torsion: float  # rad, ω_z
    T_base_tip: np.ndarray  # 4x4, m


def base_to_tip(T_cam_base_body: np.ndarray, T_cam_hand_body: np.ndarray, layout: Layout) -> np.ndarray:
    """T_base_tip from the two bodies' poses and the fixed transforms body -> disc of the layout."""
    return base_to_tip_with(
        T_cam_base_body,
        T_cam_hand_body,
        invert(layout.bodies["base"].T_disc_body),
        invert(layout.bodies["hand"].T_disc_body),
    )


def base_to_tip_with(
    T_cam_base_body: np.ndarray,
    T_cam_hand_body: np.ndarray,
    T_base_body_disc1: np.ndarray,
    T_hand_body_disc5: np.ndarray,
) -> np.ndarray:
    """``base_to_tip`` with the bodies' disc transforms inverted beforehand (they are constants)."""
    return invert(T_cam_base_body @ T_base_body_disc1) @ (T_cam_hand_body @ T_hand_body_disc5)


def angles_from_transform(T_base_tip: np.ndarray) -> WristAngles:
    """Wrist angles of a base->tip transform: ω = log(R), (flexion, deviation, torsion) = (ω_y, −ω_x, ω_z)."""
    omega = log_so3(T_base_tip[:3, :3])
    return WristAngles(float(omega[1]), float(-omega[0]), float(omega[2]), T_base_tip)


def wrist_angles(T_cam_base_body: np.ndarray, T_cam_hand_body: np.ndarray, layout: Layout) -> WristAngles:
    return angles_from_transform(base_to_tip(T_cam_base_body, T_cam_hand_body, layout))
