"""The marker layout YAML: the default loads, and bad layouts are refused with the key named."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from aruco_tracker.layout import LayoutError, load_layout, parse_layout

from .conftest import LAYOUT_PATH


@pytest.fixture
def raw():
    with open(LAYOUT_PATH, encoding="utf-8") as stream:
        return yaml.safe_load(stream)


def test_default_layout_has_a_base_and_a_hand_body_of_several_markers(layout):
    assert set(layout.bodies) == {"base", "hand"}
    assert all(len(body.markers) >= 4 for body in layout.bodies.values())
    assert (layout.bodies["base"].disc, layout.bodies["hand"].disc) == (1, 5)


def test_marker_corners_are_in_aruco_order_and_of_the_marker_size(layout):
    marker = layout.bodies["hand"].markers[0]
    corners = marker.corners_in_marker
    assert np.linalg.norm(corners[1] - corners[0]) == pytest.approx(marker.size)
    assert corners[0][0] < corners[1][0] and corners[0][1] > corners[3][1]  # TL left of TR, above BL


@pytest.mark.parametrize(
    ("edit", "words"),
    [
        (lambda d: d["bodies"]["hand"]["markers"][0].update(id=0), "used twice"),
        (lambda d: d["bodies"]["base"]["markers"][0].pop("size"), r"bodies.base.markers\[0\].size"),
        (lambda d: d["bodies"].pop("hand"), "exactly two bodies"),
        (lambda d: d.update(dictionary="DICT_9X9_1"), "not an OpenCV predefined dictionary"),
        (lambda d: d["camera"].update(K=[1, 2, 3]), "camera.K"),
        (
            lambda d: d["bodies"]["hand"].update(pose_in_disc={"translation": [0, 0]}),
            "pose_in_disc.translation",
        ),
    ],
)
def test_bad_layouts_are_refused_naming_the_key(raw, edit, words):
    data = copy.deepcopy(raw)
    edit(data)
    with pytest.raises(LayoutError, match=words):
        parse_layout(data)


def test_unreadable_layout_file_is_refused_with_its_path(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("bodies: [unclosed\n")
    with pytest.raises(LayoutError, match=r"broken\.yaml"):
        load_layout(path)


def test_the_wrist_under_the_markers_is_the_wrist_description(layout):
    """One description: the discs come from wrist_model's wrist.yaml, not from a copy in the layout."""
    from wrist_model.description import WristDescription

    description = WristDescription.load()
    assert layout.wrist.length == description.length
    assert np.array_equal(layout.wrist.disc_stations, description.disc_stations)
    assert layout.wrist.disc_radius == description.disc_radius


def test_a_layout_describing_the_wrist_itself_is_refused(raw):
    raw["wrist"] = {"length": 0.08, "disc_stations": [0.0, 0.02, 0.04, 0.06, 0.08], "disc_radius": 0.03}
    with pytest.raises(LayoutError, match="comes from the wrist description"):
        parse_layout(raw)


def test_another_wrist_description_moves_the_discs(raw, tmp_path):
    from wrist_model.description import WristDescription, load_config

    config = load_config()
    config["geometry"]["n_discs"] = 6
    path = tmp_path / "wrist.yaml"
    path.write_text(yaml.safe_dump(config))
    layout = parse_layout(raw, WristDescription.load(path))
    assert len(layout.wrist.disc_stations) == 6 and layout.wrist.length == pytest.approx(0.125)
