"""Benchmark of the GVS wrist model (issue 3): evaluation time, forward-dynamics real-time factor, and a
side-by-side with PyElastica on a clamped rod under a dead tip load (the elastica of Mattiasson 1981).

    python bench/bench_model.py [--quick]

Prints a table and writes the same numbers to results/bench/model.json. PyElastica is optional
(requirements-bench.txt); without it that row says so.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "ros_ws" / "src" / "wrist_model"))

from wrist_model import RodModel, WristModel, compiled  # noqa: E402
from wrist_model.integrators import ImplicitIntegrator  # noqa: E402
from wrist_model.plant import WristPlant  # noqa: E402

# Mattiasson (1981), Table I: PL²/EI = 1 -> tip deflection w/L = 0.30172 (normal to the axis), u/L = 0.05643
ELASTICA_LOAD, ELASTICA_W, ELASTICA_U = 1.0, 0.30172, 0.05643


def bench_evaluation(wrist: WristModel, repeats: int) -> dict:
    """Median wall time of one full M, C, K, D, B, F evaluation at a generic state."""
    rng = np.random.default_rng(0)
    q, qd = rng.normal(size=wrist.n_dof) * 0.5, rng.normal(size=wrist.n_dof)
    tensions = np.array([3.0, 12.0, 2.0, 3.0, 12.0])
    out = {}
    for label, use in (("compiled", True), ("numpy", False)):
        if use and not compiled.AVAILABLE:
            continue
        wrist.use_compiled = use
        for _ in range(50):
            wrist.dynamics(q, qd, tensions)
        samples = np.empty(repeats if use else max(200, repeats // 10))
        for i in range(len(samples)):
            start = time.perf_counter_ns()
            wrist.dynamics(q, qd, tensions)
            samples[i] = time.perf_counter_ns() - start
        out[label] = {
            "median_ms": float(np.median(samples)) * 1e-6,
            "p90_ms": float(np.percentile(samples, 90)) * 1e-6,
        }
    wrist.use_compiled = (
        compiled.AVAILABLE
    )  # the forward-dynamics rows use the compiled path when there is one
    return out


def tension_profile(wrist: WristModel):
    """Flexion then radial deviation: pairs pulled by up to 20 N over 2 s cycles (tendons 1..5, N)."""

    def tensions(t: float) -> np.ndarray:
        flex = 10.0 * (1 - np.cos(np.pi * t))
        radial = 10.0 * (1 - np.cos(np.pi * t / 2))
        return wrist.motor_tensions(2.0 + np.array([radial, flex + radial, 0.0, flex]), 2.0)

    return tensions


def bench_forward_dynamics(wrist: WristModel, duration: float, dt: float) -> dict:
    """Real-time factor of the implicit θ-method at its default setting (θ = 1/2, the damping at
    θ_d = 0.55) at step dt, and its angle error against dt/10."""
    profile = tension_profile(wrist)
    zeros = np.zeros(wrist.n_dof)
    ImplicitIntegrator(wrist, dt).run(zeros, zeros, 0.2, profile)  # warm-up (JIT, caches)
    integrator = ImplicitIntegrator(wrist, dt)
    start = time.perf_counter()
    _, qs, _ = integrator.run(zeros, zeros, duration, profile)
    wall = time.perf_counter() - start
    _, reference, _ = ImplicitIntegrator(wrist, dt / 10, tol=1e-10).run(
        zeros, zeros, min(duration, 2.0), profile
    )
    steps = round(min(duration, 2.0) / dt)
    error = np.abs(np.array(wrist.angles(qs[steps])) - np.array(wrist.angles(reference[-1]))).max()
    return {
        "dt_s": dt,
        "theta": integrator.theta,
        "theta_damping": integrator.theta_damping,
        "simulated_s": duration,
        "wall_s": wall,
        "real_time_factor": duration / wall,
        "angle_error_vs_dt_over_10_deg": float(np.degrees(error)),
    }


def bench_plant(duration: float, dt: float, drive: str) -> dict:
    """Real-time factor of the rig's plant (WristPlant: tendon elasticity, motor slew and microsteps on top
    of the integrator) stepped at dt, driven by shaft targets (what wrist_sim does: the elastic tendons) or
    by the tension profile of the forward-dynamics rows (an ideal tension source)."""
    plant = WristPlant.from_yaml(dt=dt)
    profile = tension_profile(plant.model)

    def advance(seconds: float) -> None:
        for _ in range(round(seconds / dt)):
            t = plant.t
            if drive == "motors":  # flexion pair and radial pair wound in and out, 0.5 Hz and 0.25 Hz
                flex, radial = 1.5 * np.sin(np.pi * t), 1.0 * np.sin(np.pi * t / 2)
                plant.step(dt, motor_targets=[radial - flex, radial + flex, -radial - flex, flex - radial])
            else:
                plant.step(dt, tensions=profile(t + dt / 2))

    advance(0.2)  # warm-up
    start = time.perf_counter()
    advance(duration)
    wall = time.perf_counter() - start
    return {
        "dt_s": dt,
        "drive": drive,
        "simulated_s": duration,
        "wall_s": wall,
        "real_time_factor": duration / wall,
    }


def gvs_cantilever(order: int) -> RodModel:
    rod = RodModel.uniform(
        length=1.0,
        EI=1.0,
        GJ=1.0,
        EA=1e4,
        GA=1e4,
        rho_A=0.0,
        rho_J=0.0,
        strains=("ky",),
        order=order,
        gravity=(0.0, 0.0, 0.0),
    )
    rod.add_point_wrench(s=1.0, force=(ELASTICA_LOAD, 0.0, 0.0))
    rod.use_compiled = compiled.AVAILABLE  # no background warm-up inside the timing
    return rod


def bench_gvs_statics(order: int, repeats: int = 30) -> tuple[float, float]:
    """(tip deflection error vs the table, median wall time of building the model and solving statics)."""
    times, error = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        rod = gvs_cantilever(order)
        q = rod.statics()
        w = rod.pose(q, 1.0)[0, 3]
        times.append(time.perf_counter() - start)
        error = abs(w - ELASTICA_W)
    return float(error), float(np.median(times))


def _pyelastica_run(ea, n_elements: int, max_time: float) -> dict:
    class Simulation(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping):
        pass

    length, radius, density, youngs = 1.0, 0.02, 1000.0, 1e6  # slender (r/L = 0.02): shear, stretch ≲ 1e-4
    area, inertia = np.pi * radius**2, np.pi * radius**4 / 4
    EI = youngs * inertia
    load = ELASTICA_LOAD * EI / length**2
    simulation = Simulation()
    rod = ea.CosseratRod.straight_rod(
        n_elements,
        np.zeros(3),
        np.array([0.0, 0.0, 1.0]),
        np.array([1.0, 0.0, 0.0]),
        length,
        radius,
        density,
        youngs_modulus=youngs,
        shear_modulus=youngs / 1.5,
    )
    simulation.append(rod)
    simulation.constrain(rod).using(
        ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
    )
    simulation.add_forcing_to(rod).using(
        ea.EndpointForces, np.zeros(3), np.array([load, 0.0, 0.0]), ramp_up_time=0.5
    )
    dl = length / n_elements
    dt = (
        0.1 * dl * np.sqrt(density / youngs)
    )  # explicit Verlet: a tenth of the axial wave's transit of one element
    omega_1 = 3.516 * np.sqrt(EI / (density * area * length**4))  # first bending mode of the cantilever
    simulation.dampen(rod).using(
        ea.AnalyticalLinearDamper, uniform_damping_constant=2.0 * omega_1, time_step=dt
    )
    simulation.finalize()
    stepper = ea.PositionVerlet()
    chunk, t, previous = 0.5, 0.0, np.inf
    start = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):  # integrate() prints the final time of every call
        while t < max_time:
            t = ea.integrate(
                stepper, simulation, chunk, round(chunk / dt), restart_time=t, progress_bar=False
            )
            tip = rod.position_collection[0, -1]
            if t > 1.0 and abs(tip - previous) < 1e-6 * length:  # settled
                break
            previous = tip
    wall = time.perf_counter() - start
    w = float(rod.position_collection[0, -1] / length)
    return {
        "n_elements": n_elements,
        "dt_s": dt,
        "simulated_s": t,
        "wall_s": wall,
        "tip_w_over_L": w,
        "error": abs(w - ELASTICA_W),
    }


def bench_pyelastica(n_elements: int) -> dict:
    """PyElastica: clamped rod, dead tip load ramped in, damped (critically for the first mode) until the tip
    settles; wall time of the time stepping (its numba compilation excluded by a warm-up run)."""
    try:
        import elastica as ea
    except ImportError:
        return {"available": False}
    _pyelastica_run(ea, 4, 0.01)  # compile PyElastica's numba kernels outside the timing
    return {"available": True, **_pyelastica_run(ea, n_elements, 60.0)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats, shorter runs (a smoke test)")
    args = parser.parse_args()
    wrist = WristModel.from_yaml()
    load_at_start = os.getloadavg()[0]
    results = {
        "machine": {
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "load_average_start": load_at_start,
        },
        "model": {"n_dof": wrist.n_dof, "grid_nodes": wrist.grid.n_nodes, "compiled": compiled.AVAILABLE},
    }
    results["evaluation"] = bench_evaluation(wrist, 500 if args.quick else 5000)
    results["forward_dynamics"] = [
        bench_forward_dynamics(wrist, 2.0 if args.quick else 10.0, dt) for dt in (0.01, 0.005)
    ]
    results["plant"] = [
        bench_plant(2.0 if args.quick else 10.0, 0.005, drive) for drive in ("motors", "tensions")
    ]
    elastica = bench_pyelastica(20 if args.quick else 50)
    comparison = {"pyelastica": elastica, "reference": {"PL2_over_EI": ELASTICA_LOAD, "w_over_L": ELASTICA_W}}
    if elastica.get("available"):
        for order in range(9):  # the lowest basis order at least as accurate as PyElastica
            error, wall = bench_gvs_statics(order)
            if error <= elastica["error"]:
                break
        comparison["gvs"] = {"order": order, "error": error, "wall_s": wall}
        comparison["speedup"] = elastica["wall_s"] / wall
    results["pyelastica_comparison"] = comparison

    print(
        f"GVS wrist model: {wrist.n_dof} DOF, {wrist.grid.n_nodes} nodes, compiled kernel: {compiled.AVAILABLE}"
    )
    results["machine"]["load_average_end"] = os.getloadavg()[0]
    print(
        f"machine: {os.cpu_count()} CPUs, load average {load_at_start:.2f} at the start, "
        f"{os.getloadavg()[0]:.2f} at the end"
    )
    print(f"{'measure':58s} {'value':>14s}  target")
    for label, numbers in results["evaluation"].items():
        print(
            f"{'M,C,K,D,B,F evaluation, median (' + label + ')':58s} {numbers['median_ms']:11.4f} ms  <= 0.2 ms"
        )
    for fd in results["forward_dynamics"]:
        label = f"forward dynamics real-time factor, dt = {fd['dt_s']} s"
        error = fd["angle_error_vs_dt_over_10_deg"]
        print(f"{label:58s} {fd['real_time_factor']:14.1f}  >= 50 (angle error vs dt/10: {error:.3f} deg)")
    for plant in results["plant"]:
        label = f"plant real-time factor, dt = {plant['dt_s']} s, driven by {plant['drive']}"
        print(f"{label:58s} {plant['real_time_factor']:14.1f}")
    if elastica.get("available"):
        gvs = comparison["gvs"]
        label = f"PyElastica ({elastica['n_elements']} elements) wall time to rest"
        print(f"{label:58s} {elastica['wall_s']:12.3f} s  (tip error {elastica['error']:.2e})")
        label = f"GVS statics, order {gvs['order']}, wall time (model + solve)"
        print(f"{label:58s} {gvs['wall_s'] * 1e3:11.3f} ms  (tip error {gvs['error']:.2e})")
        print(f"{'speed-up at equal or better tip accuracy':58s} {comparison['speedup']:13.0f}x  >= 100x")
    else:
        print("PyElastica not installed: pip install -r requirements-bench.txt")
    out = REPO / "results" / "bench" / "model.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2))
    print(f"written {out.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
