"""The sim graph's /wrist/motor_state is in lockstep: one at every 10 ms tick, stamped t_k, holding the
emulated device's state at t_k.

Before, the driver polled STATUS on the wall clock every 20 ms and republished the newest reply on a
node-clock timer: motor states came every other tick at best, and which instant's positions each carried
depended on the machine's load. Now the driver polls on its node clock at every /clock (status_clock node,
status_period 0.01 in sim.yaml) and the rig waits for each motor state before it steps on. The test pauses
the rig (~/pause) while the wrist moves: paused at a tick t_k, the rig still holds the emulated device at
t_k, its /diagnostics show the device's step counts and rates, and the motor state stamped t_k must say
exactly those.
"""

from __future__ import annotations

import itertools
import json
import math

import pytest
from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticArray
from harness import INSTALL, wait_until
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from wrist_model.description import WristDescription

RUNNER = INSTALL / "wrist_bringup/lib/wrist_bringup/graph_runner"
TICK_NS = 10_000_000  # control_period = clock_period = the driver's status_period in the sim graph


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


@pytest.mark.timeout(600)
def test_in_the_sim_graph_a_motor_state_at_every_tick_holds_the_emulated_device_state_then(
    launcher, ros_node, tmp_path
):
    graph = launcher.command([str(RUNNER), "sim", f"port:={tmp_path / 'ttyWRIST'}"], "graph")
    motors = ros_node.collect(JointState, "/wrist/motor_state", qos=1000)
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics", qos=100)
    steps_per_radian = WristDescription.load().microsteps_per_rev / (2 * math.pi)

    def alive_and(predicate):
        assert graph.alive, f"the graph stopped:\n{graph.log()[-3000:]}"
        return predicate()

    wait_until(lambda: alive_and(lambda: len(motors.snapshot()) >= 5), 240.0, "the driver's motor states")

    def rig() -> dict[str, str]:
        statuses = [s for m in diagnostics.snapshot() for s in m.status if s.name == "wrist_sim: rig"]
        return {kv.key: kv.value for kv in statuses[-1].values} if statuses else {}

    def pause(on: bool) -> str:
        response = ros_node.call(SetBool, "/wrist_sim/pause", SetBool.Request(data=on), timeout=30.0)
        assert response.success, response.message
        return response.message

    # 0.5 rad of flexion over 1.5 s, from now (the newest motor state's stamp is the rig's time, or just
    # behind it): the motors turn all along, at up to some rad/s.
    reference = ros_node.publisher(JointTrajectory, "/wrist/reference")
    ros_node.wait_for_subscribers(reference, timeout=30.0)
    message = JointTrajectory(joint_names=["wrist_flexion", "wrist_deviation"])
    message.points = [
        JointTrajectoryPoint(positions=[0.5, 0.0], time_from_start=Duration(sec=1, nanosec=500_000_000))
    ]
    message.header.stamp = motors.snapshot()[-1].header.stamp
    start_ns = _ns(message.header.stamp)
    reference.publish(message)

    samples = []  # (t_ns, device steps, device rates, the motor state's)
    while len(samples) < 6:
        paused = wait_until(
            lambda: alive_and(lambda: (m := pause(True)).startswith("paused at ") and m),
            60.0,
            "the rig paused",
        )
        seconds, nanoseconds = paused.removeprefix("paused at ").removesuffix(" s").split(".")
        t_ns = int(seconds) * 1_000_000_000 + int(nanoseconds)
        if t_ns % TICK_NS == 0:  # paused at a tick (not at the plant's 5 ms step between two)
            held = wait_until(
                lambda t_ns=t_ns: (
                    (values := rig()).get("phase") == "paused"
                    and values.get("sim_time_s") == f"{t_ns * 1e-9:.3f}"
                    and values
                ),
                30.0,
                "the rig's /diagnostics while paused",
                interval=0.05,
            )
            (state,) = wait_until(
                lambda t_ns=t_ns: [m for m in motors.snapshot() if _ns(m.header.stamp) == t_ns],
                10.0,
                f"the motor state stamped {t_ns * 1e-9:.3f} s",
            )
            samples.append((
                t_ns,
                json.loads(held["motor_steps"]),
                json.loads(held["motor_velocities_steps_s"]),
                [round(p * steps_per_radian) for p in state.position],
                [round(v * steps_per_radian) for v in state.velocity],
            ))  # fmt: skip
        pause(False)
        # On by some 0.2 s of sim time before the next pause.
        wait_until(
            lambda t_ns=t_ns: alive_and(lambda: _ns(motors.snapshot()[-1].header.stamp) > t_ns + 200_000_000),
            60.0,
            "the rig running on",
            interval=0.05,
        )
    for t_ns, steps, rates, positions, velocities in samples:
        assert (positions, velocities) == (steps, rates), (
            f"at {t_ns * 1e-9:.3f} s the motor state said steps {positions} at {velocities} steps/s, the "
            f"emulated device had {steps} at {rates} steps/s"
        )
    moving = [t for t, _, rates, _, _ in samples if any(rates) and t > start_ns]
    assert moving, f"no sample while the motors moved: {samples}"
    stamps = [_ns(m.header.stamp) for m in motors.snapshot()]
    gaps = sorted({b - a for a, b in itertools.pairwise(stamps)})
    assert gaps == [TICK_NS], (
        f"motor states {stamps[0] * 1e-9:.2f}..{stamps[-1] * 1e-9:.2f} s, intervals {gaps}"
    )
    assert all(t % TICK_NS == 0 for t in stamps)
    values = rig()
    assert values["motor_state_lockstep"] == "true"
    assert values["driver_timeouts"] == "0"  # every motor state came, none was given up on
    # The controller's estimator fuses at each tick the motor state of the /clock before it (the rig checks
    # ControllerState.motor_state_stamp at every tick; zero, with the estimator off, is not checked).
    assert values["motor_state_races"] == "0", "see the rig's log: lockstep: the controller's tick at ..."
