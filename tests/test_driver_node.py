"""Topic-level tests of wrist_driver's driver_node against the device emulator on a pty."""

from __future__ import annotations

import math
import os
import signal
import time

import numpy as np
import pytest
import yaml
from harness import wait_until

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from lifecycle_msgs.msg import Transition  # noqa: E402
from lifecycle_msgs.srv import ChangeState  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from wrist_driver.device_model import DeviceConfig  # noqa: E402
from wrist_driver.emulator import DeviceEmulator, Faults  # noqa: E402
from wrist_interfaces.msg import TendonCommand  # noqa: E402

NODE = "wrist_driver"
# The state each lifecycle transition reaches when it succeeds.
REACHES = {
    Transition.TRANSITION_CONFIGURE: "inactive",
    Transition.TRANSITION_ACTIVATE: "active",
    Transition.TRANSITION_DEACTIVATE: "inactive",
    Transition.TRANSITION_CLEANUP: "unconfigured",
    Transition.TRANSITION_UNCONFIGURED_SHUTDOWN: "finalized",
    Transition.TRANSITION_INACTIVE_SHUTDOWN: "finalized",
    Transition.TRANSITION_ACTIVE_SHUTDOWN: "finalized",
}
TENDONS = ["tendon_1", "tendon_2", "tendon_3", "tendon_4", "tendon_5"]
# The mapping these tests' arithmetic uses (6 mm spool, zero lengths 0.1 m at 2 N, inextensible), given as
# overrides: the driver's own defaults come from wrist_model's wrist.yaml (tests/test_description_agreement.py
# checks those). Its microsteps/rev is the description's, which the firmware's (DeviceConfig, config.h: 6400)
# must equal or the handshake fails.
TEST_MAPPING = {"spool_radius": 0.006, "zero_lengths": [0.1] * 4, "tendon_compliance": 0.0}
MICROSTEPS_PER_REV = DeviceConfig().microsteps_per_rev
STEPS_PER_METRE = MICROSTEPS_PER_REV / (2 * math.pi * 0.006)


@pytest.fixture
def emulator():
    with DeviceEmulator(seed=4) as device:
        yield device


class Driver:
    """The driver process, the probe's view of it, and helpers to steer it through its lifecycle; with a
    ``namespace`` ("/left") the driver runs under ``--ros-args -r __ns:=<namespace>`` and the probe looks
    there."""

    def __init__(self, launch_node, probe, port, namespace="", **parameters):
        self.probe = probe
        self.namespace = namespace
        self.diagnostics = probe.collect(DiagnosticArray, f"{namespace}/diagnostics")
        self.motor_state = probe.collect(JointState, f"{namespace}/wrist/motor_state")
        self.commands = probe.publisher(TendonCommand, f"{namespace}/wrist/tendon_command")
        # These tests send one-off commands and watch the motors get there: a command watchdog of 30 s (the
        # YAML's 0.1 s would hold them after 0.1 s); its own tests (test_driver_watchdog.py) use the YAML's.
        defaults = {"port": port, "reconnect_period": 0.1, "command_watchdog": 30.0, **TEST_MAPPING}
        where = {"remappings": {"__ns": namespace}} if namespace else {}
        self.process = launch_node(
            "wrist_driver", "driver_node", parameters={**defaults, **parameters}, **where
        )
        probe.wait_for_node(NODE, timeout=20.0, process=self.process)

    def transition(self, transition_id: int) -> bool:
        """Ask for a lifecycle transition; True if done. DDS loses a service request or its answer when it
        goes out while the two ends are still discovering each other (the client already sees the service,
        the service not yet the client: seen here on a loaded machine); then the state says whether it was
        done, and if not it is asked again."""
        request = ChangeState.Request()
        request.transition.id = transition_id
        deadline = time.monotonic() + 60.0
        while True:
            try:
                return self.probe.call(
                    ChangeState, f"{self.namespace}/{NODE}/change_state", request, timeout=5.0
                ).success
            except AssertionError:
                if not self.process.alive or time.monotonic() > deadline:
                    raise
                if lifecycle_state(self.probe, self.namespace) == REACHES.get(transition_id):
                    return True

    def activate(self) -> None:
        assert self.transition(Transition.TRANSITION_CONFIGURE), self.process.log()
        assert self.transition(Transition.TRANSITION_ACTIVATE), self.process.log()
        self.probe.wait_for_subscribers(self.commands, timeout=20.0)

    def send(self, lengths, tensions=None, names=None, age=0.0, length_rates=(), tension_rates=()) -> None:
        message = TendonCommand(
            names=list(names or TENDONS),
            lengths=[float(x) for x in lengths],
            tensions=[float(x) for x in (tensions if tensions is not None else [2.0] * len(lengths))],
            length_rates=[float(x) for x in length_rates],
            tension_rates=[float(x) for x in tension_rates],
        )
        stamp_ns = self.probe.node.get_clock().now().nanoseconds - int(age * 1e9)
        message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        self.commands.publish(message)

    def status(self) -> DiagnosticStatus | None:
        for array in reversed(self.diagnostics.snapshot()):
            for status in array.status:
                if status.name.startswith(NODE):
                    return status
        return None

    def value(self, key: str) -> str | None:
        status = self.status()
        return None if status is None else {kv.key: kv.value for kv in status.values}.get(key)

    def wait_for_level(self, level: bytes, timeout: float = 20.0) -> DiagnosticStatus:
        return wait_until(
            lambda: (s := self.status()) is not None and s.level == level and s,
            timeout,
            f"diagnostics {level}",
        )


@pytest.fixture
def driver(launch_node, ros_node, emulator):
    return Driver(launch_node, ros_node, emulator.port)


def expected_steps(lengths_by_motor):
    return [round((0.1 - length) * STEPS_PER_METRE) for length in lengths_by_motor]


def test_commands_reach_the_device_as_step_targets(driver, emulator):
    driver.activate()
    lengths = [0.097, 0.1015, 0.1, 0.1022, 0.0991]  # tendon_3 is not motor-driven
    driver.send(lengths)
    want = expected_steps([lengths[0], lengths[1], lengths[3], lengths[4]])
    wait_until(lambda: emulator.targets.tolist() == want, 10.0, f"device targets {want}")


def test_command_rates_move_the_targets_and_the_motors_hold_after_the_lead(driver, emulator):
    driver.activate()
    lengths = [0.099, 0.1, 0.1, 0.1, 0.1]
    rates = [-0.003, 0.0, 0.0, 0.0, 0.002]  # tendon_1 shortens (reeled in), tendon_5 lengthens (paid out)
    driver.send(lengths, length_rates=rates)
    wait_until(lambda: driver.value("motion_lead_ms") is not None, 10.0, "the firmware's motion lead")
    lead_ms = int(driver.value("motion_lead_ms"))
    assert lead_ms == 50
    steps = expected_steps([lengths[0], lengths[1], lengths[3], lengths[4]])
    velocities = [round(-rate * STEPS_PER_METRE * 1000) for rate in (rates[0], rates[1], rates[3], rates[4])]
    # The device moves each target along its velocity for the lead, then holds: where the motors come to rest.
    held = [s + int(v * lead_ms / 1_000_000) for s, v in zip(steps, velocities, strict=True)]
    wait_until(
        lambda: emulator.positions.tolist() == held and not emulator.moving,
        10.0,
        f"the motors holding at {held}",
    )
    assert held != steps  # the velocity did move them
    # /diagnostics come every 0.5 s: the motors may be at rest before one reports the command
    wait_until(lambda: driver.value("targets_sent") == "1", 10.0, "the command counted on /diagnostics")
    assert driver.value("commands_feedforward_limited") == "0"


def test_motor_state_reports_shaft_angles_of_the_device(driver, emulator):
    driver.activate()
    driver.send([0.095, 0.1, 0.1, 0.1, 0.1])
    want = expected_steps([0.095])[0] * 2 * math.pi / MICROSTEPS_PER_REV
    messages = driver.motor_state.wait_for(
        predicate=lambda m: abs(m.position[0] - want) < 1e-9 and m.velocity[0] == 0.0, timeout=10.0
    )
    assert list(messages[-1].name) == ["motor_1", "motor_2", "motor_3", "motor_4"]


def test_commands_while_inactive_are_refused_and_counted(driver, emulator):
    assert driver.transition(Transition.TRANSITION_CONFIGURE)
    driver.probe.wait_for_subscribers(driver.commands, timeout=20.0)
    driver.send([0.09] * 5)
    wait_until(lambda: driver.value("refused_inactive") == "1", 10.0, "one inactive refusal counted")
    assert not emulator.enabled


@pytest.mark.parametrize(
    ("command", "counter"),
    [
        ({"lengths": [0.1] * 5, "age": 5.0}, "refused_stale"),
        ({"lengths": [0.1, math.nan, 0.1, 0.1, 0.1]}, "refused_not_finite"),
        ({"lengths": [0.1] * 5, "tensions": [2.0] * 4}, "refused_size"),
        ({"lengths": [0.1, 0.1, 0.1, 0.1, 0.02]}, "refused_travel"),
        ({"lengths": [0.1] * 5, "tensions": [2.0, -1.0, 2.0, 2.0, 2.0]}, "refused_tension"),
        ({"lengths": [0.1] * 5, "length_rates": [0.0] * 3}, "refused_size"),
        ({"lengths": [0.1] * 5, "tension_rates": [0.0, 0.0, 0.0, 0.0, math.inf]}, "refused_not_finite"),
    ],
)
def test_a_bad_command_is_refused_counted_and_not_sent(driver, emulator, command, counter):
    driver.activate()
    driver.send(**command)
    wait_until(lambda: driver.value(counter) == "1", 10.0, f"{counter} == 1 in /diagnostics")
    assert driver.value("commands_accepted") == "0"
    assert driver.value("last_refusal")
    assert emulator.targets.tolist() == [0, 0, 0, 0]


def test_unplug_reports_error_then_recovers_and_motion_resumes(driver, emulator):
    driver.activate()
    driver.send([0.098] * 5)
    wait_until(lambda: emulator.targets[0] == expected_steps([0.098])[0], 10.0, "first motion")
    emulator.unplug()
    error = driver.wait_for_level(DiagnosticStatus.ERROR)
    assert "disconnected" in error.message
    emulator.replug(reset=False)  # the same boot (a reboot needs a re-zero: test_driver_identity.py)
    driver.wait_for_level(DiagnosticStatus.OK)
    want = expected_steps([0.102])[0]

    def resumed():
        driver.send([0.102] * 5)
        return emulator.targets[0] == want

    wait_until(resumed, 10.0, "motion resumed after replug", interval=0.05)
    assert emulator.enabled
    assert int(driver.value("disconnects")) == 1


def test_firmware_watchdog_stops_the_motors_when_the_host_goes_quiet(driver, emulator):
    driver.activate()
    wait_until(lambda: emulator.enabled, 10.0, "motors enabled")
    os.kill(driver.process.pid, signal.SIGSTOP)
    try:
        wait_until(lambda: emulator.watchdog_tripped, 5.0, "watchdog trip while the driver is stopped")
        assert not emulator.enabled
        assert not np.any(emulator.velocities)
    finally:
        os.kill(driver.process.pid, signal.SIGCONT)
    wait_until(lambda: driver.value("watchdog_trips") == "1", 10.0, "the trip counted in /diagnostics")


def test_deactivate_disables_the_motors(driver, emulator):
    driver.activate()
    wait_until(lambda: emulator.enabled, 10.0, "motors enabled")
    assert driver.transition(Transition.TRANSITION_DEACTIVATE)
    assert not emulator.enabled


def test_configure_without_a_device_fails_with_the_reason(launch_node, ros_node, tmp_path):
    missing = str(tmp_path / "no-such-device")
    driver = Driver(launch_node, ros_node, missing, handshake_timeout=0.5)
    assert not driver.transition(Transition.TRANSITION_CONFIGURE)
    status = driver.wait_for_level(DiagnosticStatus.ERROR)
    assert "no-such-device" in status.message


def test_autostart_configures_and_activates_by_itself(launch_node, ros_node, emulator):
    Driver(launch_node, ros_node, emulator.port, autostart=True)
    wait_until(lambda: emulator.enabled, 20.0, "motors enabled without a lifecycle call")


def set_parameter(probe, name, value):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    if isinstance(value, float):
        parameter_value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    else:
        parameter_value = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
    request = SetParameters.Request(parameters=[Parameter(name=name, value=parameter_value)])
    return probe.call(SetParameters, f"/{NODE}/set_parameters", request, timeout=20.0).results[0]


def test_a_configure_parameter_is_refused_while_configured(driver):
    assert driver.transition(Transition.TRANSITION_CONFIGURE)
    result = set_parameter(driver.probe, "spool_radius", 0.01)
    assert not result.successful
    assert "cleanup first" in result.reason


def test_an_inconsistent_mapping_parameter_is_refused_with_the_reason(driver):
    result = set_parameter(driver.probe, "travel_max", -20.0)
    assert not result.successful
    assert "travel_min" in result.reason


def test_a_runtime_parameter_is_accepted_while_active(driver):
    driver.activate()
    assert set_parameter(driver.probe, "command_timeout", 0.2).successful


def test_garbage_on_the_line_is_counted_and_commands_still_arrive(driver, emulator):
    driver.activate()
    emulator.faults = Faults(garbage_probability=0.5, corrupt_probability=0.1)
    want = expected_steps([0.097])[0]

    def arrived():
        driver.send([0.097] * 5)
        return emulator.targets[0] == want

    wait_until(arrived, 10.0, "command through the noise", interval=0.05)
    wait_until(lambda: int(driver.value("crc_errors_host") or 0) > 0, 10.0, "host CRC errors counted")


def test_zero_makes_the_current_position_the_zero(driver, emulator):
    from std_srvs.srv import Trigger

    driver.activate()
    driver.send([0.098] * 5)
    want = expected_steps([0.098])[0]
    wait_until(lambda: not emulator.moving and emulator.positions[0] == want, 10.0, "motion settled")
    response = driver.probe.call(Trigger, f"/{NODE}/zero", Trigger.Request(), timeout=20.0)
    assert response.success, response.message
    assert emulator.positions.tolist() == [0, 0, 0, 0]


def test_zero_is_refused_with_the_reason_while_unconfigured(driver):
    from std_srvs.srv import Trigger

    response = driver.probe.call(Trigger, f"/{NODE}/zero", Trigger.Request(), timeout=20.0)
    assert not response.success
    assert "unconfigured" in response.message


# -- robustness: invalid lifecycle requests, a lost device, shutdown, start-up logs, sim time ------------


def lifecycle_state(probe, namespace: str = "") -> str:
    """The driver's lifecycle state, asked again should the question or the answer be lost (see
    Driver.transition; asking is harmless)."""
    from lifecycle_msgs.srv import GetState

    for attempt in range(4):
        try:
            return probe.call(
                GetState, f"{namespace}/{NODE}/get_state", GetState.Request(), timeout=5.0
            ).current_state.label
        except AssertionError:
            if attempt == 3:
                raise
    raise AssertionError("unreachable")


@pytest.mark.parametrize(
    ("steps", "invalid", "state"),
    [
        (
            [Transition.TRANSITION_CONFIGURE, Transition.TRANSITION_ACTIVATE],
            Transition.TRANSITION_CLEANUP,
            "active",
        ),
        (
            [Transition.TRANSITION_CONFIGURE, Transition.TRANSITION_ACTIVATE],
            Transition.TRANSITION_ACTIVATE,
            "active",
        ),
        ([Transition.TRANSITION_UNCONFIGURED_SHUTDOWN], Transition.TRANSITION_CONFIGURE, "finalized"),
    ],
    ids=["cleanup-while-active", "activate-while-active", "configure-while-finalized"],
)
def test_an_invalid_lifecycle_request_is_refused_and_the_driver_lives_on(driver, steps, invalid, state):
    for step in steps:
        assert driver.transition(step), driver.process.log()
    assert not driver.transition(invalid)  # answered, not a crash
    assert driver.process.alive, driver.process.log()
    assert lifecycle_state(driver.probe) == state
    wait_until(
        lambda: f"is {state}" in driver.process.log() and "allowed" in driver.process.log(),
        10.0,
        "a log line naming the current state and the allowed transitions",
    )
    if state == "active":  # and it still serves valid requests
        assert driver.transition(Transition.TRANSITION_DEACTIVATE)


def stamp_seconds(array) -> float:
    return array.header.stamp.sec + array.header.stamp.nanosec * 1e-9


def test_diagnostics_keep_their_rate_while_the_device_is_gone_or_hung(launch_node, ros_node, emulator):
    period, handshake = 0.1, 1.5
    driver = Driver(
        launch_node, ros_node, emulator.port, diagnostics_period=period, handshake_timeout=handshake
    )
    driver.activate()
    wait_until(lambda: emulator.enabled, 10.0, "motors enabled")
    emulator.unplug()
    lost = driver.wait_for_level(DiagnosticStatus.ERROR)
    assert {kv.key: kv.value for kv in lost.values}["motors_enabled"] == "false"
    # The device comes back hung: every reconnect attempt now says HELLO for the whole handshake_timeout.
    emulator.faults = Faults(ignore_requests=True)
    start = ros_node.node.get_clock().now().nanoseconds * 1e-9
    frames = emulator.frames_received
    emulator.replug(reset=False)

    def window():
        stamps = [stamp_seconds(a) for a in driver.diagnostics.snapshot() if stamp_seconds(a) >= start]
        return stamps if stamps and stamps[-1] - start >= 2 * handshake else None

    stamps = wait_until(window, 20.0, f"{2 * handshake} s of /diagnostics after the replug")
    assert emulator.frames_received > frames + 10, "the driver was not handshaking meanwhile"
    gaps = np.diff([start, *stamps])
    assert gaps.max() < 4 * period, f"/diagnostics stalled for {gaps.max():.2f} s (period {period} s)"
    status = driver.status()
    assert status.level == DiagnosticStatus.ERROR
    assert driver.value("motors_enabled") == "false"
    emulator.faults = Faults()
    driver.wait_for_level(DiagnosticStatus.OK)
    wait_until(lambda: driver.value("motors_enabled") == "true", 10.0, "motors re-enabled")


def launcher_with_sigint_ignored(launcher):
    """launch_node, but the node starts with SIGINT ignored, as a background job of a non-interactive shell
    does. SIGINT then reaches only rclpy's own handler, which shuts the context down under whatever callback
    is running (no KeyboardInterrupt to unwind first): the shutdown race at its widest."""

    def launch(package, executable, *, parameters):
        params = launcher.workdir / f"sigint-ignored-{len(launcher.processes)}.yaml"
        params.write_text(yaml.safe_dump({"/**": {"ros__parameters": parameters}}))
        command = [str(launcher.executable(package, executable)), "--ros-args", "--params-file", str(params)]
        return launcher.command(["sh", "-c", 'trap "" INT; exec "$@"', "sh", *command], executable)

    return launch


@pytest.fixture(params=["sigint-handled", "sigint-ignored"])
def stoppable_launch(request, launcher):
    return launcher.node if request.param == "sigint-handled" else launcher_with_sigint_ignored(launcher)


def assert_clean_exit(driver):
    returncode = driver.process.stop()
    log = driver.process.log()
    assert returncode == 0, log
    assert "Traceback" not in log, log


@pytest.mark.parametrize("round_", range(2))
def test_sigint_mid_motion_exits_0_without_a_traceback_and_disables_the_motors(
    stoppable_launch, ros_node, emulator, round_
):
    # At 0.5 rad/s the 1.67 rad moves take 3.3 s: still moving after the 20-50 status messages waited for,
    # however loaded the machine (at the YAML's 4 pi rad/s they took 0.23 s, which a loaded run outlasted).
    driver = Driver(
        stoppable_launch, ros_node, emulator.port, status_period=0.002, diagnostics_period=0.05, max_speed=0.5
    )
    driver.activate()
    driver.send([0.09, 0.11, 0.1, 0.09, 0.11])
    wait_until(lambda: emulator.moving, 10.0, "the motors moving")
    driver.motor_state.wait_for(count=20 + 30 * round_, timeout=10.0)
    assert emulator.moving and emulator.enabled
    assert_clean_exit(driver)
    assert not emulator.enabled  # the driver disabled the motors on its way out


def test_sigterm_mid_motion_exits_0_and_disables_the_motors(launch_node, ros_node, emulator):
    driver = Driver(launch_node, ros_node, emulator.port, status_period=0.002)
    driver.activate()
    driver.send([0.09, 0.11, 0.1, 0.09, 0.11])
    wait_until(lambda: emulator.moving and emulator.enabled, 10.0, "the motors moving")
    driver.process.popen.send_signal(signal.SIGTERM)
    driver.process.popen.wait(timeout=20.0)
    assert_clean_exit(driver)
    assert not emulator.enabled


def test_sigint_unconfigured_or_while_reconnecting_exits_0(stoppable_launch, ros_node, emulator):
    assert_clean_exit(Driver(stoppable_launch, ros_node, emulator.port))
    driver = Driver(stoppable_launch, ros_node, emulator.port, handshake_timeout=1.0)
    driver.activate()
    emulator.faults = Faults(ignore_requests=True)  # the link is lost; reconnects hang in the handshake
    wait_until(lambda: driver.value("connection") == "disconnected", 10.0, "the link lost")
    assert_clean_exit(driver)


def test_a_publish_after_the_context_was_shut_down_under_the_callback_is_dropped(ros_domain, tmp_path):
    """Deterministically, in process: what SIGINT does to a timer callback caught between two lines."""
    from rclpy.parameter import Parameter

    from wrist_driver.driver_node import DriverNode

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain)
    node = DriverNode(context=context, parameter_overrides=[Parameter("port", value=str(tmp_path / "tty"))])
    try:
        node._publish_diagnostics()
        context.shutdown()
        node._publish_diagnostics()  # RCLError "publisher's context is invalid" before the fix
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def test_start_says_what_the_driver_waits_for(launch_node, ros_node, tmp_path):
    driver = Driver(launch_node, ros_node, str(tmp_path / "tty-waiting"))
    line = wait_until(
        lambda: next((x for x in driver.process.log().splitlines() if "[INFO]" in x), None),
        10.0,
        "an INFO line at start",
    )
    assert "lifecycle" in line and "configure" in line and "tty-waiting" in line, line


def test_autostart_waiting_for_the_port_logs_once_then_throttled(launch_node, ros_node, tmp_path):
    port = tmp_path / "tty-later"
    driver = Driver(
        launch_node, ros_node, str(port), autostart=True, reconnect_period=0.05, diagnostics_period=0.05
    )
    wait_until(lambda: "autostart" in driver.process.log(), 10.0, "the start-up line")
    # 40 configure failures (2 s at 50 ms) without the port
    wait_until(lambda: int(driver.value("configure_failures") or 0) >= 40, 20.0, "40 configure failures")
    lines = [x for x in driver.process.log().splitlines() if "tty-later" in x]
    assert len([x for x in lines if "[ERROR]" in x or "[WARN]" in x]) == 1, "\n".join(lines)


def test_diagnostics_run_on_the_wall_clock_under_sim_time_without_clock(launch_node, ros_node, tmp_path):
    driver = Driver(
        launch_node, ros_node, str(tmp_path / "tty-none"), use_sim_time=True, diagnostics_period=0.1
    )
    driver.diagnostics.wait_for(count=5, timeout=10.0)  # no /clock at all: sim time stands at zero
    assert driver.status().level == DiagnosticStatus.WARN


@pytest.mark.parametrize("value", [-0.1, 1.0, 2.5])
def test_a_step_hysteresis_outside_its_range_is_refused_by_its_spec(value):
    """The driver's step_hysteresis (microsteps, [0, 0.99]): a value outside is refused with its name."""
    from wrist_driver.driver_node import SPECS
    from wrist_parameters.specs import check_values

    reason = check_values(SPECS, {"step_hysteresis": value})
    assert reason is not None and "step_hysteresis" in reason, reason
    assert check_values(SPECS, {"step_hysteresis": 0.3}) is None
