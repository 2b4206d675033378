"""Controller evaluation on the rig plant, without ROS (the paper's simulation study, §IV.A).

One run: a controller at its rate closes the loop on ``wrist_model.plant.WristPlant`` (GVS dynamics, elastic
tendons, stepper slew and microstep quantisation), through the driver's tendon↔motor mapping
(``wrist_driver.mapping.MotorMapping``: the same conversion the real driver applies), with a measurement
that can be ideal or tracker-like (noise, latency). The motion is the paper's: neutral to the target along
a quintic, then held. The result holds the recorded series and the metrics of ``metrics.evaluate``.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from .loop import ControlLoop
from .metrics import Metrics, evaluate
from .reference import SampledReference
from .trajectories import JOINT_NAMES, Trajectory


@dataclass(frozen=True)
class Scenario:
    """How the loop is closed. Times in s, angles in rad."""

    motion_duration: float = 2.0
    hold: float = 3.0
    control_rate: float = 100.0
    measurement_noise: float = 0.0  # rad, standard deviation of the measured angles
    measurement_delay: float = 0.0  # s, age of the measurement the controller sees
    mismatch: dict[str, float] = field(default_factory=dict)  # plant config factors (wrist_model.plant)
    payload_mass: float = 0.0  # kg held by the plant's hand (the controller's model does not know it)
    profile: str = "trajectory"  # "trajectory": a quintic of motion_duration; "step": the reference jumps
    seed: int = 0


@dataclass
class Run:
    t: np.ndarray
    desired: np.ndarray
    desired_rate: np.ndarray
    true_angles: np.ndarray
    true_rates: np.ndarray
    tensions: np.ndarray  # actually carried by the driven tendons (N)
    tendon_lengths: np.ndarray  # of the driven tendons (m)
    metrics: Metrics


def driver_mapping(model):
    """The driver's MotorMapping of a rig built as ``model``'s description says (``wrist_model.transmission``:
    zero at the pretension equilibrium)."""
    from wrist_driver.mapping import MotorMapping
    from wrist_model.transmission import rig_transmission

    transmission = rig_transmission(model)
    return MotorMapping(
        motor_tendons=tuple(transmission["motor_tendons"]),
        spool_radius=transmission["spool_radius"],
        microsteps_per_rev=transmission["microsteps_per_rev"],
        zero_lengths=tuple(transmission["zero_lengths"]),
        zero_tension=transmission["zero_tension"],
        tendon_compliance=transmission["tendon_compliance"],
        max_speed=transmission["max_speed"],
    )


def simulate(
    model,
    mode: str,
    parameters: dict,
    target: np.ndarray,
    scenario: Scenario = Scenario(),
    reference=None,
    duration: float | None = None,
    on_step=None,
) -> Run:
    """Close the loop of ``mode`` ('computed_torque' or 'pid') on the plant; ``model`` is the controller's.

    ``reference`` (anything with ``sample(t)``, e.g. a whole program of motions) and ``duration`` (s) replace
    the scenario's single motion to ``target``; the metrics are then taken against ``target`` over the run.
    ``on_step(t, estimate)`` is called after every control step with the law's adaptation estimate (or None).
    """
    from wrist_model.plant import PlantParameters, WristPlant, scale_config
    from wrist_model.wrist import WristModel

    # The plant's own model: mismatched, and loaded with a payload after its zero (as the simulated rig does);
    # the controller's model is never changed.
    plant_model = WristModel(scale_config(model.config, scenario.mismatch)) if scenario.mismatch else model
    plant = WristPlant(plant_model, PlantParameters.from_wrist(plant_model))
    if scenario.payload_mass:
        plant.set_payload(scenario.payload_mass)
    mapping = driver_mapping(model)
    loop = ControlLoop(model, mode, parameters)
    if reference is not None:
        loop.set_reference(reference)
    elif scenario.profile == "step":
        loop.set_reference(SampledReference(JOINT_NAMES, [0.0, 1e-6], [np.zeros(2), target]))
    elif scenario.profile == "trajectory":
        loop.set_reference(Trajectory(np.array([np.zeros(2), target]), np.array([scenario.motion_duration])))
    else:
        raise ValueError(f"profile must be 'trajectory' or 'step', got {scenario.profile!r}")
    rng = np.random.default_rng(scenario.seed)
    dt = plant.integrator.dt
    control_period = 1.0 / scenario.control_rate
    steps_per_control = max(1, round(control_period / dt))
    delay_steps = round(scenario.measurement_delay / dt)
    history: deque = deque(maxlen=delay_steps + 1)  # (t, angles, rates) of the last steps
    motor_targets = np.zeros(4)
    reported = None  # (t, reeled-in cable): the spools' state a control period ago, as the driver reports it
    driven = list(model.motor_tendons)
    rows = []
    n_steps = round((duration or scenario.motion_duration + scenario.hold) / dt)
    for k in range(n_steps + 1):
        angles, rates = np.array(plant.angles()), np.array(plant.angle_rates())
        history.append((plant.t, angles, rates))
        if k % steps_per_control == 0:
            stamp, measured_angles, measured_rates = history[0]
            noise = rng.normal(0.0, scenario.measurement_noise, 2)
            loop.update_feedback(stamp, measured_angles + noise, measured_rates)
            if reported is not None:
                loop.update_actuation(*reported)
            reported = (plant.t, plant.motor_angles * mapping.spool_radius)
            result = loop.step(plant.t)
            if on_step is not None:
                adaptation = getattr(loop.controller, "adaptation", None)
                on_step(plant.t, adaptation.estimate if adaptation is not None else None)
            motor_targets = mapping.spool_angles(
                result.output.lengths, result.output.tensions
            )  # reel-in angles
            rows.append(
                (plant.t, *result.desired[0], *result.desired[1], *angles, *rates, *plant.tensions[driven],
                 *plant.model.tendon_lengths(plant.q)[driven])
            )  # fmt: skip
        if k < n_steps:
            plant.step(dt, motor_targets=motor_targets)
    data = np.array(rows)
    t, desired, desired_rate = data[:, 0], data[:, 1:3], data[:, 3:5]
    true_angles, true_rates = data[:, 5:7], data[:, 7:9]
    tensions, lengths = data[:, 9:13], data[:, 13:17]
    metrics = evaluate(t, desired, true_angles, desired_rate, true_rates, tensions, lengths, motion_start=0.0)
    return Run(t, desired, desired_rate, true_angles, true_rates, tensions, lengths, metrics)
