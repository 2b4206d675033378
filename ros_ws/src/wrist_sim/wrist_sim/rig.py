"""The simulated rig (ROS-free): the wrist plant, the Arduino firmware on a pseudo-terminal, and the camera.

One :meth:`SimulatedRig.step` advances the whole rig by dt of simulated time:

    emulated firmware  — steps its motors toward the targets the real driver sent over the pty
    motor shafts θ     = shaft steps · 2π / (microsteps per revolution) · direction
    plant (GVS model)  — tendon tensions from the tendons' elasticity at (q, θ), then eq. 12 integrated

and :meth:`SimulatedRig.render` is the camera's image of the markers where the plant is now. When frames
are exposed and released, and what the rig waits for, is the lockstep's business (wrist_sim.lockstep). The
firmware emulator's watchdog and uptime run on the rig's simulated time, so they measure what the loop
sees, not how busy the machine is.

The driver's tendon↔motor mapping must describe this rig for the loop to be right: it describes the nominal
wrist (``wrist_model.transmission``: spool radius, zero lengths at the pretension, compliance), which the
driver derives from the same wrist.yaml; :meth:`SimulatedRig.driver_mapping` gives those values, with the
rig's motor directions, for a test to compare with the driver's parameters.
"""

from __future__ import annotations

import fcntl
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from aruco_tracker.layout import default_layout_path, load_layout
from aruco_tracker.renderer import MarkerRenderer, RenderOptions
from wrist_driver.device_model import DeviceConfig
from wrist_driver.emulator import DeviceEmulator
from wrist_model.description import WristDescription
from wrist_model.plant import WristPlant
from wrist_model.transmission import rig_transmission
from wrist_model.wrist import WristModel


@dataclass
class RigConfig:
    """What the rig is made of; every field has the meaning and unit its comment gives."""

    dt: float = 0.005  # s, plant integration step and rig step
    camera_rate: float = 30.0  # Hz, rendered frames per simulated second
    link_path: str | None = None  # stable path of the emulated serial port (None: a private temp path)
    wrist_config: str | None = None  # wrist_model YAML of the plant (None: wrist_model's default)
    layout_path: str | None = None  # aruco_tracker marker layout (None: aruco_tracker's default)
    mismatch: dict[str, float] = field(default_factory=dict)  # plant config entries scaled (see plant.py)
    motor_directions: tuple[int, ...] = (1, 1, 1, 1)  # +1: positive steps reel the tendon in
    noise_sigma: float = 2.0  # grey levels of camera noise
    seed: int = 0
    firmware_watchdog: float = (
        0.2  # s (sim) without a valid frame before the emulated firmware disables the motors
    )
    command_latency: float = 0.0  # s (sim) from targets received by the emulated firmware to targets in force
    payload_mass: float = (
        0.0  # kg held at the hand's centre of mass (the controller's model does not know it)
    )


class PortInUseError(RuntimeError):
    """The emulated port's path belongs to another running rig."""


def claim_port(link_path: str):
    """Hold ``<link_path>.lock`` (flock) for as long as the returned file stays open, or raise
    PortInUseError naming the process that holds it. The emulator replaces whatever link is at its path, so
    without this a second sim graph on the same path would take the first one's driver away from it."""
    lock = open(f"{link_path}.lock", "a+")  # noqa: SIM115 - held for the rig's life
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        lock.seek(0)
        holder = lock.read().strip() or "another process"
        lock.close()
        raise PortInUseError(
            f"{link_path} is the emulated port of a simulated rig still running ({holder}): give this graph "
            "its own (port:=PATH, or a namespace:=, which moves the default port with it)"
        ) from None
    lock.seek(0)
    lock.truncate()
    lock.write(f"pid {os.getpid()}\n")
    lock.flush()
    return lock


class SimulatedRig:
    def __init__(self, config: RigConfig) -> None:
        if not config.dt > 0.0:
            raise ValueError(f"rig step dt must be > 0 s, got {config.dt}")
        if not config.camera_rate > 0.0:
            raise ValueError(f"camera_rate must be > 0 Hz, got {config.camera_rate}")
        if len(config.motor_directions) != 4 or any(d not in (-1, 1) for d in config.motor_directions):
            raise ValueError(
                f"motor_directions must be four values of +1 or -1, got {config.motor_directions}"
            )
        self.config = config
        # The nominal wrist, as described: what the driver's mapping describes (driver_mapping).
        self.nominal_model = WristModel.from_yaml(config.wrist_config)
        self.plant = WristPlant.from_yaml(config.wrist_config, mismatch=config.mismatch, dt=config.dt)
        if config.payload_mass:
            self.plant.set_payload(config.payload_mass)  # raises naming a bad mass
        if config.command_latency < 0.0:
            raise ValueError(f"command_latency must be >= 0 s, got {config.command_latency}")
        self.steps = 0
        # The emulated board and the rendered discs are the described wrist's (the driver reads the same).
        description = WristDescription.load(config.wrist_config)
        self.device_config = DeviceConfig(
            watchdog_ms=round(config.firmware_watchdog * 1000),
            microsteps_per_rev=description.microsteps_per_rev,
        )
        self.emulator = DeviceEmulator(
            config.link_path, autostep=False, config=self.device_config, clock=lambda: self.time
        )
        self.emulator.target_delay = config.command_latency
        layout = load_layout(config.layout_path or default_layout_path(), description)
        self.renderer = MarkerRenderer(layout, options=RenderOptions(noise_sigma=config.noise_sigma))
        self.rng = np.random.default_rng(config.seed)
        self.directions = np.asarray(config.motor_directions, dtype=float)

    @property
    def time_ns(self) -> int:
        """Simulated time (ns): whole steps, so stamps and the clock never drift from the step count."""
        return self.steps * round(self.config.dt * 1e9)

    @property
    def time(self) -> float:
        return self.time_ns * 1e-9

    def start(self) -> SimulatedRig:
        self._port_lock = None
        if self.config.link_path:
            Path(self.config.link_path).parent.mkdir(parents=True, exist_ok=True)
            self._port_lock = claim_port(self.config.link_path)
        self.emulator.start()
        return self

    def stop(self) -> None:
        self.emulator.stop()
        if getattr(self, "_port_lock", None) is not None:
            self._port_lock.close()  # releases the flock; the file stays (unlinking it would race a claimant)
            self._port_lock = None

    @property
    def port(self) -> str:
        return self.emulator.port

    def motor_angles(self) -> np.ndarray:
        """Shaft angles (rad) of motor_1..4 from the emulated firmware's physical step counts."""
        steps = np.asarray(self.emulator.shaft_steps, dtype=float)
        return self.directions * steps * (2.0 * np.pi / self.device_config.microsteps_per_rev)

    def step(self) -> None:
        """Advance the firmware's motion and the plant by one dt."""
        dt = self.config.dt
        self.emulator.step(dt)
        self.plant.step(dt, motor_targets=self.motor_angles())
        self.steps += 1

    def true_angles(self) -> tuple[np.ndarray, np.ndarray]:
        """(wrist_flexion, wrist_deviation) in rad and their rates in rad/s, from the plant."""
        return np.array(self.plant.angles()), np.array(self.plant.angle_rates())

    def tendon_state(self) -> tuple[list[str], np.ndarray, np.ndarray]:
        """The tendons as the plant has them now: names, true tensions (N) from their elasticity, and the
        length each motor has reeled in (m, spool radius x shaft angle; 0 for an undriven tendon)."""
        model, plant = self.plant.model, self.plant
        reeled = np.zeros(model.n_tendons)
        reeled[list(model.motor_tendons)] = plant.parameters.spool_radius * np.asarray(plant.motor_angles)
        return [t.name for t in model.tendons], plant.tendon_tensions(), reeled

    def camera_pose(self) -> tuple[np.ndarray, list[np.ndarray]]:
        """What the camera sees now: the GVS plant's true tip pose and disc poses (4x4, m), copied, so that
        the image can be rendered later (or on another thread) as it was exposed now."""
        q = self.plant.q
        return np.array(self.plant.tip_pose()), [np.array(T) for T in self.plant.model.disc_poses(q)]

    def render(self, pose: tuple[np.ndarray, list[np.ndarray]] | None = None) -> np.ndarray:
        """The camera image (uint8, mono8) of ``pose`` (default: the wrist as it is now): the markers where
        the GVS plant's tip and discs really are (its shape, compression included, not a constant-curvature
        stand-in). The camera noise is drawn from the rig's seeded generator, one image after another."""
        tip, discs = pose if pose is not None else self.camera_pose()
        return self.renderer.render_pose(tip, discs, rng=self.rng)

    def driver_mapping(self) -> dict[str, object]:
        """Driver parameters (wrist_driver's names) that describe this rig's nominal transmission: the
        description's (``rig_transmission``, whatever the plant's mismatch) and the rig's motor directions."""
        return {
            **rig_transmission(self.nominal_model),
            "motor_directions": [int(d) for d in self.directions],
        }
