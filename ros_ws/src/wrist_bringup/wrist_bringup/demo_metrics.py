"""The demo's figures (ROS-free): per-segment metrics from what the graph published, and the run's health.

Every series is keyed by its sim-time stamp in integer nanoseconds, so the controller's ticks, the plant's
truth (published at every tick and at every camera exposure) and the tracker's joint states line up
exactly, with no interpolation. Angles are in rad here; the report converts to degrees.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from wrist_bringup.demo_program import Segment
from wrist_control.metrics import overshoot, rmse

NS = 1_000_000_000
SETTLING_FRACTION = 0.02  # of the amplitude: the paper's 2 % band
FINAL_WINDOW = 0.5  # s at the end of the hold: the steady state
# The laws' feedback bandwidth is well under 1 Hz (K_P 10 s⁻² with K_I, the PID's 0.1): a rate error above this
# is vibration, not tracking lag (the wrist's tendon-spring mode: 6.0 Hz nominal, 3.7 Hz on the mismatch plant;
# bench/bench_mode.py).
VIBRATION_HZ = 2.0


@dataclass
class Recording:
    """Rows as received: state (t_ns, mode, desired p v, feedback_ns, tensions), truth, measured, commands."""

    state: dict[int, tuple] = field(default_factory=dict)  # t_ns -> (mode, desired(2), rate(2), fb_ns, T)
    truth: dict[int, tuple] = field(default_factory=dict)  # t_ns -> (angles(2), rates(2))
    measured: dict[int, tuple] = field(default_factory=dict)  # image stamp ns -> (angles(2), rates(2))
    commands: dict[int, tuple] = field(default_factory=dict)  # t_ns -> (tensions, lengths)
    tendons: dict[int, tuple] = field(default_factory=dict)  # t_ns -> (true tensions, reeled-in lengths)
    # t_ns -> (spring rate scale, payload kg, their standard deviations (2), samples): the law's adaptation
    estimates: dict[int, tuple] = field(default_factory=dict)


def _finite_or_none(value: float) -> float | None:
    return float(value) if value is not None and math.isfinite(value) else None


def settling_after(t: np.ndarray, error: np.ndarray, band: float, since: float) -> float | None:
    """Time from ``since`` until |error| stays within ``band`` to the end of the window; None if never."""
    magnitude = np.linalg.norm(error, axis=1)
    outside = np.flatnonzero(magnitude > band)
    if len(outside) == 0:
        return 0.0
    if outside[-1] == len(t) - 1:
        return None
    return max(0.0, float(t[outside[-1] + 1] - since))


def rate_error_split(t: np.ndarray, desired_rate: np.ndarray, true_rate: np.ndarray) -> dict:
    """Where the rate error e = ω_d − ω (rad/s, per joint) lies: its RMSE while the reference moves and while
    it holds (ω_d = 0), the share of its power above VIBRATION_HZ, and the frequency (Hz) of its spectrum's peak
    above 0.5 Hz. The spectrum is the Hann-windowed periodogram, summed over the joints, of the error sampled at
    the controller's ticks; it needs evenly spaced ticks (None otherwise, as for a window too short)."""
    t = np.asarray(t, dtype=float)
    error = np.asarray(desired_rate, dtype=float) - np.asarray(true_rate, dtype=float)
    holding = np.linalg.norm(np.asarray(desired_rate, dtype=float), axis=1) == 0.0
    split = {
        "rmse_rate_moving_deg_s": math.degrees(rmse(error[~holding])) if np.any(~holding) else None,
        "rmse_rate_holding_deg_s": math.degrees(rmse(error[holding])) if np.any(holding) else None,
        "rate_error_share_vibration": None,
        "rate_error_peak_hz": None,
    }
    spacing = np.diff(t)
    if len(t) < 64 or not np.all(np.isfinite(error)) or np.ptp(spacing) > 1e-6 * spacing[0]:
        return split
    period = float(np.mean(spacing))
    windowed = (error - error.mean(axis=0)) * np.hanning(len(t))[:, None]
    power = np.sum(np.abs(np.fft.rfft(windowed, axis=0)) ** 2, axis=1)
    frequency = np.fft.rfftfreq(len(t), period)
    total = float(power[1:].sum())
    if total > 0.0:
        split["rate_error_share_vibration"] = float(power[frequency > VIBRATION_HZ].sum()) / total
        above = frequency > 0.5
        split["rate_error_peak_hz"] = float(frequency[above][np.argmax(power[above])])
    return split


def segment_metrics(
    recording: Recording, segment: Segment, command_latency: float, reference: Callable | None = None
) -> dict:
    """The figures of one segment over its scored window [start, end] (sim time).

    ``reference(t) -> (angles, rates, ...)`` is the reference as sent (the program): RMSE is taken against it.
    Without it, against the desired motion the controller reported (its governed reference, which for a step
    is the feasible motion it chose, not the jump).
    """
    start_ns, end_ns = round(segment.start * NS), round(segment.end * NS)
    # Ticks without a ground truth are left out here; recording_gaps names them (the run is then degraded).
    ticks = sorted(t for t in recording.state if start_ns <= t <= end_ns and t in recording.truth)
    if len(ticks) < 2:
        raise ValueError(f"{segment.motion}/{segment.profile}: no ticks with ground truth in its window")
    t = np.array(ticks, dtype=float) / NS
    if reference is not None:
        samples = [reference(k / NS) for k in ticks]
        desired = np.array([sample[0] for sample in samples])
        desired_rate = np.array([sample[1] for sample in samples])
    else:
        desired = np.array([recording.state[k][1] for k in ticks])
        desired_rate = np.array([recording.state[k][2] for k in ticks])
    true = np.array([recording.truth[k][0] for k in ticks])
    true_rate = np.array([recording.truth[k][1] for k in ticks])
    target = np.asarray(segment.target)
    amplitude = float(np.linalg.norm(target))
    after_move = t >= segment.move_end - 1e-9
    settling = settling_after(
        t[after_move], true[after_move] - target, SETTLING_FRACTION * amplitude, segment.move_end
    )
    final = t >= t[-1] - FINAL_WINDOW
    # Tensions and work are the plant's (its elastic tendons), not the commanded ones: the kinematic PID
    # commands lengths at a constant nominal tension.
    stamps = [k for k in ticks if k in recording.tendons]
    tensions = np.array([recording.tendons[k][0] for k in stamps]) if stamps else np.zeros((0, 5))
    reeled = np.array([recording.tendons[k][1] for k in stamps]) if stamps else np.zeros((0, 5))
    energy = None
    if len(stamps) > 2:
        tendon_t = np.array(stamps, dtype=float) / NS
        power = np.sum(np.abs(tensions * np.gradient(reeled, tendon_t, axis=0)), axis=1)
        energy = float(np.trapezoid(power, tendon_t))
    frames = sorted(k for k in recording.measured if start_ns <= k <= end_ns and k in recording.truth)
    tracker_rmse = None
    if frames:
        measured = np.array([recording.measured[k][0] for k in frames])
        truth_at = np.array([recording.truth[k][0] for k in frames])
        tracker_rmse = rmse(measured - truth_at)
    latencies = [
        (k - recording.state[k][3]) / NS + command_latency
        for k in ticks
        if recording.state[k][3] > 0 and len(recording.state[k][4])
    ]
    holds = sum(1 for k in ticks if recording.state[k][0] == "hold")
    return {
        "rmse_angle_deg": math.degrees(rmse(desired - true)),
        "rmse_rate_deg_s": math.degrees(rmse(desired_rate - true_rate)),
        "settling_s": _finite_or_none(settling),
        "sse_deg": math.degrees(float(np.mean(np.linalg.norm(true[final] - target, axis=1)))),
        "overshoot_deg": math.degrees(overshoot(true, true[0], target)),
        "peak_tension_n": float(tensions.max()) if len(tensions) else None,
        "energy_j": energy,
        "tracker_rmse_deg": math.degrees(tracker_rmse) if tracker_rmse is not None else None,
        "latency_ms_median": 1000.0 * float(np.median(latencies)) if latencies else None,
        **rate_error_split(t, desired_rate, true_rate),
        "hold_ticks": holds,
        "ticks": len(ticks),
    }


def recording_gaps(recording: Recording, start: float, end: float, period: float) -> list[str]:
    """What the recording lacks between start and end: every controller tick must have a state and a truth."""
    first, last, step = round(start * NS), round(end * NS), round(period * NS)
    expected = range(first + (-first) % step, last + 1, step)
    no_state = [k for k in expected if k not in recording.state]
    no_truth = [k for k in expected if k not in recording.truth]
    problems = []
    if no_state:
        problems.append(f"{len(no_state)} controller ticks missing from /wrist/controller_state")
    if no_truth:
        problems.append(f"{len(no_truth)} ticks missing from /sim/ground_truth")
    return problems


def health_problems(diagnostics: dict[str, dict[str, str]], exit_codes: dict[str, int | None]) -> list[str]:
    """Why a run is degraded, from the last /diagnostics of each node and the nodes' exit codes."""
    problems = []
    sim = diagnostics.get("wrist_sim: rig", {})
    for key, what in (
        ("watchdog_trips", "firmware watchdog trips"),
        ("lockstep_timeouts", "lockstep timeouts (a node did not answer)"),
        ("feedback_races", "controller ticks that missed the newest joint state"),
        ("motor_state_races", "controller ticks that did not fuse the motor state of the clock before"),
    ):
        if int(sim.get(key, "0") or 0):
            problems.append(f"wrist_sim: {sim[key]} {what}")
    if not sim:
        problems.append("wrist_sim: no /diagnostics received")
    driver = next((v for k, v in diagnostics.items() if k.startswith("wrist_driver")), {})
    if not driver:
        problems.append("wrist_driver: no /diagnostics received")
    refused = {k: v for k, v in driver.items() if k.startswith("refused_") and int(v or 0)}
    if refused:
        problems.append(f"wrist_driver: commands refused {refused} (last: {driver.get('last_refusal', '')})")
    if int(driver.get("watchdog_trips", "0") or 0):
        problems.append(f"wrist_driver: {driver['watchdog_trips']} watchdog trips seen by the driver")
    for name, code in exit_codes.items():
        if code not in (0, None):
            problems.append(f"{name}: exited with code {code}")
    return problems


def adaptation_summary(
    recording: Recording, truth: tuple[float, float], start: float, end: float
) -> dict | None:
    """The adaptation's final estimate against the plant's truth (spring rate scale, payload kg), and when
    (s of sim time after ``start``) the estimate's force at 50° first came within 10 % of the truth's for good.

    Only estimates stamped up to ``end`` (sim s, the program's end) count: the graph runs on while the demo
    stops it, for as long as the machine takes, and what it learns then is no part of the study.
    None when the controller published no active estimate (kinematic PID, or adaptation off).
    """
    stamps = sorted(k for k in recording.estimates if k <= round(end * NS))
    if not stamps:
        return None
    final = recording.estimates[stamps[-1]]

    # At ±50° of bend, what the feedforward needs is κ − 0.518 m (the weight's share there, per kg, seen
    # through the angle weight, wrist_control.adaptation): the combination the motions determine.
    def effective(scale: float, payload: float) -> float:
        return scale - WEIGHT_AT_50_DEG * payload

    target = effective(*truth)
    within = [abs(effective(*recording.estimates[k][:2]) - target) <= 0.10 * abs(target) for k in stamps]
    converged = None
    if within[-1]:
        first_bad = max((i for i, ok in enumerate(within) if not ok), default=-1)
        converged = max(0.0, stamps[first_bad + 1] / NS - start)  # 0: within from the first estimate on
    return {
        "spring_rate_scale": final[0],
        "spring_rate_scale_std": final[2],
        "payload_kg": final[1],
        "payload_kg_std": final[3],
        "samples": final[4],
        "truth_spring_rate_scale": truth[0],
        "truth_payload_kg": truth[1],
        "effective_stiffness_at_50deg": effective(final[0], final[1]),
        "truth_effective_stiffness_at_50deg": target,
        "converged_after_s": converged,
    }


WEIGHT_AT_50_DEG = 0.518  # rad per kg over rad: W G / (W K₀ q) at 50° of bend (the model's, see above)
