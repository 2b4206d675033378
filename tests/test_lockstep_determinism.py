"""The simulated rig in lockstep: the whole graph gives the same figures quiet or loaded, fast or paced.

A short closed-loop motion runs through the whole sim graph (rig, tracker on rendered images, controller,
driver over the emulated serial port) twice with the demo: once as fast as the machine allows on a quiet
machine, once paced to the wall clock while a CPU-bound process this test starts competes for the cores.
Every recorded series (controller ticks, ground truth, joint states, commands) and every figure must agree.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np
import pytest
from harness import REPO

SHORT_RUN = ["--quick", "--plants", "nominal", "--profiles", "trajectory"]
SHORT_RUN += ["--duration", "1.0", "--settle", "1.0", "--rest", "0.2"]


def run_demo(results, domain_id: int, extra: list[str]) -> dict:
    command = [sys.executable, "-m", "wrist_bringup.demo", *SHORT_RUN, "--results", str(results),
               "--domain-id", str(domain_id), *extra]  # fmt: skip
    done = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=400, check=False)
    assert done.returncode == 0, (
        f"demo failed ({done.returncode}):\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    )
    return json.loads((results / "latest" / "summary.json").read_text())


def series(results) -> dict[str, np.ndarray]:
    with np.load(results / "latest" / "run.npz") as data:
        return {key: data[key] for key in data.files}


@pytest.mark.timeout(900)
def test_the_same_figures_quiet_and_fast_or_loaded_and_paced(ros_domain, tmp_path):
    quiet = run_demo(tmp_path / "quiet", ros_domain, ["--real-time-factor", "0"])
    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"])  # competes for the two cores
    try:
        deadline = time.monotonic() + 10.0
        while hog.poll() is None and time.monotonic() < deadline and not _busy(hog.pid):
            time.sleep(0.05)
        loaded = run_demo(tmp_path / "loaded", ros_domain, ["--real-time-factor", "1"])
    finally:
        hog.kill()
        hog.wait()
    assert len(quiet["runs"]) == len(loaded["runs"]) == 1
    for key, value in quiet["runs"][0].items():
        other = loaded["runs"][0][key]
        if isinstance(value, float):
            assert other == pytest.approx(value, rel=1e-6, abs=1e-9), f"{key}: quiet {value}, loaded {other}"
        else:
            assert other == value, f"{key}: quiet {value}, loaded {other}"
    for key in ("watchdog_trips", "stale_commands"):
        assert quiet["runs"][0][key] == 0
    # Not only the figures: the recorded series agree sample by sample on every common stamp.
    a, b = series(tmp_path / "quiet"), series(tmp_path / "loaded")
    for name in [k for k in a if not k.endswith("_t_ns")]:
        prefix, values = name.rsplit("-", 1)  # e.g. "computed_torque-nominal", "state_desired"
        stamps = f"{prefix}-{values.split('_')[0]}_t_ns"
        common, index_a, index_b = np.intersect1d(a[stamps], b[stamps], return_indices=True)
        assert len(common) > 0.9 * len(a[stamps]), f"{name}: only {len(common)} common samples"
        np.testing.assert_allclose(b[name][index_b], a[name][index_a], rtol=1e-9, atol=1e-12, err_msg=name)
    # Paced runs take about as long as they simulate; quiet fast runs are not slower than that.
    assert loaded["graph_runs"][0]["real_time_factor"] < 1.5
    check_mcap(tmp_path / "quiet", a)


def check_mcap(results, arrays: dict[str, np.ndarray]) -> None:
    """The run's MCAP file reads back with the same libraries: the topics, counts and content recorded."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    (path,) = (results / "latest").glob("*.mcap")
    with open(path, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        counts = {
            summary.channels[channel].topic: count
            for channel, count in summary.statistics.channel_message_counts.items()
        }
        states = [
            (message.log_time, decoded)
            for _, _, message, decoded in reader.iter_decoded_messages(topics=["/wrist/controller_state"])
        ]
    expected = {"/wrist/controller_state", "/sim/ground_truth", "/wrist/joint_states", "/wrist/tendon_command",
                "/sim/tendons", "/diagnostics", "/wrist/reference", "/aruco/markers", "/clock",
                "/camera/image_raw", "/camera/camera_info", "/sim/tracker/joint_states"}  # fmt: skip
    assert expected <= set(counts), f"missing topics: {expected - set(counts)}"
    prefix = "computed_torque-nominal"
    assert counts["/wrist/controller_state"] == len(arrays[f"{prefix}-state_t_ns"])
    assert counts["/sim/ground_truth"] == len(arrays[f"{prefix}-truth_t_ns"])
    assert counts["/wrist/reference"] == 1
    index = {int(t): k for k, t in enumerate(arrays[f"{prefix}-state_t_ns"])}
    commanding = [(t, state) for t, state in states if len(state.desired_positions)]
    assert len(commanding) > 0.9 * len(states)
    for log_time, state in commanding[:: max(1, len(commanding) // 20)]:
        row = index[log_time]
        assert list(state.desired_positions) == pytest.approx(arrays[f"{prefix}-state_desired"][row].tolist())
        assert state.header.stamp.sec * 1_000_000_000 + state.header.stamp.nanosec == log_time


def _busy(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return int(stat.read().split()[13]) > 10  # utime in clock ticks: the hog is running
    except OSError:
        return False
