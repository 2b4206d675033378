"""controller_node over DDS: feedback and a reference in, tendon commands and state out; bad input refused."""

from __future__ import annotations

import itertools
import math

import numpy as np
from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticArray
from harness import wait_until
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from wrist_interfaces.msg import ControllerState, StateEstimate, TendonCommand

JOINTS = ["wrist_flexion", "wrist_deviation"]


def _joint_state(probe, flexion=0.0, deviation=0.0):
    message = JointState(name=JOINTS, position=[flexion, deviation], velocity=[0.0, 0.0])
    message.header.stamp = probe.node.get_clock().now().to_msg()
    return message


def _reference(positions, duration=1.0, names=JOINTS):
    point = JointTrajectoryPoint(positions=positions, time_from_start=Duration(sec=int(duration)))
    start = JointTrajectoryPoint(positions=[0.0, 0.0], time_from_start=Duration(sec=0))
    return JointTrajectory(joint_names=names, points=[start, point])


def _feed(probe, publisher, collector, what, count=1, predicate=None, timeout=20.0):
    def fed():
        publisher.publish(_joint_state(probe))
        return (
            collector.wait_for(count, timeout=0.05, predicate=predicate)
            if _has(collector, count, predicate)
            else []
        )

    return wait_until(fed, timeout, what, interval=0.02)


def _has(collector, count, predicate):
    return len([m for m in collector.snapshot() if predicate is None or predicate(m)]) >= count


def _diagnostic_value(array, key):
    for status in array.status:
        for value in status.values:
            if value.key == key:
                return value.value
    return None


def test_commands_the_four_motor_tendons_within_bounds(launch_node, ros_node):
    launch_node("wrist_control", "controller_node")
    commands = ros_node.collect(TendonCommand, "/wrist/tendon_command")
    states = ros_node.collect(ControllerState, "/wrist/controller_state")
    feedback = ros_node.publisher(JointState, "/wrist/joint_states")
    ros_node.wait_for_subscribers(feedback, timeout=30.0)
    _feed(ros_node, feedback, commands, "a tendon command")
    command = commands.snapshot()[-1]
    assert command.names == ["tendon_1", "tendon_2", "tendon_4", "tendon_5"]
    assert all(2.0 - 1e-9 <= t <= 40.0 + 1e-9 for t in command.tensions)
    assert all(math.isfinite(length) and 0.05 < length < 0.15 for length in command.lengths)
    _feed(ros_node, feedback, states, "a controller state")
    assert states.snapshot()[-1].mode == "computed_torque"


def test_flexion_reference_pulls_the_flexion_tendons(launch_node, ros_node):
    launch_node("wrist_control", "controller_node")
    commands = ros_node.collect(TendonCommand, "/wrist/tendon_command")
    feedback = ros_node.publisher(JointState, "/wrist/joint_states")
    reference = ros_node.publisher(JointTrajectory, "/wrist/reference")
    ros_node.wait_for_subscribers(feedback, timeout=30.0)
    ros_node.wait_for_subscribers(reference, timeout=30.0)
    reference.publish(_reference([0.6, 0.0], duration=1.0))

    def pulls_flexion(command):
        tension = dict(zip(command.names, command.tensions, strict=True))
        return (
            tension["tendon_2"] > tension["tendon_1"] + 3.0
            and tension["tendon_5"] > tension["tendon_4"] + 3.0
        )

    _feed(ros_node, feedback, commands, "flexion tendons pulled harder", predicate=pulls_flexion)


def test_bad_reference_is_refused_and_counted(launch_node, ros_node):
    process = launch_node("wrist_control", "controller_node")
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    reference = ros_node.publisher(JointTrajectory, "/wrist/reference")
    ros_node.wait_for_subscribers(reference, timeout=30.0)
    reference.publish(_reference([1.5, 0.0]))  # 86°: beyond the ±50° range
    reference.publish(_reference([0.1], names=["wrist_flexion"]))  # a joint missing
    diagnostics.wait_for(predicate=lambda a: _diagnostic_value(a, "references_refused") == "2", timeout=20.0)
    assert process.alive
    log = process.log()
    assert "beyond the wrist's ±50° range" in log and "joint_names must hold" in log


def test_hold_service_answers(launch_node, ros_node):
    launch_node("wrist_control", "controller_node")
    response = ros_node.call(SetBool, "/wrist_controller/hold", SetBool.Request(data=True), timeout=30.0)
    assert response.success and response.message == "nothing to hold yet"


def test_bad_runtime_parameters_are_refused_with_a_reason(launch_node, ros_node):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    process = launch_node("wrist_control", "controller_node")
    request = SetParameters.Request(
        parameters=[
            Parameter(
                name="mode", value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="lqr")
            ),
            Parameter(
                name="kp",
                value=ParameterValue(
                    type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=[1.0, -5.0]
                ),
            ),
        ]
    )
    response = ros_node.call(SetParameters, "/wrist_controller/set_parameters", request, timeout=30.0)
    reasons = [result.reason for result in response.results]
    assert not any(result.successful for result in response.results)
    assert "mode must be one of ['computed_torque', 'pid'], got 'lqr'" in reasons[0]
    assert reasons[1].startswith("kp[1] must be in [0, 1e+06]")
    assert process.alive


def test_a_burst_of_references_is_counted_one_by_one(launch_node, ros_node):
    """200 references at once (a flood): every one is accepted and all but the last counted as superseded;
    none disappears uncounted in the subscription's queue."""
    process = launch_node("wrist_control", "controller_node")
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    reference = ros_node.publisher(JointTrajectory, "/wrist/reference", qos=300)  # the burst is all sent
    ros_node.wait_for_subscribers(reference, timeout=30.0)
    for k in range(200):
        reference.publish(_reference([0.001 * k, 0.0], duration=5.0))

    def counted(array):
        accepted = _diagnostic_value(array, "references_accepted")
        lost = _diagnostic_value(array, "references_lost")
        return accepted is not None and int(accepted) + int(lost) == 200

    try:
        array = diagnostics.wait_for(predicate=counted, timeout=30.0)[-1]
    except AssertionError as error:
        last = diagnostics.snapshot()[-1] if diagnostics.snapshot() else None
        keys = ("references_accepted", "references_superseded", "references_lost")
        raise AssertionError(
            f"{error}; last counts: {[(k, _diagnostic_value(last, k)) for k in keys]}"
        ) from None
    assert (
        int(_diagnostic_value(array, "references_superseded"))
        == int(_diagnostic_value(array, "references_accepted")) - 1
    )
    assert process.alive


def test_the_adaptation_estimate_is_published(launch_node, ros_node):
    from wrist_interfaces.msg import ModelEstimate

    launch_node("wrist_control", "controller_node")
    estimates = ros_node.collect(ModelEstimate, "/wrist_controller/model_estimate")
    estimate = estimates.wait_for(1, timeout=30.0)[-1]
    assert estimate.active and estimate.spring_rate_scale == 1.0 and estimate.payload_mass == 0.0
    assert estimate.samples == 0 and estimate.covariance[0] > 0.0  # the prior, before any hold


def test_a_backward_jump_of_sim_time_drops_the_reference(launch_node, ros_node):
    """Sim time restarted (the sim relaunched): a reference stamped in the old time must not replay itself;
    the controller drops it with its integrals and holds the next measured pose."""
    from rosgraph_msgs.msg import Clock

    process = launch_node("wrist_control", "controller_node", parameters={"use_sim_time": True})
    clock = ros_node.publisher(Clock, "/clock")
    states = ros_node.collect(ControllerState, "/wrist/controller_state")
    feedback = ros_node.publisher(JointState, "/wrist/joint_states")
    reference = ros_node.publisher(JointTrajectory, "/wrist/reference")
    for publisher in (clock, feedback, reference):
        ros_node.wait_for_subscribers(publisher, timeout=30.0)

    def at(seconds: float) -> None:
        message = Clock()
        message.clock.sec, message.clock.nanosec = int(seconds), round((seconds % 1.0) * 1e9)
        clock.publish(message)
        state = JointState(name=JOINTS, position=[0.0, 0.0], velocity=[0.0, 0.0])
        state.header.stamp = message.clock
        feedback.publish(state)

    t = 100.0
    at(t)
    later = _reference([0.5, 0.0], duration=30.0)
    later.header.stamp.sec = 100  # a 30 s move from t = 100 s
    reference.publish(later)

    def moving() -> bool:
        nonlocal t
        t += 0.01
        at(t)
        return any(s.desired_positions and s.desired_positions[0] > 0.001 for s in states.snapshot())

    wait_until(moving, 30.0, "the desired flexion to move along the reference", interval=0.01)
    assert "jumped" not in process.log()
    t = 5.0  # the sim restarted

    def restarted() -> bool:
        nonlocal t
        t += 0.01
        at(t)
        recent = [s for s in states.snapshot() if s.header.stamp.sec < 50 and s.desired_positions]
        return bool(recent) and abs(recent[-1].desired_positions[0]) < 1e-9

    wait_until(restarted, 30.0, "the desired flexion back at the held pose after the jump", interval=0.01)
    assert "the clock jumped by -" in process.log() and process.alive


def test_a_combination_of_parameters_that_cannot_work_is_refused_and_nothing_changes(launch_node, ros_node):
    """Issue 11: min_tension 50 N (in range alone, above max_tension 40 N) raised inside the callback and
    killed the controller, and its own copy kept 50 while ROS kept 2. Now it is refused with the reason."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, SetParameters

    process = launch_node("wrist_control", "controller_node")
    value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=50.0)
    request = SetParameters.Request(parameters=[Parameter(name="min_tension", value=value)])
    response = ros_node.call(SetParameters, "/wrist_controller/set_parameters", request, timeout=30.0)
    assert not response.results[0].successful
    assert "min_tension (50.0 N) must be below max_tension (40.0 N)" in response.results[0].reason
    kept = ros_node.call(GetParameters, "/wrist_controller/get_parameters",
                         GetParameters.Request(names=["min_tension"]), timeout=30.0)  # fmt: skip
    assert kept.values[0].double_value == 2.0
    commands = ros_node.collect(TendonCommand, "/wrist/tendon_command")
    feedback = ros_node.publisher(JointState, "/wrist/joint_states")
    ros_node.wait_for_subscribers(feedback, timeout=30.0)
    _feed(ros_node, feedback, commands, "a tendon command after the refusal")
    assert min(commands.snapshot()[-1].tensions) >= 2.0 - 1e-9 and process.alive


def test_a_stopped_clock_shows_as_an_error_on_diagnostics(launch_node, ros_node):
    """Issue 13: diagnostics on sim time went silent with /clock. On the steady clock (2 Hz) they go on, and half
    a second without a control step is an ERROR: it shows within 1 s of /clock stopping."""
    from diagnostic_msgs.msg import DiagnosticStatus
    from rosgraph_msgs.msg import Clock

    launch_node("wrist_control", "controller_node", parameters={"use_sim_time": True})
    clock = ros_node.publisher(Clock, "/clock")
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    ros_node.wait_for_subscribers(clock, timeout=30.0)
    ticks = ros_node.collect(ControllerState, "/wrist/controller_state")
    t = 1.0

    def ticking() -> bool:
        nonlocal t
        t += 0.01
        message = Clock()
        message.clock.sec, message.clock.nanosec = int(t), round((t % 1.0) * 1e9)
        clock.publish(message)
        return len(ticks.snapshot()) >= 5

    wait_until(ticking, 30.0, "control steps on sim time", interval=0.01)

    def stalled(array) -> bool:
        return any(
            s.name.startswith("wrist_controller")
            and s.level == DiagnosticStatus.ERROR
            and "no control step" in s.message
            for s in array.status
        )

    diagnostics.wait_for(predicate=stalled, timeout=10.0)  # /clock stopped: within 1 s of the steady clock


def test_a_one_point_trajectory_is_a_move_not_a_jump(launch_node, ros_node):
    """Issue 12: one point, 20° of flexion at time_from_start 2 s, made the desired angle jump there at once.
    As joint_trajectory_controller does, the move now starts from the current state (the held measured pose,
    0) and reaches the point over its 2 s: the desired angle never changes faster than the cubic to it."""
    from rcl_interfaces.srv import GetParameters

    process = launch_node("wrist_control", "controller_node")
    states = ros_node.collect(ControllerState, "/wrist/controller_state", qos=1000)
    feedback = ros_node.publisher(JointState, "/wrist/joint_states")
    reference = ros_node.publisher(JointTrajectory, "/wrist/reference")
    ros_node.wait_for_subscribers(feedback, timeout=30.0)
    ros_node.wait_for_subscribers(reference, timeout=30.0)
    _feed(ros_node, feedback, states, "the first measured pose held", predicate=lambda s: s.desired_positions)
    target, duration = math.radians(20.0), 2.0
    point = JointTrajectoryPoint(positions=[target, 0.0], time_from_start=Duration(sec=int(duration)))
    reference.publish(JointTrajectory(joint_names=JOINTS, points=[point]))  # stamp zero: from now

    def arrived(state):
        return state.desired_positions and abs(state.desired_positions[0] - target) < 1e-9

    _feed(ros_node, feedback, states, "the desired flexion at 20°", predicate=arrived)
    followed = [s for s in states.snapshot() if s.desired_positions]
    followed = followed[: next(i for i, s in enumerate(followed) if arrived(s)) + 1]
    assert followed[0].desired_positions[0] == 0.0  # the pose held before the trajectory
    # From rest to rest over T, a cubic's rate peaks at 3Δ/(2T) (0.26 rad/s); the jump the governor made of
    # the old reference ran at its max_rate (1 rad/s). Between two states stamped dt apart, then, at most:
    peak_rate = 3.0 * target / (2.0 * duration)
    for before, after in itertools.pairwise(followed):
        dt = (after.header.stamp.sec - before.header.stamp.sec) + 1e-9 * (
            after.header.stamp.nanosec - before.header.stamp.nanosec
        )
        change = abs(after.desired_positions[0] - before.desired_positions[0])
        # (+1 µs: the node's times are float seconds since the epoch, 0.24 µs apart)
        assert change <= peak_rate * (dt + 1e-6), f"desired flexion moved {change:.6f} rad in {dt:.4f} s"
    assert any(0.0 < s.desired_positions[0] < target for s in followed)  # it moved, in between
    request = GetParameters.Request(names=["max_tension"])
    max_tension = ros_node.call(GetParameters, "/wrist_controller/get_parameters", request, timeout=30.0)
    max_tension = max_tension.values[0].double_value
    tensions = [t for s in followed for t in s.tensions]
    assert tensions and max(tensions) < max_tension and process.alive


def test_a_namespace_moves_the_whole_controller(launch_node, ros_node):
    """Every name is relative: under __ns:=/left the controller reads /left/wrist/joint_states, publishes
    /left/wrist/controller_state and /left/diagnostics, and says so when it starts."""
    process = launch_node("wrist_control", "controller_node", remappings={"__ns": "/left"})
    states = ros_node.collect(ControllerState, "/left/wrist/controller_state")
    diagnostics = ros_node.collect(DiagnosticArray, "/left/diagnostics")
    feedback = ros_node.publisher(JointState, "/left/wrist/joint_states")
    ros_node.wait_for_subscribers(feedback, timeout=30.0)
    _feed(ros_node, feedback, states, "a state with the namespaced feedback",
          predicate=lambda s: list(s.measured_positions) == [0.0, 0.0])  # fmt: skip
    diagnostics.wait_for(1, timeout=10.0)
    assert "waiting for /left/wrist/joint_states" in process.log() and process.alive


def test_a_driver_that_goes_silent_is_an_error_and_the_controller_holds(launch_node, ros_node):
    """Issue 13: a dead driver left the controller reporting `controlling`. Without /wrist/motor_state for
    actuation_timeout (0.25 s) the loop is open: mode hold, and an ERROR on /diagnostics naming why."""
    from diagnostic_msgs.msg import DiagnosticStatus

    launch_node("wrist_control", "controller_node")
    states = ros_node.collect(ControllerState, "/wrist/controller_state")
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    feedback = ros_node.publisher(JointState, "/wrist/joint_states")
    motors = ros_node.publisher(JointState, "/wrist/motor_state")
    ros_node.wait_for_subscribers(feedback, timeout=30.0)
    ros_node.wait_for_subscribers(motors, timeout=30.0)
    motor_state = JointState(name=["motor_1", "motor_2", "motor_3", "motor_4"], position=[0.0] * 4)

    def commanding():
        motor_state.header.stamp = ros_node.node.get_clock().now().to_msg()
        motors.publish(motor_state)
        feedback.publish(_joint_state(ros_node))
        recent = states.snapshot()[-5:]
        return len(recent) == 5 and all(s.mode == "computed_torque" for s in recent)

    wait_until(commanding, 30.0, "the controller commanding with motor states coming", interval=0.02)

    def open_loop(array) -> bool:
        feedback.publish(_joint_state(ros_node))  # the tracker still sees the wrist; the driver is gone
        return any(
            s.name.startswith("wrist_controller")
            and s.level == DiagnosticStatus.ERROR
            and "no motor state" in s.message
            for s in array.status
        )

    diagnostics.wait_for(predicate=open_loop, timeout=10.0)
    assert states.snapshot()[-1].mode == "hold"


def test_the_state_says_the_mode_it_is_really_in_from_the_start(launch_node, ros_node):
    """Issue 12: the state was not published until feedback came, and said computed_torque while held. It goes
    out at every tick from the start: disabled (no joint state yet), the law, hold after ~/hold, the law again."""
    launch_node("wrist_control", "controller_node")
    states = ros_node.collect(ControllerState, "/wrist/controller_state")
    states.wait_for(3, timeout=30.0)
    assert {s.mode for s in states.snapshot()} == {"disabled"}
    assert all(not s.tensions for s in states.snapshot())  # and nothing commanded
    feedback = ros_node.publisher(JointState, "/wrist/joint_states")
    ros_node.wait_for_subscribers(feedback, timeout=30.0)
    _feed(ros_node, feedback, states, "the law commanding", predicate=lambda s: s.mode == "computed_torque")
    ros_node.call(SetBool, "/wrist_controller/hold", SetBool.Request(data=True), timeout=30.0)
    _feed(ros_node, feedback, states, "the state saying hold", predicate=lambda s: s.mode == "hold")
    ros_node.call(SetBool, "/wrist_controller/hold", SetBool.Request(data=False), timeout=30.0)

    def following_again():
        feedback.publish(_joint_state(ros_node))
        recent = states.snapshot()[-5:]
        return len(recent) == 5 and all(s.mode == "computed_torque" for s in recent)

    wait_until(following_again, 20.0, "the law again after the hold is released", interval=0.02)


def test_an_infeasible_reference_is_made_a_feasible_motion_within_the_range(launch_node, ros_node):
    """Issue 13, finding 4: references were checked at their points only. A point velocity of 1e6 rad/s put the
    desired flexion at 8,480,541°, and 0 -> 50° in 10 ms peaked the wrist at 53.98°. The governor now makes any
    reference the fastest motion within max_rate and max_acceleration, and never beyond the ±50° range."""
    process = launch_node("wrist_control", "controller_node")
    states = ros_node.collect(ControllerState, "/wrist/controller_state", qos=1000)
    feedback = ros_node.publisher(JointState, "/wrist/joint_states")
    reference = ros_node.publisher(JointTrajectory, "/wrist/reference")
    ros_node.wait_for_subscribers(feedback, timeout=30.0)
    ros_node.wait_for_subscribers(reference, timeout=30.0)
    _feed(ros_node, feedback, states, "the first measured pose held", predicate=lambda s: s.desired_positions)
    limit = math.radians(50.0)
    points = [
        JointTrajectoryPoint(
            positions=[0.0, 0.0], velocities=[1e6, 0.0], time_from_start=Duration(nanosec=0)
        ),
        JointTrajectoryPoint(
            positions=[limit, 0.0], velocities=[0.0, 0.0], time_from_start=Duration(nanosec=10_000_000)
        ),  # 10 ms
    ]
    reference.publish(JointTrajectory(joint_names=JOINTS, points=points))
    seen = len(states.snapshot())

    def arrived():
        feedback.publish(_joint_state(ros_node))
        recent = [s for s in states.snapshot()[seen:] if s.desired_positions]
        return recent if recent and abs(recent[-1].desired_positions[0] - limit) < 1e-6 else None

    moved = wait_until(arrived, 30.0, "the desired flexion at the reference's 50°", interval=0.01)
    desired = np.array([s.desired_positions[0] for s in moved])
    rates = np.array([s.desired_velocities[0] for s in moved])
    assert np.all(np.abs(desired) <= limit + 1e-9), (
        f"desired flexion peaked at {np.degrees(desired.max()):.2f}°"
    )
    assert np.all(np.abs(rates) <= 1.0 + 1e-9), f"desired rate peaked at {np.abs(rates).max():.3f} rad/s"
    assert process.alive


def test_bad_tendon_states_are_refused_and_counted_and_a_good_one_is_fused(launch_node, ros_node):
    process = launch_node("wrist_control", "controller_node")
    diagnostics = ros_node.collect(DiagnosticArray, "/diagnostics")
    tendons = ros_node.publisher(JointState, "/wrist/tendon_state")
    ros_node.wait_for_subscribers(tendons, timeout=30.0)
    names = ["tendon_1", "tendon_2", "tendon_4", "tendon_5"]

    def tendon_state(names=names, position=(0.0, 0.0, 0.0, 0.0), stamped=True):
        message = JointState(name=list(names), position=list(position))
        if stamped:
            message.header.stamp = ros_node.node.get_clock().now().to_msg()
        return message

    tendons.publish(tendon_state(names=["motor_1", "motor_2", "motor_3", "motor_4"]))
    tendons.publish(tendon_state(position=(0.0, math.nan, 0.0, 0.0)))
    tendons.publish(tendon_state(position=(0.0, 0.0)))
    tendons.publish(tendon_state(stamped=False))
    diagnostics.wait_for(
        predicate=lambda a: _diagnostic_value(a, "tendon_states_refused") == "4", timeout=20.0
    )
    assert process.alive
    log = process.log()
    assert "/wrist/tendon_state: need tendons ['tendon_1', 'tendon_2', 'tendon_4', 'tendon_5']" in log
    assert "positions must be finite" in log and "one value per name" in log and "stamp must be set" in log
    # A good one is taken: with the camera's joint states and a command to linearise at, the estimate fuses it.
    feedback = ros_node.publisher(JointState, "/wrist/joint_states")
    estimates = ros_node.collect(StateEstimate, "/wrist/state_estimate")

    def fused():
        feedback.publish(_joint_state(ros_node))
        tendons.publish(tendon_state())
        return [e for e in estimates.snapshot() if e.source == "fused"]

    wait_until(fused, 30.0, "a fused state estimate", interval=0.05)
    assert process.alive
