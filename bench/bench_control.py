"""Benchmark: the controllers on the rig plant, the paper's Table II and §IV.A figures, measured here.

Four motions (ulnar, radial, flexion, extension: neutral → ±50° along a 2 s quintic, held 4 s) × two laws
(PD computed torque with an integral term; the kinematic PID baseline) × three scenarios:

    ideal     the true angles fed back every control step (the paper's simulation study)
    tracker   angles with the tracker's noise (0.05° RMS) and 50 ms of camera + processing latency
    mismatch  tracker-like feedback, and the paper's named failure: springs 20 % softer than the controller's
              model and a 0.5 kg payload in the hand (the demo's mismatch plant)

and two profiles: the quintic trajectory, and a step of the reference to ±50° (settling measured from it).

Each run closes the loop through the driver's tendon↔motor mapping on the GVS plant with elastic tendons and
microstepped motors (wrist_control.evaluation). Prints a table and writes results/bench/control.json.

    python bench/bench_control.py [--scenarios ideal,tracker,mismatch] [--profiles trajectory,step] [--hold 4.0]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import yaml

from wrist_control.evaluation import Scenario, simulate
from wrist_control.settings import SPECS, default_params_path
from wrist_control.trajectories import MOTIONS
from wrist_model.wrist import WristModel
from wrist_parameters.specs import load_defaults

PAPER = {  # Table II: settling dc (s), SSE dc (°), settling kc (s), SSE kc (°)
    "ulnar": (3.18, 0.014, 5.74, 1.210),
    "radial": (3.41, 0.015, 5.33, 1.300),
    "flexion": (2.81, 0.011, 4.24, 1.195),
    "extension": (2.46, 0.019, 4.91, 1.176),
}
PAPER_RMSE = {"computed_torque": (0.027, 0.031), "pid": (0.241, 0.292)}  # average RMSE: ° and °/s
SCENARIOS = {
    "ideal": {},
    "tracker": {"measurement_noise": np.deg2rad(0.05), "measurement_delay": 0.05},
    "mismatch": {
        "measurement_noise": np.deg2rad(0.05),
        "measurement_delay": 0.05,
        "mismatch": {"springs.rate": 0.8},
        "payload_mass": 0.5,
    },
}


def study(wrist, parameters: dict) -> list[dict]:
    """``make demo``'s study in process: per controller and plant the demo's whole program (the four motions,
    trajectory then step, in one run, so the adaptation learns as it does through the graph), scored by the
    demo's own metrics. Against the graph: no camera (the true angles, 50 ms late, with 0.05° of noise), no
    DDS, no driver, and the plant's motors slew to each target rather than follow the streamed velocity."""
    from wrist_bringup.demo import CONTROLLERS, PLANT_TRUTH
    from wrist_bringup.demo_metrics import NS, Recording, adaptation_summary, segment_metrics
    from wrist_bringup.demo_program import build_program
    from wrist_control.reference import SampledReference
    from wrist_control.trajectories import JOINT_NAMES

    motions = [(m, p) for p in ("trajectory", "step") for m in ("flexion", "extension", "radial", "ulnar")]
    program = build_program(motions, np.deg2rad(50.0), 2.0, 3.0, 1.0, 0.0)
    reference = SampledReference(JOINT_NAMES, program.times, program.positions, program.velocities,
                                 program.accelerations)  # fmt: skip
    plants = {"nominal": SCENARIOS["tracker"], "mismatch": SCENARIOS["mismatch"]}
    rows = []
    print(f"\nstudy (make demo's program in process): {'law':16} {'plant':9} {'motion':10} {'profile':10} "
          f"{'RMSE °':>8} {'°/s':>7} {'settle s':>8} {'SSE °':>7}")  # fmt: skip
    for controller, (mode, overrides) in CONTROLLERS.items():
        # The study's own settings (computed_torque_camera: the estimator off), as the demo sets them.
        chosen = dict(parameters)
        for override in overrides:
            node, _, setting = override.partition(".")
            if node != "wrist_controller":
                raise ValueError(
                    f"the study {controller} sets {override}: only the controller runs in process"
                )
            name, _, value = setting.partition("=")
            chosen[name] = yaml.safe_load(value)
        for plant, scenario in plants.items():
            estimates = []
            run = simulate(wrist, mode, chosen, np.zeros(2), Scenario(**scenario), reference=reference,
                           duration=program.end, on_step=lambda t, e, into=estimates: into.append((t, e)))  # fmt: skip
            recording = Recording()
            for k, t in enumerate(run.t):
                t_ns = round(t * NS)
                recording.state[t_ns] = ("", run.desired[k], run.desired_rate[k], 0, ())
                recording.truth[t_ns] = (run.true_angles[k], run.true_rates[k])
                recording.tendons[t_ns] = (run.tensions[k], -run.tendon_lengths[k])
            for t, estimate in estimates:
                if estimate is not None:
                    std = np.sqrt(np.diag(estimate.covariance))
                    recording.estimates[round(t * NS)] = (estimate.spring_rate_scale, estimate.payload_mass,
                                                          std[0], std[1], estimate.samples)  # fmt: skip
            for segment in program.segments:
                figures = segment_metrics(recording, segment, 0.0, reference=reference.sample)
                rows.append({"controller": controller, "plant": plant, "motion": segment.motion,
                             "profile": segment.profile, **figures})  # fmt: skip
                print(f"study {'':33} {controller:16} {plant:9} {segment.motion:10} {segment.profile:10} "
                      f"{figures['rmse_angle_deg']:8.3f} {figures['rmse_rate_deg_s']:7.3f} "
                      f"{figures['settling_s'] if figures['settling_s'] is not None else float('nan'):8.2f} "
                      f"{figures['sse_deg']:7.3f}")  # fmt: skip
            adaptation = adaptation_summary(
                recording, PLANT_TRUTH[plant], program.segments[0].start, program.end
            )
            if adaptation:
                rows.append({"controller": controller, "plant": plant, "adaptation": adaptation})
                print(f"study adaptation {controller} {plant}: {adaptation}")
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenarios", default="ideal,tracker,mismatch")
    parser.add_argument("--profiles", default="trajectory,step")
    parser.add_argument("--hold", type=float, default=4.0)
    parser.add_argument("--output", default="results/bench/control.json")
    parser.add_argument(
        "--study",
        type=int,
        default=1,
        help="1: also run make demo's study in process (0: only the scenarios)",
    )
    args = parser.parse_args()
    wrist = WristModel.from_yaml()
    parameters = load_defaults(default_params_path(), "wrist_controller", SPECS)
    results = {"parameters": {k: v for k, v in parameters.items() if k != "wrist_config"}, "runs": []}
    header = (
        f"{'scenario':9} {'profile':10} {'law':16} {'motion':10} {'RMSE °':>8} {'RMSE °/s':>9} {'settle s':>9} "
        f"{'SSE °':>8} {'overshoot °':>11} {'peak N':>7} {'energy J':>9} | {'paper settle':>12} {'paper SSE':>9}"
    )
    print(header)
    print("-" * len(header))
    for scenario_name in [s for s in args.scenarios.split(",") if s]:
        for profile in [p for p in args.profiles.split(",") if p]:
            scenario = Scenario(hold=args.hold, profile=profile, **SCENARIOS[scenario_name])
            for mode in ("computed_torque", "pid"):
                for motion in ("ulnar", "radial", "flexion", "extension"):
                    target = np.deg2rad(50.0) * np.asarray(MOTIONS[motion])
                    started = time.perf_counter()
                    run = simulate(wrist, mode, parameters, target, scenario)
                    wall = time.perf_counter() - started
                    m = run.metrics
                    paper = PAPER[motion][0:2] if mode == "computed_torque" else PAPER[motion][2:4]
                    print(
                        f"{scenario_name:9} {profile:10} {mode:16} {motion:10} {np.rad2deg(m.rmse_angle):8.4f} "
                        f"{np.rad2deg(m.rmse_rate):9.4f} {m.settling_time:9.2f} "
                        f"{np.rad2deg(m.steady_state_error):8.4f} {np.rad2deg(m.overshoot):11.4f} "
                        f"{m.peak_tension:7.2f} {m.actuator_energy:9.4f} | {paper[0]:12.2f} {paper[1]:9.3f}"
                    )
                    results["runs"].append(
                        {"scenario": scenario_name, "profile": profile, "law": mode, "motion": motion,
                         "wall_s": wall, "sim_s": float(run.t[-1]), **m.as_dict(), "paper_settling_s": paper[0],
                         "paper_sse_deg": paper[1]}
                    )  # fmt: skip
            for mode in ("computed_torque", "pid"):
                rows = [r for r in results["runs"]
                        if r["scenario"] == scenario_name and r["law"] == mode and r["profile"] == profile]  # fmt: skip
                angle = np.mean([np.rad2deg(r["rmse_angle"]) for r in rows])
                rate = np.mean([np.rad2deg(r["rmse_rate"]) for r in rows])
                print(
                    f"{scenario_name:9} {profile:10} {mode:16} {'average':10} {angle:8.4f} {rate:9.4f}   "
                    f"(paper average RMSE {PAPER_RMSE[mode][0]}° and {PAPER_RMSE[mode][1]}°/s)"
                )
    if args.study:
        results["study"] = study(wrist, parameters)
    output = Path(args.output)
    output.parent.mkdir(parents=True, exist_ok=True)
    output.write_text(json.dumps(results, indent=2))
    print(f"wrote {output}")


if __name__ == "__main__":
    main()
