"""Gain tuning by particle-swarm optimisation over the simulated plant (the paper tunes K_P, K_D by PSO).

    v ← w v + c₁ r₁ (p_best − x) + c₂ r₂ (g_best − x),   x ← clip(x + v, lower, upper)

with inertia w, cognitive and social weights c₁, c₂ and uniform random r₁, r₂ per coordinate (Kennedy &
Eberhart 1995; the constriction-equivalent weights of Clerc & Kennedy 2002 by default). The cost of a gain
vector is a run of ``evaluation.simulate`` per motion: the angle RMSE (°) plus a weight on the rate RMSE (°/s)
and on the settling time (s), averaged over the motions.

``wrist-tune --mode computed_torque --iterations 8 --particles 8`` runs it and prints the gains as YAML.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SwarmResult:
    best: np.ndarray
    best_cost: float
    history: list[float]  # best cost after each iteration
    evaluations: int


def particle_swarm(
    cost: Callable[[np.ndarray], float],
    lower: np.ndarray,
    upper: np.ndarray,
    particles: int = 12,
    iterations: int = 20,
    seed: int = 0,
    inertia: float = 0.7298,
    cognitive: float = 1.49618,
    social: float = 1.49618,
) -> SwarmResult:
    """Minimise ``cost`` over the box [lower, upper] with a global-best particle swarm."""
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    if lower.shape != upper.shape or lower.ndim != 1 or np.any(~(upper > lower)):
        raise ValueError(f"bounds must be 1-D of equal length with upper > lower, got {lower} and {upper}")
    if particles < 2 or iterations < 1:
        raise ValueError(f"need at least 2 particles and 1 iteration, got {particles} and {iterations}")
    rng = np.random.default_rng(seed)
    span = upper - lower
    x = lower + rng.random((particles, len(lower))) * span
    v = (rng.random(x.shape) - 0.5) * span * 0.2
    costs = np.array([cost(p) for p in x])
    personal, personal_cost = x.copy(), costs.copy()
    best_index = int(np.argmin(costs))
    best, best_cost = x[best_index].copy(), float(costs[best_index])
    history = [best_cost]
    for _ in range(iterations):
        r1, r2 = rng.random(x.shape), rng.random(x.shape)
        v = inertia * v + cognitive * r1 * (personal - x) + social * r2 * (best - x)
        x = np.clip(x + v, lower, upper)
        costs = np.array([cost(p) for p in x])
        improved = costs < personal_cost
        personal[improved], personal_cost[improved] = x[improved], costs[improved]
        if personal_cost.min() < best_cost:
            best_index = int(np.argmin(personal_cost))
            best, best_cost = personal[best_index].copy(), float(personal_cost[best_index])
        history.append(best_cost)
    return SwarmResult(best, best_cost, history, particles * (iterations + 1))


GAIN_NAMES = {"computed_torque": ("kp", "ki", "kd"), "pid": ("pid_kp", "pid_ki", "pid_kd")}
DEFAULT_BOUNDS = {
    # With the camera's latency in the loop, derivative gains above ~10 1/s and proportional gains above
    # ~400 1/s² start a limit cycle through the elastic tendons (bench/control.md): search below them.
    "computed_torque": (np.array([10.0, 0.0, 0.0]), np.array([400.0, 2000.0, 10.0])),
    "pid": (np.array([0.0, 0.0, 0.0]), np.array([3.0, 20.0, 0.2])),
}


def tracking_cost(metrics, rate_weight: float = 0.1, settling_weight: float = 0.2) -> float:
    """RMSE of the angle (°) + rate_weight · RMSE of the rate (°/s) + settling_weight · settling time (s)."""
    settling = metrics.settling_time if np.isfinite(metrics.settling_time) else 100.0
    return float(
        np.rad2deg(metrics.rmse_angle)
        + rate_weight * np.rad2deg(metrics.rmse_rate)
        + settling_weight * settling
    )


def tune(model, mode: str, parameters: dict, targets: list[np.ndarray], scenario, **swarm) -> SwarmResult:
    """PSO over one (kp, ki, kd) triple shared by both joints, on runs to each target."""
    from .evaluation import simulate

    names = GAIN_NAMES[mode]

    def cost(gains: np.ndarray) -> float:
        trial = dict(parameters, **{name: [float(g), float(g)] for name, g in zip(names, gains, strict=True)})
        try:
            return float(
                np.mean([tracking_cost(simulate(model, mode, trial, t, scenario).metrics) for t in targets])
            )
        except (RuntimeError, ValueError, np.linalg.LinAlgError):
            return 1e6  # the loop blew up with these gains (integration failed): the worst possible cost

    lower, upper = DEFAULT_BOUNDS[mode]
    return particle_swarm(cost, lower, upper, **swarm)


def main(argv: list[str] | None = None) -> int:
    from wrist_model.wrist import WristModel
    from wrist_parameters.specs import load_defaults

    from .evaluation import Scenario
    from .trajectories import MOTIONS

    parser = argparse.ArgumentParser(prog="wrist-tune", description="PSO gain tuning on the simulated plant")
    parser.add_argument("--mode", choices=sorted(GAIN_NAMES), default="computed_torque")
    parser.add_argument("--particles", type=int, default=8)
    parser.add_argument("--iterations", type=int, default=8)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--motions", default="flexion,radial", help="comma-separated motions to tune on")
    parser.add_argument("--params", default=None, help="controller YAML (default: the package's)")
    parser.add_argument(
        "--feedback", choices=["ideal", "tracker"], default="tracker",
        help="true angles every step, or the tracker's noise (0.05°) and latency (50 ms)",
    )  # fmt: skip
    args = parser.parse_args(argv)
    motions = [m for m in args.motions.split(",") if m]
    if not motions or any(m not in MOTIONS for m in motions):
        print(
            f"wrist-tune: --motions must name some of {sorted(MOTIONS)}, got {args.motions!r}",
            file=sys.stderr,
        )
        return 2
    from .settings import SPECS, default_params_path

    parameters = load_defaults(args.params or default_params_path(), "wrist_controller", SPECS)
    targets = [np.deg2rad(50.0) * np.asarray(MOTIONS[m]) for m in motions]
    scenario = Scenario(hold=3.0)
    if args.feedback == "tracker":
        scenario = Scenario(hold=3.0, measurement_noise=np.deg2rad(0.05), measurement_delay=0.05)
    result = tune(WristModel.from_yaml(parameters["wrist_config"] or None), args.mode, parameters, targets,
                  scenario, particles=args.particles, iterations=args.iterations, seed=args.seed)  # fmt: skip
    print(
        f"# PSO: {result.evaluations} runs, best cost {result.best_cost:.4f} (history {np.round(result.history, 4)})"
    )
    for name, gain in zip(GAIN_NAMES[args.mode], result.best, strict=True):
        print(f"{name}: [{gain:.4g}, {gain:.4g}]")
    return 0


if __name__ == "__main__":
    sys.exit(main())
