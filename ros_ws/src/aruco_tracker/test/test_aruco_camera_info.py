"""CameraInfo -> intrinsics: K and D for raw images, P for rectified ones, refusals otherwise."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from aruco_tracker.camera_info import CameraInfoError, camera_info_fields, camera_model_from_info


def info_message(camera, **changes):
    fields = {**camera_info_fields(camera), "header": SimpleNamespace(frame_id="cam")}
    fields.update(changes)
    return SimpleNamespace(**fields)


def test_raw_image_uses_k_and_d(renderer):
    model = camera_model_from_info(info_message(renderer.camera))
    np.testing.assert_allclose(model.K, renderer.K)
    np.testing.assert_allclose(model.D, renderer.D)


def test_rectified_image_uses_p_and_no_distortion(renderer):
    p = [500.0, 0, 300.0, 0, 0, 510.0, 200.0, 0, 0, 0, 1, 0]
    model = camera_model_from_info(info_message(renderer.camera, p=p), rectified=True)
    np.testing.assert_allclose(model.K, [[500, 0, 300], [0, 510, 200], [0, 0, 1]])
    assert model.D.size == 0


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"k": [0.0] * 9}, "intrinsics"),
        ({"k": [1.0] * 4}, "k has 4 entries"),
        ({"distortion_model": "equidistant"}, "equidistant"),
        ({"d": [0.1, 0.2, 0.3]}, "d has 3 coefficients"),
        ({"width": 0}, "size"),
        ({"width": 0, "height": 0}, "calibrated image size is needed"),
        # 1280x720 intrinsics said to be of a 640x480 image: the principal point at its right edge
        ({"k": [1200.0, 0.0, 639.5, 0.0, 1200.0, 359.5, 0.0, 0.0, 1.0]}, "principal point"),
        # 640x480 intrinsics said to be of a 1280x720 image
        ({"width": 1280, "height": 720}, "intrinsics of another image size"),
    ],
)
def test_unusable_camera_info_is_refused_naming_the_field(renderer, changes, words):
    with pytest.raises(CameraInfoError, match=words):
        camera_model_from_info(info_message(renderer.camera, **changes))


def test_a_principal_point_off_centre_within_the_tolerance_is_accepted(renderer):
    k = list(renderer.K.ravel())
    k[2] += 0.15 * renderer.width  # 15 % of the width off centre: a cropped sensor, say
    assert camera_model_from_info(info_message(renderer.camera, k=k)).K[0, 2] == pytest.approx(k[2])
    with pytest.raises(CameraInfoError, match="principal point"):
        camera_model_from_info(info_message(renderer.camera, k=k), max_principal_point_offset=0.1)
