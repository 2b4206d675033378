"""The wrist description: one reading of config/wrist.yaml that the model and every package agree with."""

import subprocess
import sys

import numpy as np
import pytest

from wrist_model.description import WristDescription, load_config
from wrist_model.wrist import WristModel


def test_the_model_is_built_from_the_same_geometry():
    description = WristDescription.load()
    model = WristModel.from_yaml()
    assert model.length == description.length == pytest.approx(0.1)
    assert np.allclose(np.asarray(model.disc_stations) * model.length, description.disc_stations)
    assert model.motor_tendons == description.motor_tendons == (0, 1, 3, 4)
    assert model.pitch == description.pitch


def test_the_transmission_follows_from_the_motors_section():
    description = WristDescription.load()
    assert description.microsteps_per_rev == 6400  # 200 full steps x 32
    assert description.max_tension == pytest.approx(0.35 / 0.008)


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        (("motors", "driven_tendons"), ["tendon_1", "tendon_9", "tendon_4", "tendon_5"], "must name 4 of"),
        (("motors", "microsteps"), 2.5, "microsteps must be an integer"),
        (("geometry", "disc_gap"), -0.01, "disc_gap must be > 0"),
        (("geometry", "n_discs"), 1, "n_discs must be >= 2"),
    ],
)
def test_a_bad_value_is_named(path, value, message):
    config = load_config()
    config[path[0]][path[1]] = value
    with pytest.raises(ValueError, match=message):
        WristDescription.from_config(config)


def test_a_missing_key_is_named():
    config = load_config()
    del config["motors"]["spool_radius"]
    with pytest.raises(ValueError, match=r"missing key 'motors\.spool_radius'"):
        WristDescription.from_config(config)


def test_reading_the_description_does_not_load_the_gvs_model():
    code = (
        "import sys, wrist_model.description as d; d.WristDescription.load(); print('numba' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
