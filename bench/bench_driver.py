"""Benchmark of the wrist stepper serial link: command-to-ACK latency and the maximum sustained command rate.

Link level (wrist_driver.link.DeviceLink, stop-and-wait, one SET_MOTION per round trip, over a pty: the
driver's command frame since protocol 2, targets and velocities, 38 bytes on the wire):
  - against the Python device emulator (the simulated rig's firmware),
  - against the host build of the C++ firmware core (firmware/build-host/wrist_fw_host --pty),
  - against the emulator with 5 % of replies dropped (the cost of retries).
Simulated Mega (unless simavr or the AVR toolchain is missing): the real wrist_fw.elf in simavr at 16 MHz,
bytes at 115200 Bd on USART0: SET_MOTION and (for comparison) SET_TARGETS → ACK latency in simulated time
(first request byte sent to the ACK's last byte received; the USB bridge of a real board is not modelled)
while all four motors run at full speed, the step interrupt's cycles per tick, and the driver's own schedule
at 100 Hz (a SET_MOTION every 10 ms and a GET_STATUS every 20 ms): the share of the link it keeps busy.
Node level (unless --no-ros): the driver_node process against the emulator: latency from publishing a
TendonCommand to the new step targets arriving in the device, and the sustained rate of SET_MOTION the
node delivers when commands are published faster than it can send them (it keeps only the newest).

    python bench/bench_driver.py [--commands N] [--seconds S] [--no-ros]

Prints a table and writes the same numbers to results/bench/driver.json. On a pty the baud rate plays no
part: these figures are the software's, not the Mega's USB link's (see bench/driver.md).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import serial

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "ros_ws" / "src" / "wrist_driver"
sys.path.insert(0, str(PACKAGE))
sys.path.insert(0, str(PACKAGE / "test"))

from firmware_host import HostFirmware, run_avr  # noqa: E402

from wrist_driver.emulator import DeviceEmulator, Faults  # noqa: E402
from wrist_driver.framing import FrameParser, encode_frame  # noqa: E402
from wrist_driver.link import DeviceLink  # noqa: E402
from wrist_driver.messages import (  # noqa: E402
    MsgType,
    encode_enable,
    encode_hello,
    encode_limits,
    encode_motion,
    encode_targets,
)


def percentiles(samples_s: list[float]) -> dict[str, float]:
    values = np.array(samples_s) * 1000.0
    return {
        "median_ms": float(np.median(values)),
        "p95_ms": float(np.percentile(values, 95)),
        "p99_ms": float(np.percentile(values, 99)),
        "max_ms": float(values.max()),
    }


def motion_body(i: int) -> bytes:
    """A SET_MOTION body that changes with i: targets (steps) and velocities (millisteps/s) of both signs."""
    return encode_motion([i % 1000, -(i % 1000), i % 37, 0], [1_000_000, -250_000, 3_000 * (i % 7), 0])


def link_figures(port: str, commands: int, seconds: float) -> dict:
    """Latency of SET_MOTION → ACK over `commands` requests, then back-to-back requests for `seconds`."""
    link = DeviceLink(serial.Serial(port, 115200, timeout=0.002), reply_timeout=0.05, max_retries=5)
    try:
        hello = link.hello()
        link.set_limits([hello.max_step_rate] * 4, [1000000] * 4)
        link.set_enable(True)
        latencies = []
        for i in range(commands):
            body = motion_body(i)
            started = time.perf_counter()
            link.request(MsgType.SET_MOTION, body)
            latencies.append(time.perf_counter() - started)
        sent = 0
        started = time.perf_counter()
        while time.perf_counter() - started < seconds:
            link.request(MsgType.SET_MOTION, motion_body(sent))
            sent += 1
        elapsed = time.perf_counter() - started
        return {
            "set_motion_to_ack": percentiles(latencies),
            "sustained_commands_per_s": sent / elapsed,
            "retries": link.stats.retries,
            "timeouts": link.stats.timeouts,
        }
    finally:
        link.close()


AVR_SETUP = [
    (10.0, encode_frame(MsgType.HELLO, 1, encode_hello())),
    (20.0, encode_frame(MsgType.SET_LIMITS, 2, encode_limits([5000] * 4, [200_000] * 4))),
    (30.0, encode_frame(MsgType.SET_ENABLE, 3, encode_enable(True))),
]


def avr_latencies(requests: list[tuple[float, bytes]], workdir: Path):
    """Run the simulated Mega on AVR_SETUP + requests (ms, wire); each request's latency to its reply (s)."""
    run = run_avr(AVR_SETUP + requests, 20, workdir)
    parser = FrameParser()
    replies = [(time_us / 1e6, frame) for time_us, data in run.frames for frame in parser.feed(data)]
    replies = replies[len(AVR_SETUP) :]  # then one reply per request, in order
    wanted = [MsgType.STATUS if wire[1] == MsgType.GET_STATUS else MsgType.ACK for _, wire in requests]
    if [frame.msg_type for _, frame in replies] != wanted:
        raise RuntimeError(
            f"simulated Mega: expected {len(wanted)} replies, got {[f.msg_type for _, f in replies]}"
        )
    return run, [reply_at - at / 1000.0 for (reply_at, _), (at, _) in zip(replies, requests, strict=True)]


def avr_figures(commands: int, workdir: Path) -> dict | None:
    """SET_MOTION (and SET_TARGETS) every 5 ms to the simulated Mega while its motors run at 5000 steps/s, and
    the driver's 100 Hz schedule; None if simavr or the AVR toolchain is unavailable."""
    import pytest

    def at_full_speed(msg_type: MsgType) -> list[tuple[float, bytes]]:
        requests = []
        for i in range(commands):
            sign = (
                1 if (i // 100) % 2 == 0 else -1
            )  # reverse now and then: direction changes cost the ISR most
            targets = [sign * 100_000, -sign * 100_000, sign * 100_000, -sign * 100_000]
            body = (
                encode_motion(targets, [sign * 5_000_000, -sign * 5_000_000] * 2)
                if msg_type == MsgType.SET_MOTION
                else encode_targets(targets)
            )
            requests.append((40.0 + 5.0 * i, encode_frame(msg_type, (4 + i) & 0xFF, body)))
        return requests

    try:
        run, motion = avr_latencies(at_full_speed(MsgType.SET_MOTION), workdir)
    except pytest.skip.Exception as skipped:
        print(f"simulated Mega skipped: {skipped}")
        return None
    fixed_run, targets = avr_latencies(at_full_speed(MsgType.SET_TARGETS), workdir)
    # The driver at 100 Hz: a command every 10 ms, a status poll every 20 ms in between (stop-and-wait).
    schedule, target = [], 0
    for i in range(commands):
        at = 40.0 + 10.0 * i
        velocity = 400_000 if (i // 50) % 2 == 0 else -400_000  # a triangle: 4 steps per 10 ms, to and fro
        body = encode_motion([target] * 4, [velocity] * 4)
        target += velocity // 100_000
        schedule.append((at, encode_frame(MsgType.SET_MOTION, (4 + 2 * i) & 0xFF, body)))
        if i % 2 == 0:
            schedule.append((at + 5.0, encode_frame(MsgType.GET_STATUS, (5 + 2 * i) & 0xFF)))
    _, driven = avr_latencies(schedule, workdir)
    polls = [
        latency for latency, (_, wire) in zip(driven, schedule, strict=True) if wire[1] == MsgType.GET_STATUS
    ]
    command_time = (sum(driven) - sum(polls)) / commands  # s of link per command, wire both ways included
    poll_time = sum(polls) / len(polls)
    busy = 100 * command_time + 50 * poll_time  # share of each second the link is in a request at 100 Hz
    return {
        "set_motion_to_ack": percentiles(motion),
        "set_targets_to_ack": percentiles(targets),
        "stop_and_wait_ceiling_commands_per_s": 1.0 / float(np.median(motion)),
        "at_100_hz_with_status_every_20_ms": {
            "request_to_reply": percentiles(driven),
            "set_motion_mean_ms": 1000 * command_time,
            "get_status_mean_ms": 1000 * poll_time,
            "link_busy_share": busy,
            # the command rate that would fill the link, status polls at 50 Hz still served
            "commands_per_s_fitting_with_status_polls": (1.0 - 50 * poll_time) / command_time,
        },
        "acks": len(motion),
        "isr_mean_cycles": run.isr_mean_cycles,
        "isr_max_cycles": run.isr_max_cycles,
        "isr_cpu_share": run.isr_busy,
        "set_targets_run_isr_mean_cycles": fixed_run.isr_mean_cycles,
        "set_targets_run_isr_max_cycles": fixed_run.isr_max_cycles,
        "tick_cycles": 16_000_000 // 10_000,
    }


def node_figures(commands: int, seconds: float) -> dict:
    """The driver process against the emulator: publish → device target latency, and the sustained rate."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState
    from rclpy.executors import SingleThreadedExecutor

    from wrist_interfaces.msg import TendonCommand

    domain = random.randrange(40, 100)
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    executable = ROOT / "ros_ws" / "install" / "wrist_driver" / "lib" / "wrist_driver" / "driver_node"
    emulator = DeviceEmulator(seed=3).start()
    process = subprocess.Popen(
        [str(executable), "--ros-args", "-p", f"port:={emulator.port}"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node("bench_driver_probe", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    diagnostics: list = []
    node.create_subscription(DiagnosticArray, "/diagnostics", diagnostics.append, 10)
    publisher = node.create_publisher(TendonCommand, "/wrist/tendon_command", 10)

    def spin_until(predicate, timeout: float, what: str) -> None:
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                raise RuntimeError(f"bench: timed out waiting for {what}")
            executor.spin_once(timeout_sec=0.001)

    def transition(transition_id: int) -> None:
        client = node.create_client(ChangeState, "/wrist_driver/change_state")
        spin_until(client.service_is_ready, 30.0, "the driver's change_state service")
        request = ChangeState.Request()
        request.transition.id = transition_id
        future = client.call_async(request)
        spin_until(future.done, 30.0, "a lifecycle transition")
        if not future.result().success:
            raise RuntimeError(f"bench: lifecycle transition {transition_id} failed")

    def command(length_m: float) -> TendonCommand:
        message = TendonCommand(
            names=["tendon_1", "tendon_2", "tendon_4", "tendon_5"], tensions=[2.0] * 4, lengths=[length_m] * 4
        )
        message.header.stamp = node.get_clock().now().to_msg()
        return message

    def counter(key: str) -> int | None:
        for array in reversed(diagnostics):
            for status in array.status:
                if status.name.startswith("wrist_driver"):
                    return int({kv.key: kv.value for kv in status.values}.get(key, "0"))
        return None

    def targets_sent() -> int | None:
        return counter("targets_sent")

    try:
        transition(Transition.TRANSITION_CONFIGURE)
        transition(Transition.TRANSITION_ACTIVATE)
        spin_until(lambda: publisher.get_subscription_count() > 0, 30.0, "the driver's subscription")

        def stroke(i: int) -> float:
            """A new target every time: 0.1 mm steps of tendon, 5 mm in and back out, never a jump (a
            sawtooth's 4.9 mm return within a few ms would be a command the rate limit holds back)."""
            k = i % 98
            return 0.1 - 0.0001 * (
                1 + (k if k <= 49 else 98 - k)
            )  # 0.1 .. 5.0 mm in, no value twice in a row

        latencies = []
        for i in range(commands):
            length = stroke(i)
            before = emulator.targets[0]
            started = time.perf_counter()
            publisher.publish(command(length))
            spin_until(lambda b=before: emulator.targets[0] != b, 5.0, "the command at the device")
            latencies.append(time.perf_counter() - started)
            executor.spin_once(timeout_sec=0.005)  # pace at up to ~200 Hz so each command is sent alone
        diagnostics.clear()
        spin_until(lambda: targets_sent() is not None, 10.0, "diagnostics")
        first, first_received = targets_sent(), counter("commands_received")
        first_holds = counter("command_watchdog_holds")
        published = 0
        started = time.perf_counter()
        while time.perf_counter() - started < seconds:
            publisher.publish(command(stroke(published)))
            published += 1
            executor.spin_once(timeout_sec=0.0)
        elapsed = time.perf_counter() - started
        diagnostics.clear()
        spin_until(lambda: targets_sent() is not None, 10.0, "diagnostics")
        # The command watchdog holds the motors 0.1 s after the last command: its SET_MOTION is not one of ours.
        holds = counter("command_watchdog_holds") - first_holds
        delivered = targets_sent() - first - holds
        received = counter("commands_received") - first_received
        return {
            "command_to_device": percentiles(latencies),
            "published_per_s": published / elapsed,
            "received_commands_per_s": received / elapsed,
            "delivered_set_motion_per_s": delivered / elapsed,
            "rate_limited": counter("commands_rate_limited"),
            "refused": counter("commands_refused"),
        }
    finally:
        process.send_signal(2)
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
        emulator.stop()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--commands", type=int, default=2000, help="requests per latency measurement")
    parser.add_argument("--seconds", type=float, default=3.0, help="duration of each sustained-rate run (s)")
    parser.add_argument("--no-ros", action="store_true", help="skip the driver-node measurements")
    args = parser.parse_args()

    results: dict = {"machine": f"{os.cpu_count()} cores, shared", "commands": args.commands}
    with DeviceEmulator(seed=1) as emulator:
        results["emulator"] = link_figures(emulator.port, args.commands, args.seconds)
    with DeviceEmulator(seed=2) as emulator:
        emulator.faults = Faults(drop_probability=0.05)
        results["emulator_5pct_dropped_replies"] = link_figures(emulator.port, args.commands, args.seconds)
    firmware = HostFirmware(Path("/tmp") / f"bench_wrist_fw_host_{os.getpid()}")
    try:
        results["firmware_core_host"] = link_figures(firmware.port, args.commands, args.seconds)
    finally:
        firmware.stop()
    avr = avr_figures(min(args.commands, 400), Path(tempfile.mkdtemp(prefix="bench_driver_avr_")))
    if avr is not None:
        results["simulated_mega"] = avr
    if not args.no_ros:
        results["driver_node_emulator"] = node_figures(min(args.commands, 300), args.seconds)

    print(
        f"{'device':34} {'median ms':>10} {'p95 ms':>8} {'p99 ms':>8} {'max ms':>8} {'cmd/s':>9} {'retries':>8}"
    )
    for key in ("emulator", "emulator_5pct_dropped_replies", "firmware_core_host"):
        figures = results[key]
        lat = figures["set_motion_to_ack"]
        print(
            f"{key:34} {lat['median_ms']:10.3f} {lat['p95_ms']:8.3f} {lat['p99_ms']:8.3f} {lat['max_ms']:8.2f} "
            f"{figures['sustained_commands_per_s']:9.0f} {figures['retries']:8d}"
        )
    if "simulated_mega" in results:
        avr = results["simulated_mega"]
        lat = avr["set_motion_to_ack"]
        print(
            f"{'simulated Mega (simavr, 115200 Bd)':34} {lat['median_ms']:10.3f} {lat['p95_ms']:8.3f} "
            f"{lat['p99_ms']:8.3f} {lat['max_ms']:8.2f} {avr['stop_and_wait_ceiling_commands_per_s']:9.0f}"
            f"   (ceiling 1/median; step ISR mean {avr['isr_mean_cycles']:.0f}, max {avr['isr_max_cycles']} of "
            f"{avr['tick_cycles']} cycles, {100 * avr['isr_cpu_share']:.1f} % CPU)"
        )
        lat = avr["set_targets_to_ack"]
        print(
            f"{'  the same with SET_TARGETS':34} {lat['median_ms']:10.3f} {lat['p95_ms']:8.3f} "
            f"{lat['p99_ms']:8.3f} {lat['max_ms']:8.2f} {1.0 / (lat['median_ms'] / 1000):9.0f}"
            f"   (step ISR mean {avr['set_targets_run_isr_mean_cycles']:.0f}, "
            f"max {avr['set_targets_run_isr_max_cycles']} cycles)"
        )
        driven = avr["at_100_hz_with_status_every_20_ms"]
        lat = driven["request_to_reply"]
        print(
            f"{'  100 Hz SET_MOTION + 50 Hz STATUS':34} {lat['median_ms']:10.3f} {lat['p95_ms']:8.3f} "
            f"{lat['p99_ms']:8.3f} {lat['max_ms']:8.2f} {driven['commands_per_s_fitting_with_status_polls']:9.0f}"
            f"   (link busy {100 * driven['link_busy_share']:.0f} % at 100 Hz; cmd/s: where it would be full)"
        )
    if "driver_node_emulator" in results:
        node = results["driver_node_emulator"]
        lat = node["command_to_device"]
        print(
            f"{'driver_node (topic -> device)':34} {lat['median_ms']:10.3f} {lat['p95_ms']:8.3f} "
            f"{lat['p99_ms']:8.3f} {lat['max_ms']:8.2f} {node['delivered_set_motion_per_s']:9.0f}"
            f"   (published {node['published_per_s']:.0f}/s, node received {node['received_commands_per_s']:.0f}/s; "
            f"rate-limited {node['rate_limited']}, refused {node['refused']})"
        )
    out = ROOT / "results" / "bench" / "driver.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
