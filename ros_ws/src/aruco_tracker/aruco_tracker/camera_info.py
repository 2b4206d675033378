"""sensor_msgs/CameraInfo -> CameraModel, ROS-free (duck-typed on the message's fields)."""

from __future__ import annotations

import numpy as np

from aruco_tracker.layout import CameraModel

#: distortion models whose coefficients OpenCV's projection takes as they are
SUPPORTED_MODELS = ("plumb_bob", "rational_polynomial", "")

#: the principal point (cx, cy) may lie at most this fraction of the image's width (height) from the image's
#: centre: calibrated lenses are within a few per cent; intrinsics of another image size are not (those of a
#: 1280x720 camera on 640x480 images put it at the right edge, 0.5 off; of 640x480 on 1280x720, 0.25 off)
MAX_PRINCIPAL_POINT_OFFSET = 0.2


class CameraInfoError(ValueError):
    """A CameraInfo that cannot be used; the message names the field and what was expected."""


class CameraMismatchError(ValueError):
    """A camera model that does not fit the image it would be used on (size, principal point)."""


def principal_point_problem(
    K: np.ndarray, width: int, height: int, max_offset: float = MAX_PRINCIPAL_POINT_OFFSET
) -> str | None:
    """Why K's principal point does not fit a ``width`` x ``height`` image, or None if it does."""
    cx, cy = float(K[0, 2]), float(K[1, 2])
    offset_x = abs(cx - (width - 1) / 2.0) / width
    offset_y = abs(cy - (height - 1) / 2.0) / height
    if offset_x <= max_offset and offset_y <= max_offset:
        return None
    return (
        f"principal point ({cx:.1f}, {cy:.1f}) px is {offset_x:.2f} x {offset_y:.2f} of the {width}x{height} "
        f"image away from its centre (at most {max_offset:.2f} expected): intrinsics of another image size?"
    )


def check_camera_fits(
    camera: CameraModel, width: int, height: int, max_offset: float = MAX_PRINCIPAL_POINT_OFFSET
) -> None:
    """Raise CameraMismatchError unless ``camera`` is a model of ``width`` x ``height`` images (its size, and
    its principal point within ``max_offset`` of the centre)."""
    if (camera.width, camera.height) != (width, height):
        raise CameraMismatchError(
            f"camera model is {camera.width}x{camera.height} but the image is {width}x{height}: "
            "intrinsics of another image size are not used"
        )
    problem = principal_point_problem(camera.K, width, height, max_offset)
    if problem is not None:
        raise CameraMismatchError(f"camera model's {problem}")


def camera_model_from_info(
    info, rectified: bool = False, max_principal_point_offset: float = MAX_PRINCIPAL_POINT_OFFSET
) -> CameraModel:
    """Intrinsics of a CameraInfo: K and D for a raw image, or P's left 3x3 and no distortion for a
    rectified one. Refused (CameraInfoError) unless they are finite and consistent with the message's own
    image size (``principal_point_problem``)."""
    width, height = int(info.width), int(info.height)
    if width <= 0 or height <= 0:
        raise CameraInfoError(
            f"camera_info size {width}x{height} is invalid: the calibrated image size is needed to check the "
            "intrinsics against the images; expected positive width and height"
        )
    if rectified:
        P = np.asarray(info.p, dtype=float)
        if P.size != 12 or not np.all(np.isfinite(P)):
            raise CameraInfoError(
                f"camera_info p has {P.size} entries or non-finite ones; expected 12 finite numbers"
            )
        K = P.reshape(3, 4)[:, :3].copy()
        if abs(P[3]) > 1e-9 or abs(P[7]) > 1e-9:
            raise CameraInfoError(
                "camera_info p has a stereo baseline (Tx or Ty non-zero); expected a left/mono camera"
            )
        D = np.zeros(0)
    else:
        K = np.asarray(info.k, dtype=float)
        if K.size != 9 or not np.all(np.isfinite(K)):
            raise CameraInfoError(
                f"camera_info k has {K.size} entries or non-finite ones; expected 9 finite numbers"
            )
        K = K.reshape(3, 3)
        model = str(info.distortion_model)
        if model not in SUPPORTED_MODELS:
            raise CameraInfoError(
                f"camera_info distortion_model '{model}' is not supported; "
                f"expected plumb_bob or rational_polynomial "
                "(or subscribe to a rectified image with image_is_rectified:=true)"
            )
        D = np.asarray(info.d, dtype=float).reshape(-1)
        if D.size not in (0, 4, 5, 8, 12, 14) or not np.all(np.isfinite(D)):
            raise CameraInfoError(
                f"camera_info d has {D.size} coefficients; expected 0, 4, 5, 8, 12 or 14 finite ones"
            )
    if K[0, 0] <= 0.0 or K[1, 1] <= 0.0 or not np.allclose(K[2], [0.0, 0.0, 1.0]):
        raise CameraInfoError(
            f"camera_info intrinsics {K.tolist()} are invalid; expected fx, fy > 0 and last row 0 0 1"
        )
    problem = principal_point_problem(K, width, height, max_principal_point_offset)
    if problem is not None:
        raise CameraInfoError(f"camera_info {'p' if rectified else 'k'}'s {problem}")
    return CameraModel(K=K, D=D, width=width, height=height, frame_id=str(info.header.frame_id))


def camera_info_fields(camera: CameraModel) -> dict:
    """The CameraInfo fields (k, d, p, r, distortion_model, width, height) of a camera model, for
    publishers."""
    P = np.zeros((3, 4))
    P[:, :3] = camera.K
    coefficients = list(camera.D) + [0.0] * max(0, 5 - camera.D.size)  # plumb_bob always carries five
    return {
        "width": camera.width,
        "height": camera.height,
        "distortion_model": "plumb_bob" if len(coefficients) == 5 else "rational_polynomial",
        "d": [float(value) for value in coefficients],
        "k": [float(value) for value in camera.K.ravel()],
        "r": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        "p": [float(value) for value in P.ravel()],
    }
