"""The rig plant: tendon elasticity, motor slew and quantisation, stall, mismatch."""

import numpy as np
import pytest

from wrist_model.plant import WristPlant


@pytest.fixture(scope="module")
def plant_factory():
    return lambda **kw: WristPlant.from_yaml(dt=0.01, **kw)


def test_plant_starts_at_rest_with_every_tendon_at_its_pretension(plant_factory):
    plant = plant_factory()
    np.testing.assert_allclose(plant.tensions, plant.parameters.pretension)
    np.testing.assert_allclose(plant.q, plant.q_pretensioned)


def test_motor_angles_are_whole_microsteps_within_the_speed_limit(plant_factory):
    plant = plant_factory()
    plant.step(0.02, motor_targets=[0.3, 1.0, -0.2, 0.05])
    resolution = plant.parameters.resolution
    np.testing.assert_allclose(
        plant.motor_angles / resolution, np.round(plant.motor_angles / resolution), atol=1e-9
    )
    assert np.all(np.abs(plant.motor_angles) <= plant.parameters.max_speed * 0.02 + resolution)


def test_winding_the_flexion_motors_flexes_the_wrist(plant_factory):
    plant = plant_factory()
    for _ in range(20):
        plant.step(0.02, motor_targets=[0.0, 1.0, 0.0, 1.0])
    assert plant.angles()[0] > np.radians(3)
    assert plant.tensions[1] > plant.parameters.pretension


def test_tension_saturates_at_the_stall_tension(plant_factory):
    plant = plant_factory()
    stall = plant.parameters.max_tension
    tensions = plant.tendon_tensions(motor_angles=np.array([0.0, 100.0, 0.0, 0.0]))
    assert tensions[1] == pytest.approx(stall)


def test_stiffer_plant_flexes_less_under_the_same_tensions(plant_factory):
    nominal, stiffer = plant_factory(), plant_factory(mismatch={"springs.rate": 1.3})
    for plant in (nominal, stiffer):
        for _ in range(10):
            plant.step(0.05, tensions=[2.0, 15.0, 2.0, 2.0, 15.0])
    assert stiffer.angles()[0] < nominal.angles()[0]


def test_step_needs_exactly_one_input(plant_factory):
    plant = plant_factory()
    with pytest.raises(ValueError, match="exactly one"):
        plant.step(0.01)


def test_unknown_mismatch_entry_is_named():
    with pytest.raises(ValueError, match=r"springs\.colour"):
        WristPlant.from_yaml(mismatch={"springs.colour": 1.1})


def _released_undamped_plant(bend: float):
    """The default wrist without its damping (model.damping_time = 0), as a plant at its default step,
    released at rest from ``bend`` (1/m of ky curvature, uniform) beyond where it starts, with the energy of
    its rest state there."""
    from wrist_model import WristModel

    plant = WristPlant(WristModel.from_yaml(overrides={"model": {"damping_time": 0.0}}))
    rest = plant.energy()
    plant.q = plant.q.copy()
    plant.q[plant.model.basis.mode_slice("ky").start] += bend
    return plant, rest


def _energy_drift(plant, rest: float, seconds: float, **drive) -> tuple[float, float, float, float]:
    """(swing energy J, max |E(t) − E(0)| / swing, fitted drift / swing per second, least tension N of
    the driven tendons) over ``seconds``."""
    energy, least = [plant.energy()], np.inf
    driven = list(plant.model.motor_tendons)
    for _ in range(round(seconds / 0.02)):
        plant.step(0.02, **drive)
        energy.append(plant.energy())
        least = min(least, float(plant.tensions[driven].min()))
    energy = np.array(energy)
    swing = energy[0] - rest
    t = np.arange(len(energy)) * 0.02
    return swing, np.abs(energy - energy[0]).max() / swing, np.polyfit(t, energy, 1)[0] / swing, least


def test_undamped_plant_keeps_its_energy_under_fixed_tensions():
    """The plant's integrator adds no damping of its own: an undamped wrist swinging on fixed tensions (the
    ideal tension source) keeps its energy to 0.1 % per simulated second at the default 5 ms step. The
    θ = 0.6 it had before lost 23 % of it in the first second."""
    plant, _ = _released_undamped_plant(3.0)  # ~17° of flexion beyond its rest
    assert plant.integrator.dt == 0.005
    tensions = plant.pretensions
    plant.step(1e-9, tensions=tensions)  # (energy counts the fixed tensions' τ·l from here on)
    rest = plant.model.energy(plant.q_pretensioned, np.zeros(plant.model.n_dof))
    rest += float(tensions @ plant.model.tendon_lengths(plant.q_pretensioned))
    swing, excursion, drift, _ = _energy_drift(plant, rest, 2.0, tensions=tensions)
    assert swing > 0.05  # J: a real swing (the hand moves by ~3 cm), not a rounding-size one
    assert excursion <= 1e-3 * 2.0 and abs(drift) <= 1e-3, (excursion, drift)


def test_undamped_plant_keeps_its_energy_on_its_elastic_tendons():
    """Driven by motors that stand still, the plant's tendons are springs (3 kN/m each, stiffer in bending
    than the spring stack) that go slack and taut as the wrist swings. Their tension is implicit (the
    discrete gradient of their energy over the step), so the swing keeps its energy; taken at the start of
    each step, as before, they fed energy in and the undamped wrist diverged within 0.2 s."""
    plant, rest = _released_undamped_plant(1.0)  # ~6° beyond rest: the antagonists go slack
    swing, excursion, drift, least = _energy_drift(plant, rest, 2.0, motor_targets=np.zeros(4))
    assert swing > 0.03 and least == 0.0  # a real swing, and tendons went slack in it
    # stated tolerance: no drift beyond 0.1 % per second; the bounded error of the slack/taut switching
    # stays below 0.5 % of the swing
    assert abs(drift) <= 1e-3 and excursion <= 5e-3, (excursion, drift)


def test_damped_plant_rings_down_like_the_continuous_wrist():
    """With the wrist description's damping (model.damping_time), the plant at 5 ms rings down as the same
    plant at a fortieth of the step: the integrator neither adds damping nor removes any (the explicit
    tendon tensions of before left the 5 ms plant's later swings 16 % and 37 % too large)."""

    def swings(dt):
        plant = WristPlant.from_yaml(dt=dt, quantise=False)
        plant.q = plant.q.copy()
        plant.q[plant.model.basis.mode_slice("ky").start] += 0.5
        flexion = []
        for _ in range(100):
            plant.step(0.005, motor_targets=np.zeros(4))
            flexion.append(plant.angles()[0])
        flexion = np.array(flexion) - flexion[-1]
        return [np.abs(flexion[a:b]).max() for a, b in ((0, 25), (25, 50), (50, 75))]

    coarse, fine = swings(0.005), swings(0.000125)
    np.testing.assert_allclose(coarse, fine, rtol=0.05)


def test_a_payload_taken_up_by_the_plant_leaves_the_model_it_was_given_unchanged(plant_factory):
    """``plant.set_payload`` steps the wrist that carries it, from the unloaded zero, exactly as the legacy
    ``plant.model.set_payload`` (which changed the model in place) did; the model given stays unloaded."""
    plant, legacy = plant_factory(), plant_factory()
    given = plant.model
    plant.set_payload(0.5)
    legacy.model.set_payload(0.5)
    for k in range(40):
        for p in (plant, legacy):
            p.step(0.01, motor_targets=[0.0, 0.02 * k, 0.0, 0.02 * k])
    np.testing.assert_array_equal(plant.q, legacy.q)
    np.testing.assert_array_equal(plant.tensions, legacy.tensions)
    assert given.payload_mass == 0.0 and plant.model.payload_mass == 0.5
    np.testing.assert_array_equal(plant.q_pretensioned, given.statics(plant.pretensions))
    bare = plant_factory()
    for k in range(40):
        bare.step(0.01, motor_targets=[0.0, 0.02 * k, 0.0, 0.02 * k])
    assert plant.angles()[0] > bare.angles()[0] + np.radians(0.1)  # the payload bends it further (0.28°)
