"""The wrist's tendon-spring mode, struck by one microstep: what sets the floor of the loop's rate error.

    python bench/bench_mode.py

The simulated rig's plant (the GVS rod on elastic tendons, the steppers' spools holding whole microsteps) rests
at its pretension; then motor_1's spool turns by one microstep (2π/N rad) and is held. The wrist rings at its
mode, at the rest pose and with the motors still: the frequency is twice the mean spacing of the rate's zero
crossings, the damping ratio ζ from the logarithmic decrement δ of successive half-cycle peaks, ζ = δ/√(4π² + δ²)
with δ = 2 ln(peak_k / peak_{k+1}), and the peak rate and the angle the step moves are per joint (°, °/s).
Nominal and mismatch (springs' rate × 0.8, 0.5 kg payload: the demo's mismatch plant).
"""

from __future__ import annotations

import itertools
import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "ros_ws" / "src" / "wrist_model"))

from wrist_model.description import WristDescription  # noqa: E402
from wrist_model.plant import WristPlant  # noqa: E402

STEP = 0.001  # s: the plant's step here (the rig's is 5 ms; 1 ms resolves the 6 Hz ring finely)
REST = 0.5  # s at the pretension before the microstep
RING = 1.5  # s recorded after it


def strike(plant: WristPlant, microsteps_per_rev: int) -> dict:
    """Ring the wrist with one microstep of motor_1 and measure the mode (module docstring)."""
    targets = np.zeros(4)
    for _ in range(round(REST / STEP)):
        plant.step(STEP, motor_targets=targets)
    start = np.degrees(np.array(plant.angles()))
    targets[0] = 2.0 * math.pi / microsteps_per_rev
    rates = []
    for _ in range(round(RING / STEP)):
        plant.step(STEP, motor_targets=targets)
        rates.append(plant.angle_rates())
    rates = np.degrees(np.array(rates))
    moved = np.degrees(np.array(plant.angles())) - start
    joint = int(np.argmax(np.abs(rates).max(axis=0)))
    rate = rates[:, joint]
    crossings = np.flatnonzero(np.diff(np.sign(rate)) != 0)
    peaks = np.array([np.abs(rate[a : b + 1]).max() for a, b in itertools.pairwise(crossings)])
    decrement = 2.0 * float(np.mean(np.log(peaks[:4] / peaks[1:5])))
    return {
        "frequency_hz": 1.0 / (2.0 * STEP * float(np.mean(np.diff(crossings[:8])))),
        "damping_ratio": decrement / math.sqrt(4.0 * math.pi**2 + decrement**2),
        "peak_rate_deg_s": np.abs(rates).max(axis=0),
        "moved_deg": moved,
    }


def main() -> None:
    microsteps = WristDescription.load(None).microsteps_per_rev
    print(f"one microstep = 2π/{microsteps} rad of motor_1's spool, the wrist at rest at its pretension")
    print(
        "| plant | mode (Hz) | damping ratio | peak rate (°/s): flexion, deviation | moved (°): flexion, deviation |"
    )
    print("|---|---|---|---|---|")
    nominal = WristPlant.from_yaml(dt=STEP)
    mismatch = WristPlant.from_yaml(mismatch={"springs.rate": 0.8}, dt=STEP)
    mismatch.set_payload(0.5)
    for name, plant in (("nominal", nominal), ("mismatch", mismatch)):
        m = strike(plant, microsteps)
        print(f"| {name} | {m['frequency_hz']:.2f} | {m['damping_ratio']:.3f} "
              f"| {m['peak_rate_deg_s'][0]:.3f}, {m['peak_rate_deg_s'][1]:.3f} "
              f"| {m['moved_deg'][0]:.5f}, {m['moved_deg'][1]:.5f} |")  # fmt: skip


if __name__ == "__main__":
    main()
