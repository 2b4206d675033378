"""demo: the paper's study on the simulated rig, through the whole graph, with a report of what happened.

For every controller × plant it starts the sim graph (graphs/sim.yaml: rig, driver over the emulated
serial port, tracker on rendered images, controller, model service) as separate processes on a private ROS
domain, with the rig's clock held at 0. It sends the whole program (every motion × profile of the run, one
after another: wrist_bringup.demo_program) as one /wrist/reference stamped in sim time, lets the clock run,
records what the controller commanded, what the tracker measured and what the plant really did
(/sim/ground_truth), and writes

    results/demo/<UTC time>/summary.json   every run's figures ({"commit", "seed", "runs": [...]})
    results/demo/<UTC time>/report.md      the figures next to the paper's Table II
    results/demo/<UTC time>/tracking.png   desired vs true angles of each graph run
    results/demo/<UTC time>/*.png          per motion angles and errors of both controllers, step responses,
                                           tensions, the workspace (wrist_bringup.demo_figures)
    results/demo/<UTC time>/run.npz        every recorded series, stamped in sim-time nanoseconds
    results/demo/<UTC time>/<controller>-<plant>.mcap   every topic of that graph run (one camera frame in
                                           ten), CDR with ros2msg schemas: Foxglove Studio, ros2 bag info
    results/demo/latest                    a link to the newest of these folders

The rig runs in lockstep with the loop (wrist_sim.lockstep), so the figures are the same on a quiet or a
busy machine. The demo exits non-zero, naming the cause, when a run degraded: a firmware watchdog trip, a
refused or stale command, a lockstep timeout, tracking lost beyond the controller's feedback timeout, a
node that died, or a recording with gaps. Every number printed comes from this run.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import asdict
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from wrist_bringup.demo_figures import write_figures
from wrist_bringup.demo_metrics import (
    NS,
    VIBRATION_HZ,
    Recording,
    adaptation_summary,
    health_problems,
    recording_gaps,
    segment_metrics,
)
from wrist_bringup.demo_program import PROFILES, Program, build_program
from wrist_bringup.graph import GraphError, load_graph, with_overrides
from wrist_bringup.graph_runner import child_specs, graph_path
from wrist_bringup.mcap_record import McapRecorder, cdr_leading_stamp
from wrist_bringup.runner import GraphProcesses
from wrist_control.reference import SampledReference
from wrist_control.trajectories import JOINT_NAMES

JOINTS = list(JOINT_NAMES)
MOTIONS = ("flexion", "extension", "radial", "ulnar")
# Study name -> (node mode, overrides). computed_torque_camera is the same law on the camera's joint states
# alone (the state estimator off): the difference is what fusing the spools' positions is worth.
CONTROLLERS = {
    "computed_torque": ("computed_torque", []),
    "computed_torque_camera": ("computed_torque", ["wrist_controller.estimator=false"]),
    "kinematic_pid": ("pid", []),
}
# The profiles a study runs when --profiles is not given. The estimator's worth is judged on issue 10's goals,
# the smooth motions; its steps (`--controllers computed_torque_camera --profiles step`) are not the study's,
# and leaving them out keeps `make demo` within its 10 minutes.
STUDY_PROFILES = {"computed_torque_camera": ("trajectory",)}
# The paper's named failure on its rig: springs softer than the controller's model, and the hand loaded.
PLANTS = {
    "nominal": [],
    "mismatch": ["wrist_sim.spring_rate_factor=0.8", "wrist_sim.payload_mass=0.5"],
}
PLANT_TRUTH = {"nominal": (1.0, 0.0), "mismatch": (0.8, 0.5)}  # (spring rate scale, payload kg) of each plant
PAPER_TABLE_II = {  # settling time dc (s), SSE dc (deg), settling kc (s), SSE kc (deg)
    "ulnar": (3.18, 0.014, 5.74, 1.210),
    "radial": (3.41, 0.015, 5.33, 1.300),
    "flexion": (2.81, 0.011, 4.24, 1.195),
    "extension": (2.46, 0.019, 4.91, 1.176),
}
PAPER_RMSE = {"simulation": (0.027, 0.031), "rig": (0.09, 0.07)}  # dc: deg, deg/s


class RunDegradedError(RuntimeError):
    """A run that cannot be reported as a result; the message names the cause."""


class DemoProbe:
    """An in-process node: records the graph's outputs, sends the program, pauses the rig."""

    IMAGE_DECIMATION = 10  # one camera frame in ten goes into the MCAP file

    def __init__(self, domain_id: int, mcap_path: Path) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, qos_profile_sensor_data
        from rclpy.serialization import deserialize_message, serialize_message
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import CameraInfo, Image, JointState
        from std_srvs.srv import SetBool
        from trajectory_msgs.msg import JointTrajectory

        from wrist_interfaces.msg import (
            ArucoMarkers,
            ControllerState,
            ModelEstimate,
            StateEstimate,
            TendonCommand,
        )

        self.serialize, self.deserialize = serialize_message, deserialize_message
        self.image_type = Image
        self.mcap = McapRecorder(mcap_path)
        self.images_seen = 0

        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        # On the wall clock: it reads sim time from the stamps it records, and need not wake at every /clock.
        self.node = rclpy.create_node("wrist_demo", context=self.context)
        self.recording = Recording()
        self.diagnostics: dict[str, dict[str, str]] = {}
        self.diagnostics_received = 0
        self.lock = threading.Lock()
        deep = QoSProfile(depth=5000)  # reliable; deep enough that a busy probe loses nothing
        node = self.node
        # Recorded and read: the CDR bytes go into the file as they came, and are decoded once for the figures.
        for topic, msg_type, handler, qos in (
            ("/wrist/controller_state", ControllerState, self._on_state, deep),
            ("/sim/ground_truth", JointState, self._on_truth, deep),
            ("/wrist/joint_states", JointState, self._on_measured, deep),
            ("/wrist/tendon_command", TendonCommand, self._on_command, deep),
            ("/sim/tendons", JointState, self._on_tendons, deep),
            ("/diagnostics", DiagnosticArray, self._on_diagnostics, 100),
            ("/wrist_controller/model_estimate", ModelEstimate, self._on_estimate, deep),
        ):
            node.create_subscription(
                msg_type,
                topic,
                lambda data, t=topic, m=msg_type, h=handler: h(self._record_raw(t, m, data, decode=True)),
                qos,
                raw=True,
            )
        # Recorded only: taken as the CDR bytes the publisher sent (nothing decoded and encoded again).
        for topic, msg_type in (
            ("/aruco/markers", ArucoMarkers),
            ("/wrist/motor_state", JointState),
            ("/wrist/tendon_state", JointState),
            ("/wrist/state_estimate", StateEstimate),
            ("/sim/tracker/joint_states", JointState),
            ("/clock", Clock),
        ):
            node.create_subscription(
                msg_type,
                topic,
                lambda data, t=topic, m=msg_type: self._record_raw(t, m, data),
                deep,
                raw=True,
            )
        node.create_subscription(
            Image, "/camera/image_raw", self._on_image, qos_profile_sensor_data, raw=True
        )
        self.camera_info = None
        node.create_subscription(
            CameraInfo, "/camera/camera_info", self._on_camera_info, qos_profile_sensor_data
        )
        self.reference = node.create_publisher(JointTrajectory, "/wrist/reference", 10)
        self.pause_client = node.create_client(SetBool, "/wrist_sim/pause")
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(node)
        self._running = True
        self.thread = threading.Thread(target=self._spin, name="demo-probe", daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while self._running and self.context.ok():
            self.executor.spin_once(timeout_sec=0.05)

    # -- recording ----------------------------------------------------------------------------------
    def _record(self, topic: str, message) -> None:
        """Into the MCAP file, at the message's stamp (sim time; /clock at its own)."""
        stamp = message.clock if hasattr(message, "clock") else message.header.stamp
        datatype = type(message).__module__.split(".")[0] + "/msg/" + type(message).__name__
        self.mcap.add(topic, datatype, self.serialize(message), stamp.sec * NS + stamp.nanosec)

    def _record_raw(self, topic: str, msg_type, data: bytes, decode: bool = False):
        """Serialized ``msg_type`` bytes into the MCAP file, at the stamp they open with (their header's, or a
        /clock's own: the first field of each recorded type is a builtin_interfaces/Time); the message
        decoded if ``decode``."""
        datatype = msg_type.__module__.split(".")[0] + "/msg/" + msg_type.__name__
        self.mcap.add(topic, datatype, data, cdr_leading_stamp(data))
        return self.deserialize(data, msg_type) if decode else None

    def _on_image(self, data: bytes) -> None:
        self.images_seen += 1
        if self.images_seen % self.IMAGE_DECIMATION == 1:
            self._record_raw("/camera/image_raw", self.image_type, data)
            if self.camera_info is not None:
                self._record("/camera/camera_info", self.camera_info)

    def _on_camera_info(self, message) -> None:
        self.camera_info = message

    def _on_state(self, message) -> None:
        stamp = message.header.stamp.sec * NS + message.header.stamp.nanosec
        row = (
            message.mode,
            tuple(message.desired_positions) or (np.nan, np.nan),
            tuple(message.desired_velocities) or (np.nan, np.nan),
            message.feedback_stamp.sec * NS + message.feedback_stamp.nanosec,
            tuple(message.tensions),
        )
        with self.lock:
            self.recording.state[stamp] = row

    def _on_truth(self, message) -> None:
        stamp = message.header.stamp.sec * NS + message.header.stamp.nanosec
        with self.lock:
            self.recording.truth[stamp] = (tuple(message.position[:2]), tuple(message.velocity[:2]))

    def _on_measured(self, message) -> None:
        stamp = message.header.stamp.sec * NS + message.header.stamp.nanosec
        rates = tuple(message.velocity[:2]) if len(message.velocity) == 2 else (np.nan, np.nan)
        with self.lock:
            self.recording.measured[stamp] = (tuple(message.position[:2]), rates)

    def _on_command(self, message) -> None:
        stamp = message.header.stamp.sec * NS + message.header.stamp.nanosec
        with self.lock:
            self.recording.commands[stamp] = (tuple(message.tensions), tuple(message.lengths))

    def _on_tendons(self, message) -> None:
        stamp = message.header.stamp.sec * NS + message.header.stamp.nanosec
        with self.lock:
            self.recording.tendons[stamp] = (tuple(message.effort), tuple(message.position))

    def _on_estimate(self, message) -> None:
        if message.active:
            stamp = message.header.stamp.sec * NS + message.header.stamp.nanosec
            std = np.sqrt(np.maximum(np.diag(np.reshape(message.covariance, (2, 2))), 0.0))
            row = (
                message.spring_rate_scale,
                message.payload_mass,
                float(std[0]),
                float(std[1]),
                message.samples,
            )
            with self.lock:
                self.recording.estimates[stamp] = row

    def _on_diagnostics(self, message) -> None:
        with self.lock:
            for status in message.status:
                self.diagnostics[status.name] = {kv.key: kv.value for kv in status.values}
                self.diagnostics[status.name]["_message"] = status.message
            self.diagnostics_received += 1

    def latest_truth(self) -> float:
        with self.lock:
            return max(self.recording.truth, default=0) / NS

    # -- the rig --------------------------------------------------------------------------------------
    def pause(self, pause: bool, deadline: float, check=lambda: None) -> float | None:
        """Pause (True: returns the sim time it stopped at) or run the rig (False); ``check()`` raises when
        waiting on is pointless (a node of the graph has exited)."""
        from std_srvs.srv import SetBool

        while time.monotonic() < deadline:
            check()
            if not self.pause_client.wait_for_service(timeout_sec=0.5):
                continue
            future = self.pause_client.call_async(SetBool.Request(data=pause))
            attempt = min(deadline, time.monotonic() + 2.0)
            while not future.done() and time.monotonic() < attempt:
                time.sleep(0.01)
            if not future.done():
                # Lost (a service answers only once it has discovered the client's reply reader): the
                # call is idempotent, so ask again.
                self.pause_client.remove_pending_request(future)
                continue
            message = future.result().message
            if not pause:
                return None
            if message.startswith("paused at "):
                return float(message.split()[2])
            time.sleep(0.05)
        raise RunDegradedError(
            f"wrist_sim did not {'pause' if pause else 'run'} (its ~/pause service) in time"
        )

    def send_program(self, program: Program, deadline: float) -> None:
        from builtin_interfaces.msg import Duration
        from rclpy.duration import Duration as RclDuration
        from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

        while self.reference.get_subscription_count() == 0:
            if time.monotonic() > deadline:
                raise RunDegradedError("the controller never subscribed to /wrist/reference")
            time.sleep(0.05)
        message = JointTrajectory(joint_names=JOINTS)
        for t, p, v, a in zip(
            program.times, program.positions, program.velocities, program.accelerations, strict=True
        ):
            sec, nanosec = divmod(round(float(t) * NS), NS)
            message.points.append(
                JointTrajectoryPoint(positions=p.tolist(), velocities=v.tolist(), accelerations=a.tolist(),
                                     time_from_start=Duration(sec=sec, nanosec=nanosec))
            )  # fmt: skip
        message.header.stamp.sec, message.header.stamp.nanosec = divmod(round(program.start * NS), NS)
        self.reference.publish(message)
        self._record("/wrist/reference", message)
        # The rig is paused: once every subscriber has the program, the controller holds it before the
        # first /clock of the run reaches it.
        if not self.reference.wait_for_all_acked(RclDuration(seconds=max(1.0, deadline - time.monotonic()))):
            raise RunDegradedError("the controller did not acknowledge the program on /wrist/reference")

    def close(self) -> None:
        self._running = False
        self.thread.join(timeout=5.0)
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)
        self.mcap.close()


def run_graph(
    controller: str, plant: str, segments: list[tuple[str, str]], args, workdir: Path, log
) -> tuple[list[dict], dict, Recording]:
    """One graph run: a fresh sim graph with this controller and plant, the whole program, its figures."""
    domain_id = args.domain_id if args.domain_id is not None else random.randint(120, 199)
    os.environ["ROS_DOMAIN_ID"] = str(domain_id)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    link = str(workdir / f"ttyWRIST-{controller}-{plant}")
    overrides = [
        "wrist_sim.start_paused=true",
        f"wrist_sim.real_time_factor={args.real_time_factor}",
        f"wrist_sim.seed={args.seed}",
        *PLANTS[plant],
        *CONTROLLERS[controller][1],
        *args.set,
    ]
    arguments = {"port": link, "mode": CONTROLLERS[controller][0]}
    graph = with_overrides(load_graph(graph_path("sim"), arguments), overrides)
    sim_parameters = {**sim_defaults(), **graph.node("wrist_sim").parameters}
    run_directory = workdir / f"{controller}-{plant}"
    run_directory.mkdir(parents=True, exist_ok=True)
    processes = GraphProcesses(child_specs(graph, run_directory), output=log)
    processes.start()
    probe = DemoProbe(domain_id, args.mcap_directory / f"{controller}-{plant}.mcap")
    exit_codes: dict[str, int | None] = {}
    wall_start = time.monotonic()

    def nodes_alive() -> None:
        dead = [c.name for c in processes.children if processes.returncode(c.name) is not None]
        if dead:
            raise RunDegradedError(f"node(s) {dead} exited during the run")

    try:
        paused_at = probe.pause(True, time.monotonic() + 300.0, check=nodes_alive)
        program = build_program(
            segments, np.deg2rad(args.amplitude_deg), args.duration, args.settle, args.rest, paused_at + 0.01
        )
        probe.send_program(program, time.monotonic() + 30.0)
        probe.pause(False, time.monotonic() + 30.0, check=nodes_alive)
        run_start = time.monotonic()
        last_print = run_start
        end = program.end + 0.05
        while probe.latest_truth() < end:
            nodes_alive()
            now = time.monotonic()
            if now - last_print > 5.0:
                sim_t = probe.latest_truth()
                done = (sim_t - paused_at) / (end - paused_at)
                rate = (sim_t - paused_at) / max(now - run_start, 1e-9)
                print(f"demo:   {controller}/{plant}: sim {sim_t:6.1f} of {end:.1f} s ({100 * done:3.0f} %), "
                      f"{rate:.2f}x real time", flush=True)  # fmt: skip
                last_print = now
            time.sleep(0.05)
        run_wall = time.monotonic() - run_start
        probe.pause(True, time.monotonic() + 30.0)
        # Fresh diagnostics of every node after the program (they publish at >= 1 Hz on the wall clock).
        seen = probe.diagnostics_received
        deadline = time.monotonic() + 5.0
        while probe.diagnostics_received < seen + 6 and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        probe.close()
        processes.request_stop("demo run finished")
        for result in processes.stop():
            exit_codes[result.name] = -9 if result.killed else result.returncode
    with probe.lock:
        recording, diagnostics = probe.recording, dict(probe.diagnostics)
    problems = health_problems(diagnostics, exit_codes)
    control_period = float(sim_parameters["control_period"])
    problems += recording_gaps(recording, program.segments[0].start, program.end, control_period)
    command_latency = float(sim_parameters["command_latency"])
    runs = []
    # RMSE against the reference as sent: for a step, the jump itself, not the motion the governor made of it.
    sent = SampledReference(JOINT_NAMES, program.times, program.positions, program.velocities,
                            program.accelerations, start_time=program.start)  # fmt: skip
    for segment in program.segments:
        figures = segment_metrics(recording, segment, command_latency, reference=_jumps_at_rest(sent))
        if figures["hold_ticks"]:
            problems.append(
                f"{segment.motion}/{segment.profile}: tracking lost beyond the feedback timeout for "
                f"{figures['hold_ticks']} ticks (the controller held)"
            )
        runs.append({"controller": controller, "plant": plant, "motion": segment.motion,
                     "profile": segment.profile, **figures,
                     "watchdog_trips": int(diagnostics.get("wrist_sim: rig", {}).get("watchdog_trips", 0)),
                     "stale_commands": int(_driver(diagnostics).get("refused_stale", 0))})  # fmt: skip
    info = {
        "controller": controller,
        "plant": plant,
        "domain_id": domain_id,
        "sim_seconds": program.end - paused_at,
        "wall_seconds": run_wall,
        "wall_seconds_with_startup": time.monotonic() - wall_start,
        "real_time_factor": (program.end - paused_at) / run_wall,
        "problems": problems,
        "segments": [asdict(s) for s in program.segments],
        "adaptation": adaptation_summary(
            recording, PLANT_TRUTH[plant], program.segments[0].start, program.end
        ),
    }
    return runs, info, recording


def _jumps_at_rest(reference: SampledReference):
    """``reference.sample`` but for a step's 1 µs jump, where a rate (~1e6 rad/s) means nothing: 0 there."""

    def sample(t: float):
        angles, rates, accelerations = reference.sample(t)
        i = int(np.searchsorted(reference.times, t - reference.start_time, side="right")) - 1
        if 0 <= i < len(reference.times) - 1 and reference.times[i + 1] - reference.times[i] < 1e-3:
            rates = np.zeros_like(rates)
        return angles, rates, accelerations

    return sample


def sim_defaults() -> dict:
    """wrist_sim's parameters as its installed YAML sets them (the graph may override some)."""
    from wrist_parameters.ros import package_defaults
    from wrist_sim.parameters import SPECS

    return package_defaults("wrist_sim", "wrist_sim", SPECS)


def _driver(diagnostics: dict) -> dict:
    return next((v for k, v in diagnostics.items() if k.startswith("wrist_driver")), {})


def save_recordings(path: Path, recordings: dict) -> None:
    """Every recorded series of every graph run, keyed "<controller>-<plant>-<series>" (stamps in ns)."""
    arrays = {}
    for (controller, plant), recording in recordings.items():
        prefix = f"{controller}-{plant}"
        ticks = sorted(recording.state)
        arrays[f"{prefix}-state_t_ns"] = np.array(ticks, dtype=np.int64)
        arrays[f"{prefix}-state_desired"] = np.array([recording.state[k][1] for k in ticks])
        arrays[f"{prefix}-state_feedback_ns"] = np.array(
            [recording.state[k][3] for k in ticks], dtype=np.int64
        )
        for series in ("truth", "measured"):
            stamps = sorted(getattr(recording, series))
            arrays[f"{prefix}-{series}_t_ns"] = np.array(stamps, dtype=np.int64)
            arrays[f"{prefix}-{series}"] = np.array(
                [np.concatenate(getattr(recording, series)[k]) for k in stamps]
            )
        for series in ("commands", "tendons"):
            stamps = sorted(getattr(recording, series))
            arrays[f"{prefix}-{series}_t_ns"] = np.array(stamps, dtype=np.int64)
            arrays[f"{prefix}-{series}"] = np.array(
                [np.concatenate(getattr(recording, series)[k]) for k in stamps]
            )
    np.savez_compressed(path, **arrays)


def _commit() -> str | None:
    try:
        result = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10,
                                cwd=Path(__file__).resolve().parent, check=False)  # fmt: skip
    except (OSError, subprocess.TimeoutExpired):
        return None
    return result.stdout.strip() or None


def _fmt(value, digits: int = 3) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


# Issue 10's goals for computed torque, mean over the motions, smooth trajectories: angle RMSE (°), rate RMSE
# (°/s), steady-state error (°) per plant.
ACCURACY_GOALS = {"nominal": (0.027, 0.031, 0.01), "mismatch": (0.05, 0.07, 0.02)}


def _mean_of(values: list) -> float | None:
    """The mean of the figures that exist (None where none does: a figure is never made up)."""
    present = [v for v in values if v is not None]
    return float(np.mean(present)) if present else None


def estimator_section(runs: list[dict]) -> list[str]:
    """The state estimator on (computed_torque) and off (computed_torque_camera), against the goals."""
    lines = ["", "## State estimator: the camera fused with the spools' positions, on and off", "",
             "computed_torque fuses the camera's joint states with the angles the spools' positions give through "
             "the model (wrist_control estimator.py); computed_torque_camera is the same law on the camera's "
             "joint states alone. Means over the motions; the goals are the paper's simulation (nominal) and "
             "its rig's margin (mismatch).", "",
             "| plant | profile | estimator | RMSE (°) | RMSE rate (°/s) | SSE (°) | goal RMSE / rate / SSE |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    header = len(lines)
    for plant in PLANTS:
        for profile in PROFILES:
            for controller, state in (("computed_torque", "on"), ("computed_torque_camera", "off")):
                members = [
                    r
                    for r in runs
                    if (r["controller"], r["plant"], r["profile"]) == (controller, plant, profile)
                ]
                if not members:
                    continue
                angle, rate, sse = (
                    _mean_of([r[key] for r in members])
                    for key in ("rmse_angle_deg", "rmse_rate_deg_s", "sse_deg")
                )
                goal = "/".join(f"{g:g}" for g in ACCURACY_GOALS[plant]) if profile == "trajectory" else "—"
                lines.append(f"| {plant} | {profile} | {state} | {_fmt(angle)} | {_fmt(rate)} | {_fmt(sse, 4)} "
                             f"| {goal} |")  # fmt: skip
    return lines if len(lines) > header else []


def rate_section(runs: list[dict]) -> list[str]:
    """Where the smooth motions' rate error lies: moving or holding, vibration or tracking (means over motions)."""
    lines = ["", "## Where the rate error lies (smooth motions)", "",
             f"The rate error split by what the reference does (moving, or holding at rest), the share of its power "
             f"above {VIBRATION_HZ:g} Hz (the laws' feedback is far slower: above it is vibration, not tracking lag) "
             "and the frequency of its spectrum's peak. The wrist's tendon-spring mode, at rest: 6.0 Hz, damping "
             "ratio 0.22 (nominal), 3.7 Hz, 0.16 (mismatch); one microstep of one spool (at 6400/rev) rings it to "
             "0.098°/s (`python bench/bench_mode.py`).", "",
             "| controller | plant | RMSE rate (°/s) | moving | holding | power above "
             f"{VIBRATION_HZ:g} Hz | peak (Hz) |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    header = len(lines)
    for controller in dict.fromkeys(r["controller"] for r in runs):
        for plant in PLANTS:
            members = [r for r in runs if (r["controller"], r["plant"], r["profile"])
                       == (controller, plant, "trajectory")]  # fmt: skip
            if not members:
                continue
            total, moving, holding, share, peak = (
                _mean_of([r.get(key) for r in members])
                for key in ("rmse_rate_deg_s", "rmse_rate_moving_deg_s", "rmse_rate_holding_deg_s",
                            "rate_error_share_vibration", "rate_error_peak_hz")
            )  # fmt: skip
            shown = "—" if share is None else f"{100 * share:.0f} %"
            lines.append(f"| {controller} | {plant} | {_fmt(total)} | {_fmt(moving)} | {_fmt(holding)} "
                         f"| {shown} | {_fmt(peak, 1)} |")  # fmt: skip
    return lines if len(lines) > header else []


def write_report(directory: Path, summary: dict, infos: list[dict], recordings: dict) -> None:
    runs = summary["runs"]
    lines = [
        "# Demo: the paper's study on the simulated rig, through the whole graph",
        "",
        f"Run {directory.name} (UTC) at commit {summary['commit']}, seed {summary['seed']}. Every figure is "
        "the plant's true angle (/sim/ground_truth) against the desired one, at every controller tick, in the "
        "scored window of each motion: from its start to the end of the hold at the target.",
        "Settling time: from the step (or from the end of the smooth trajectory) until the true angle stays "
        "within 2 % of the amplitude of the target, to the end of the hold; — if it never does. Steady-state "
        "error: mean distance to the target over the last 0.5 s of the hold. Latency: from the image's "
        "exposure to the command in force at the device, in sim time (the lockstep makes it the configured "
        "one, plus the wait for the next tick).",
        "",
        "| controller | plant | motion | profile | RMSE (°) | RMSE rate (°/s) | settling (s) | SSE (°) "
        "| overshoot (°) | peak T (N) | energy (J) | tracker RMSE (°) | latency (ms) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in runs:
        lines.append(
            f"| {r['controller']} | {r['plant']} | {r['motion']} | {r['profile']} | {_fmt(r['rmse_angle_deg'])} "
            f"| {_fmt(r['rmse_rate_deg_s'])} | {_fmt(r['settling_s'], 2)} | {_fmt(r['sse_deg'])} "
            f"| {_fmt(r['overshoot_deg'])} | {_fmt(r['peak_tension_n'], 1)} | {_fmt(r['energy_j'])} "
            f"| {_fmt(r['tracker_rmse_deg'])} | {_fmt(r['latency_ms_median'], 1)} |"
        )
    lines += ["", "## Against the paper's Table II (settling s / SSE °)", "",
              "| motion | ours dc | paper dc | ours kc | paper kc |", "|---|---|---|---|---|"]  # fmt: skip
    for motion in MOTIONS:

        def pick(controller: str, motion=motion):
            found = [r for r in runs if r["controller"] == controller and r["motion"] == motion
                     and r["plant"] == "nominal" and r["profile"] == "step"] or [
                     r for r in runs if r["controller"] == controller and r["motion"] == motion
                     and r["plant"] == "nominal"]  # fmt: skip
            return f"{_fmt(found[0]['settling_s'], 2)} / {_fmt(found[0]['sse_deg'])}" if found else "—"

        paper = PAPER_TABLE_II[motion]
        lines.append(f"| {motion} | {pick('computed_torque')} | {paper[0]} / {paper[1]} "
                     f"| {pick('kinematic_pid')} | {paper[2]} / {paper[3]} |")  # fmt: skip
    lines += ["", "## Mean RMSE over the motions, against the paper", "",
              "| controller | plant | profile | RMSE (°) | RMSE rate (°/s) | paper simulation | paper rig |",
              "|---|---|---|---|---|---|---|"]  # fmt: skip
    groups: dict[tuple[str, str, str], list[dict]] = {}
    for r in runs:
        groups.setdefault((r["controller"], r["plant"], r["profile"]), []).append(r)
    for (controller, plant, profile), members in groups.items():
        angle = float(np.mean([r["rmse_angle_deg"] for r in members]))
        rate = float(np.mean([r["rmse_rate_deg_s"] for r in members]))
        simulation, rig = ("0.027° / 0.031°/s", "0.09° / 0.07°/s") if controller.startswith("computed_torque") else (
            "0.241° / 0.292°/s", "—")  # fmt: skip
        lines.append(
            f"| {controller} | {plant} | {profile} | {angle:.3f} | {rate:.3f} | {simulation} | {rig} |"
        )
    lines += estimator_section(runs)
    lines += rate_section(runs)
    lines += [
        "",
        "## What differs from the paper's setup",
        "",
        "The paper's simulation fed back the true angles to actuators that produce the commanded tensions; its rig "
        "measured with a camera and drove real steppers. Here the whole graph is in the loop: the plant is the GVS rod "
        "with elastic tendons on microstepped, slew-limited stepper spools (a command is a position, and tension comes "
        "from the tendon's stretch), the feedback is the ArUco tracker on rendered 640×480 images (30 Hz, 50 ms from "
        "exposure to joint state, its own error against the truth in the table), the commands go through the driver "
        "and the emulated Arduino over a pseudo-terminal (5 ms to targets in force), and the controller runs at "
        "100 Hz. The step profile is a jump of the reference to 50°, which the paper's trajectories never asked of "
        "its controller; the motors' speed limit bounds every step response. The mismatch plant has springs 20 % "
        "softer than the controller's model and a 0.5 kg payload the controller does not know of.",
    ]
    adapted = [info for info in infos if info.get("adaptation")]
    if adapted:
        lines += ["", "## Adaptation: the controller's estimate of the rig", "",
                  "The computed-torque law estimates the springs' rate (as a fraction of its model's) and the payload "
                  "online, wherever the wrist holds still (wrist_control adaptation.py). At a single amplitude the two "
                  "pull the same way: the motions here (all to 50°) determine the combination the feedforward needs "
                  "there, κ − 0.518 m (the effective stiffness at 50°), and the two only as far as the nonlinearity of "
                  "gravity separates them (± is the estimate's own standard deviation).", "",
                  "| controller | plant | spring rate scale (truth) | payload kg (truth) | effective at 50° (truth) "
                  "| within 10 % after (s) | samples |", "|---|---|---|---|---|---|---|"]  # fmt: skip
        for info in adapted:
            a = info["adaptation"]
            converged = "—" if a["converged_after_s"] is None else f"{a['converged_after_s']:.1f}"
            scale = f"{a['spring_rate_scale']:.3f} ± {a['spring_rate_scale_std']:.3f}"
            scale += f" ({a['truth_spring_rate_scale']:g})"
            payload = f"{a['payload_kg']:.3f} ± {a['payload_kg_std']:.3f} ({a['truth_payload_kg']:g})"
            effective = (
                f"{a['effective_stiffness_at_50deg']:.3f} ({a['truth_effective_stiffness_at_50deg']:.3f})"
            )
            lines.append(f"| {info['controller']} | {info['plant']} | {scale} | {payload} | {effective} "
                         f"| {converged} | {a['samples']} |")  # fmt: skip
    lines += ["", "## Graph runs", "", "| controller | plant | sim s | wall s | real-time factor | problems |",
              "|---|---|---|---|---|---|"]  # fmt: skip
    for info in infos:
        lines.append(f"| {info['controller']} | {info['plant']} | {info['sim_seconds']:.1f} "
                     f"| {info['wall_seconds']:.1f} | {info['real_time_factor']:.2f} "
                     f"| {'; '.join(info['problems']) or 'none'} |")  # fmt: skip
    (directory / "report.md").write_text("\n".join(lines) + "\n")
    if not recordings:
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(len(recordings), 2, sharex=True, figsize=(12, 2.6 * len(recordings)),
                                squeeze=False)  # fmt: skip
    for row, ((controller, plant), recording) in enumerate(recordings.items()):
        ticks = sorted(recording.state)
        t = np.array(ticks) / NS
        desired = np.array([recording.state[k][1] for k in ticks])
        truth = np.array([recording.truth[k][0] if k in recording.truth else (np.nan, np.nan) for k in ticks])
        for k, joint in enumerate(JOINTS):
            axes[row][k].plot(t, np.rad2deg(desired[:, k]), label="desired")
            axes[row][k].plot(t, np.rad2deg(truth[:, k]), label="true")
            axes[row][k].set_ylabel(f"{joint} (°)")
            axes[row][k].set_title(f"{controller}, {plant}", fontsize=9)
        axes[row][0].legend(loc="upper right", fontsize=8)
    for k in range(2):
        axes[-1][k].set_xlabel("sim time (s)")
    figure.tight_layout()
    figure.savefig(directory / "tracking.png", dpi=90)
    plt.close(figure)


def run(args) -> int:
    motions = [m.strip() for m in args.motions.split(",") if m.strip()]
    explicit_profiles = args.profiles is not None
    profiles = [p.strip() for p in (args.profiles or ",".join(PROFILES)).split(",") if p.strip()]
    controllers = [c.strip() for c in args.controllers.split(",") if c.strip()]
    plants = [p.strip() for p in args.plants.split(",") if p.strip()]
    for what, chosen, allowed in (("motion", motions, MOTIONS), ("profile", profiles, PROFILES),
                                  ("controller", controllers, CONTROLLERS), ("plant", plants, PLANTS)):  # fmt: skip
        unknown = [c for c in chosen if c not in allowed]
        if unknown or not chosen:
            print(
                f"demo: unknown {what}(s) {unknown or chosen}; choose from {list(allowed)}", file=sys.stderr
            )
            return 2
    if not 0.0 < args.amplitude_deg <= 50.0:
        print(f"demo: --amplitude-deg must be in (0, 50], got {args.amplitude_deg}", file=sys.stderr)
        return 2
    if not args.real_time_factor >= 0.0:
        print(f"demo: --real-time-factor must be >= 0, got {args.real_time_factor}", file=sys.stderr)
        return 2
    try:  # a bad --set is named before any node starts
        with_overrides(load_graph(graph_path("sim"), {"port": "/dev/null"}), args.set)
    except GraphError as error:
        print(f"demo: --set: {error}", file=sys.stderr)
        return 2
    segments = [(m, p) for p in profiles for m in motions]
    _stop_on_sigterm()  # from here on nodes run: a SIGTERM must stop them too
    workdir = Path(tempfile.mkdtemp(prefix="wrist-demo-"))
    log_path = workdir / "graph.log"
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    directory = Path(args.results) / stamp
    directory.mkdir(parents=True, exist_ok=True)
    args.mcap_directory = directory
    combos = [(c, p) for c in controllers for p in plants]
    chosen = {  # controller -> its segments: every profile asked for, or the study's own when none was
        c: segments if explicit_profiles else [s for s in segments if s[1] in STUDY_PROFILES.get(c, PROFILES)]
        for c in controllers
    }
    combos = [(c, p) for c, p in combos if chosen[c]]
    counts = sorted({len(chosen[c]) for c, _ in combos})
    print(f"demo: {len(combos)} graph run(s) of {' or '.join(map(str, counts))} motion(s) each; "
          f"node logs in {log_path}")  # fmt: skip
    all_runs, infos, recordings = [], [], {}
    started = time.monotonic()
    with open(log_path, "w") as log:
        for index, (controller, plant) in enumerate(combos, 1):
            elapsed = time.monotonic() - started
            remaining = (
                ""
                if index == 1
                else f", about {elapsed / (index - 1) * (len(combos) - index + 1):.0f} s left"
            )
            print(f"demo: run {index} of {len(combos)}: {controller} on the {plant} plant "
                  f"(elapsed {elapsed:.0f} s{remaining})", flush=True)  # fmt: skip
            try:
                runs, info, recording = run_graph(controller, plant, chosen[controller], args, workdir, log)
            except (RunDegradedError, ValueError) as error:
                print(f"demo: FAILED: {controller}/{plant}: {error} (node logs: {log_path})", file=sys.stderr)
                return 1
            all_runs += runs
            infos.append(info)
            recordings[(controller, plant)] = recording
            print(f"demo:   {controller}/{plant}: {info['sim_seconds']:.1f} s of sim time in "
                  f"{info['wall_seconds']:.1f} s ({info['real_time_factor']:.2f}x real time)", flush=True)  # fmt: skip
    summary = {"commit": _commit(), "seed": args.seed, "real_time_factor": args.real_time_factor,
               "runs": all_runs, "graph_runs": infos}  # fmt: skip
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "summary.json").write_text(json.dumps(summary, indent=2))
    write_report(directory, summary, infos, recordings)
    save_recordings(directory / "run.npz", recordings)
    figures = write_figures(directory, infos, recordings)
    latest = Path(args.results) / "latest"
    if latest.is_symlink() or latest.exists():
        latest.unlink()
    latest.symlink_to(directory.name)
    print((directory / "report.md").read_text())
    print(f"demo: results in {directory} ({time.monotonic() - started:.0f} s); figures: {', '.join(figures)}")
    problems = [f"{i['controller']}/{i['plant']}: {p}" for i in infos for p in i["problems"]]
    if problems:
        print("demo: FAILED, the run degraded:\n  " + "\n  ".join(problems), file=sys.stderr)
        return 1
    return 0


def _stop_on_sigterm() -> None:
    """SIGTERM ends the demo like Ctrl-C: the graph's nodes are stopped, not left running."""
    import signal

    def handler(signum, _frame) -> None:
        raise KeyboardInterrupt(f"received {signal.Signals(signum).name}")

    signal.signal(signal.SIGTERM, handler)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__.split("\n\n")[0])
    parser.add_argument("--motions", default=",".join(MOTIONS), help="comma-separated motions")
    parser.add_argument(
        "--profiles",
        default=None,
        help="comma-separated: trajectory, step (default: both; computed_torque_camera the trajectories only)",
    )
    parser.add_argument("--controllers", default=",".join(CONTROLLERS), help=", ".join(CONTROLLERS))
    parser.add_argument("--plants", default=",".join(PLANTS), help="comma-separated plants")
    parser.add_argument("--quick", action="store_true", help="flexion only, computed torque, nominal plant")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NODE.PARAM=VALUE",
        help="a parameter of a node of every graph run (repeatable), after the study's own",
    )
    parser.add_argument("--amplitude-deg", type=float, default=50.0, help="motion amplitude (°, at most 50)")
    parser.add_argument("--duration", type=float, default=2.0, help="duration of each move (sim s)")
    parser.add_argument("--settle", type=float, default=3.0, help="time held at the target (sim s)")
    parser.add_argument("--rest", type=float, default=1.5, help="time at neutral between motions (sim s)")
    parser.add_argument("--real-time-factor", type=float, default=0.0, help="0: as fast as possible")
    parser.add_argument("--seed", type=int, default=0, help="seed of the camera noise")
    parser.add_argument("--results", default="results/demo", help="folder for the reports")
    parser.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: random 120-199)")
    args = parser.parse_args(argv)
    if args.quick:
        args.motions, args.controllers, args.plants = "flexion", "computed_torque", "nominal"
    try:
        return run(args)
    except KeyboardInterrupt as stop:
        print(f"demo: stopped ({stop or 'Ctrl-C'}); the graph's nodes were stopped", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
