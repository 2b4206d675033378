"""The synthetic camera: image format, intrinsics, and geometric fidelity of the drawn markers."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from aruco_tracker.detection import DetectorSettings, MarkerDetector
from aruco_tracker.kinematics import tip_pose
from aruco_tracker.renderer import MarkerRenderer, RenderOptions


def test_render_gives_a_mono8_image_of_the_camera_size(renderer):
    image = renderer.render(0.2, -0.1)
    assert image.dtype == np.uint8 and image.shape == (renderer.height, renderer.width)
    assert renderer.K.shape == (3, 3) and renderer.D.ndim == 1


def test_bgr8_option_gives_three_channels(renderer):
    image = renderer.with_options(encoding="bgr8").render(0.0, 0.0)
    assert image.shape == (renderer.height, renderer.width, 3)


def test_noise_is_reproducible_from_the_generator(renderer):
    first = renderer.render(0.1, 0.1, rng=np.random.default_rng(5))
    second = renderer.render(0.1, 0.1, rng=np.random.default_rng(5))
    np.testing.assert_array_equal(first, second)


def test_drawn_corners_are_where_the_camera_model_projects_them(renderer, layout):
    """Noise-free view: the detected corners of the face-on centre marker sit within 0.05 px of the
    projection."""
    clean = renderer.with_options(noise_sigma=0.0, blur_sigma=0.0)
    image = clean.render(0.0, 0.0)
    ids, corners = MarkerDetector(DetectorSettings(corner_refinement="edges")).detect(image)
    _, marker = layout.markers[10]
    T_cam_body = clean.body_poses(0.0, 0.0)["hand"]
    expected = clean.project(marker.corners_in_body @ T_cam_body[:3, :3].T + T_cam_body[:3, 3])
    detected = corners[list(ids).index(10)]
    assert np.max(np.abs(detected - expected)) < 0.05


def test_nearer_hand_markers_hide_what_is_behind_them(renderer, layout):
    """At the neutral pose the hand body covers the wrist axis: the pixel on the axis is a hand marker's."""
    clean = renderer.with_options(noise_sigma=0.0, blur_sigma=0.0, draw_discs=False, gradient=0.0)
    image = clean.render(0.0, 0.0)
    centre = clean.project(np.array([clean.body_poses(0.0, 0.0)["hand"][:3, 3]]))[0]
    assert image[round(centre[1]), round(centre[0])] != int(clean.options.background + 0.5)


def test_render_pose_of_the_kinematics_tip_matches_render_by_angles(renderer):
    clean = renderer.with_options(noise_sigma=0.0, draw_discs=False)
    by_angles = clean.render(0.3, -0.2)
    by_pose = clean.render_pose(tip_pose(0.3, -0.2, clean.layout.wrist.length))
    np.testing.assert_array_equal(by_angles, by_pose)


def test_from_yaml_builds_the_default_layout_with_options():
    built = MarkerRenderer.from_yaml(noise_sigma=0.0, encoding="bgr8")
    assert built.render(0.0, 0.0).shape == (built.height, built.width, 3)


def test_an_edge_keeps_its_area_position_whatever_its_sub_pixel_phase(layout):
    """A sensor pixel integrates the scene over its area, so an edge's position from its row's grey levels,
    x = x_b + 1/2 − Σ (white − I) / (white − black) over pixels x_a..x_b from the quiet zone into the black
    border, is the true one at any sub-pixel phase. The face-on centre marker at 0.52 m (0.32 px a texel,
    the 58°-oblique marker's foreshortened side at 0.28 m), the camera moved by tenths of a pixel: the old
    2x2 point sampling of the warp put that edge up to 0.064 px off (0.12 px peak to peak)."""
    camera = replace(layout.camera, D=np.zeros(5))
    options = RenderOptions(noise_sigma=0.0, blur_sigma=0.0, gradient=0.0, draw_discs=False)
    _, marker = layout.markers[10]
    white, black = options.white, options.black
    errors = []
    for phase in np.arange(10) / 10.0:
        T_base_camera = layout.T_base_camera.copy()
        T_base_camera[:3, 3] = [phase / 600.0 * 0.52, 0.0, 0.115 + 0.52]  # f = 600 px; id 10 at z = 0.115 m
        renderer = MarkerRenderer(layout, camera, T_base_camera, options)
        image = renderer.render(0.0, 0.0).astype(np.float64)
        T_cam_body = renderer.body_poses(0.0, 0.0)["hand"]
        corners = renderer.project(marker.corners_in_body @ T_cam_body[:3, :3].T + T_cam_body[:3, 3])
        left = 0.5 * (corners[0, 0] + corners[3, 0])  # the black square's left edge (px, vertical)
        top, cell = corners[:, 1].min(), np.ptp(corners[:, 1]) / 6.0
        rows = np.arange(int(np.ceil(top + 0.25 * cell)), int(np.floor(top + 0.75 * cell)) + 1)  # top border
        first, last = int(np.floor(left - 0.6 * cell)), int(np.floor(left + 0.6 * cell))
        dark = ((white - image[rows, first : last + 1]) / (white - black)).sum(axis=1).mean()
        errors.append(last + 0.5 - dark - left)
    assert np.max(np.abs(errors)) < 0.02, np.round(errors, 3)
