"""Fixed transform hand body -> disc 5 from frames taken with the wrist at its neutral (straight) pose.

At the neutral pose T_disc1_disc5 = [I, (0, 0, L)]. With the base body's transform to disc 1 taken from the
layout (the platform's drawing), each frame gives

    T_disc5_hand = (T_cam_base · T_disc1_base⁻¹ · T_disc1_disc5)⁻¹ · T_cam_hand,

so that the frame then reads exactly zero wrist angles. The frames are averaged (chordal mean of the
rotations, mean of the translations) and their spread reported. Only the relative pose of the bodies enters,
so the camera may stand anywhere.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aruco_tracker.geometry import invert, log_so3, mean_rotation, transform
from aruco_tracker.layout import CameraModel, Layout
from aruco_tracker.tracker import WristTracker


class CalibrationError(ValueError):
    """Frames that cannot give a calibration (a body missing in every frame, say)."""


@dataclass(frozen=True)
class HandCalibration:
    T_disc5_hand: np.ndarray  # 4x4, m
    frames_used: int
    rotation_spread: float  # RMS angle of the frames' rotations about the mean (rad)
    translation_spread: float  # RMS distance of the frames' translations from the mean (m)


def hand_transform_from_neutral(T_cam_base: np.ndarray, T_cam_hand: np.ndarray, layout: Layout) -> np.ndarray:
    """T_disc5_hand that makes one neutral-pose frame read zero angles (see the module docstring)."""
    T_disc1_disc5 = transform(np.eye(3), [0.0, 0.0, layout.wrist.length])
    T_cam_disc5 = T_cam_base @ invert(layout.bodies["base"].T_disc_body) @ T_disc1_disc5
    return invert(T_cam_disc5) @ T_cam_hand


def calibrate_hand(images: list[np.ndarray], layout: Layout, camera: CameraModel) -> HandCalibration:
    """Average T_disc5_hand over neutral-pose grey images; frames missing a body are skipped."""
    estimates = []
    for image in images:
        result = WristTracker(layout).process(image, 0.0, camera)
        if not result.missing_bodies:  # both fits accepted (range and jump gates judge angles, not bodies)
            estimates.append(
                hand_transform_from_neutral(
                    result.bodies["base"].T_cam_body, result.bodies["hand"].T_cam_body, layout
                )
            )
    if not estimates:
        raise CalibrationError(f"none of the {len(images)} frame(s) shows both the base and the hand body")
    rotation = mean_rotation([T[:3, :3] for T in estimates])
    translations = np.array([T[:3, 3] for T in estimates])
    mean_translation = translations.mean(axis=0)
    rotation_spread = np.sqrt(np.mean([np.sum(log_so3(rotation.T @ T[:3, :3]) ** 2) for T in estimates]))
    translation_spread = np.sqrt(np.mean(np.sum((translations - mean_translation) ** 2, axis=1)))
    return HandCalibration(
        transform(rotation, mean_translation),
        len(estimates),
        float(rotation_spread),
        float(translation_spread),
    )
