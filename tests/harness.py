"""Topic-level test harness: node processes, an in-process probe node, and deadlines.

Every test gets its own ROS domain (a machine-wide lock file guarantees no two concurrent tests share one,
whichever pytest run they belong to), discovery limited to localhost, node executables started by pid with
their logs captured, and a probe node spun in a background thread. Waiting is always against a deadline.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import yaml

REPO = Path(__file__).resolve().parents[1]
INSTALL = REPO / "ros_ws" / "install"
DOMAIN_LOCK_DIR = Path(tempfile.gettempdir()) / "wrist-ros-domains"
# Fast DDS on Linux supports domain ids 0..232; 0 is the default others may use: keep clear of it.
DOMAIN_RANGE = range(11, 200)


def wait_until(predicate: Callable[[], Any], timeout: float, what: str, interval: float = 0.01) -> Any:
    """Poll ``predicate`` until it returns something truthy; return that, or fail naming ``what``."""
    deadline = time.monotonic() + timeout
    while True:
        result = predicate()
        if result:
            return result
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout:.1f} s waiting for {what}")
        time.sleep(interval)


class DomainLease:
    """A ROS_DOMAIN_ID held exclusively (flock on a file per id) until released."""

    def __init__(self, start_hint: int = 0) -> None:
        DOMAIN_LOCK_DIR.mkdir(parents=True, exist_ok=True)
        ids = list(DOMAIN_RANGE)
        offset = (os.getpid() + start_hint) % len(ids)
        for domain_id in ids[offset:] + ids[:offset]:
            handle = open(DOMAIN_LOCK_DIR / f"{domain_id}.lock", "w")  # noqa: SIM115 - held for the lease
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                handle.close()
                continue
            self.domain_id = domain_id
            self._handle = handle
            return
        raise RuntimeError(f"no free ROS domain id in {DOMAIN_RANGE} (all locked under {DOMAIN_LOCK_DIR})")

    def release(self) -> None:
        fcntl.flock(self._handle, fcntl.LOCK_UN)
        self._handle.close()


def _ros_args(
    parameters: dict | None, params_file: str | None, remappings: dict | None, name: str | None, workdir: Path
) -> list[str]:
    args = ["--ros-args"]
    if params_file:
        args += ["--params-file", str(params_file)]
    if parameters:
        # A params file keeps types exact (lists, floats that look like ints, strings that look like bools).
        overrides = workdir / f"params-{len(list(workdir.glob('params-*.yaml')))}.yaml"
        overrides.write_text(yaml.safe_dump({"/**": {"ros__parameters": parameters}}))
        args += ["--params-file", str(overrides)]
    for source, target in (remappings or {}).items():
        args += ["-r", f"{source}:={target}"]
    if name:
        args += ["-r", f"__node:={name}"]
    return args


class NodeProcess:
    """A node executable run as a child process, its stdout and stderr going to a log file."""

    def __init__(self, command: list[str], label: str, log_path: Path, env: dict[str, str]) -> None:
        self.command = command
        self.label = label
        self.log_path = log_path
        self._log_handle = open(log_path, "wb")  # noqa: SIM115 - closed in stop()
        self.popen = subprocess.Popen(
            command, stdout=self._log_handle, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env
        )
        self.pid = self.popen.pid
        self.returncode: int | None = None

    @property
    def alive(self) -> bool:
        return self.popen.poll() is None

    def log(self) -> str:
        if not self._log_handle.closed:
            self._log_handle.flush()
        return self.log_path.read_text(errors="replace")

    def stop(self, timeout: float = 10.0) -> int:
        """SIGINT, then SIGKILL once ``timeout`` has passed; return the exit code."""
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGINT)
            try:
                self.popen.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.popen.kill()
                self.popen.wait(timeout=timeout)
                clean_shared_memory()
        self.returncode = self.popen.returncode
        if not self._log_handle.closed:
            self._log_handle.close()
        return self.returncode


def clean_shared_memory() -> None:
    """Remove the Fast DDS shared-memory files a killed process left behind (only unused ones)."""
    fastdds = Path(sys.prefix) / "bin" / "fastdds"
    if fastdds.exists():
        subprocess.run([str(fastdds), "shm", "clean"], capture_output=True, timeout=30, check=False)


class Launcher:
    """Starts node executables and test scripts for one test, and stops them all at teardown."""

    def __init__(self, workdir: Path, env: dict[str, str]) -> None:
        self.workdir = workdir
        self.env = env
        self.processes: list[NodeProcess] = []

    def executable(self, package: str, executable: str) -> Path:
        path = INSTALL / package / "lib" / package / executable
        if not path.exists():
            raise FileNotFoundError(
                f"{path} does not exist: is {package} built (make setup) and is "
                f"'{executable}' one of its console scripts?"
            )
        return path

    def node(
        self,
        package: str,
        executable: str,
        *,
        parameters: dict | None = None,
        params_file: str | None = None,
        remappings: dict | None = None,
        args: Iterable[str] | None = None,
        env: dict[str, str] | None = None,
        name: str | None = None,
    ) -> NodeProcess:
        command = [str(self.executable(package, executable)), *(args or [])]
        command += _ros_args(parameters, params_file, remappings, name, self.workdir)
        return self._start(command, name or executable, env)

    def script(
        self,
        path: Path | str,
        *,
        parameters: dict | None = None,
        remappings: dict | None = None,
        args: Iterable[str] | None = None,
        env: dict[str, str] | None = None,
        name: str | None = None,
    ) -> NodeProcess:
        """Run a Python script (a test double under tests/) with this interpreter, as a node process."""
        command = [sys.executable, str(path), *(args or [])]
        command += _ros_args(parameters, None, remappings, name, self.workdir)
        return self._start(command, name or Path(path).stem, env)

    def command(self, command: list[str], label: str, env: dict[str, str] | None = None) -> NodeProcess:
        """Run any command line (e.g. the graph runner) as a supervised process of this test."""
        return self._start(list(command), label, env)

    def _start(self, command: list[str], label: str, env: dict[str, str] | None) -> NodeProcess:
        log_path = self.workdir / f"{label}-{len(self.processes)}.log"
        process = NodeProcess(command, label, log_path, {**self.env, **(env or {})})
        self.processes.append(process)
        return process

    def stop_all(self) -> None:
        for process in reversed(self.processes):
            process.stop()


class Collector:
    """Messages received on one topic, in arrival order."""

    def __init__(self) -> None:
        self.messages: list[Any] = []
        self._lock = threading.Lock()

    def _append(self, message: Any) -> None:
        with self._lock:
            self.messages.append(message)

    def snapshot(self) -> list[Any]:
        with self._lock:
            return list(self.messages)

    def wait_for(
        self, count: int = 1, timeout: float = 10.0, predicate: Callable[[Any], bool] | None = None
    ) -> list[Any]:
        """Wait until ``count`` messages (satisfying ``predicate``, if given) have arrived; return them."""

        def matching() -> list[Any]:
            selected = [m for m in self.snapshot() if predicate is None or predicate(m)]
            return selected if len(selected) >= count else []

        what = f"{count} message(s)" + (" matching the predicate" if predicate else "")
        return wait_until(matching, timeout, what)


class Probe:
    """An in-process rclpy node on the test's domain, spun in a background thread."""

    def __init__(self, domain_id: int, name: str = "test_probe") -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self._rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException

        with contextlib.suppress(ExternalShutdownException):
            self.executor.spin()

    def collect(self, msg_type: type, topic: str, qos: Any = 10) -> Collector:
        collector = Collector()
        self.node.create_subscription(msg_type, topic, collector._append, qos)
        return collector

    def publisher(self, msg_type: type, topic: str, qos: Any = 10) -> Any:
        return self.node.create_publisher(msg_type, topic, qos)

    def wait_for_subscribers(self, publisher: Any, count: int = 1, timeout: float = 10.0) -> None:
        wait_until(
            lambda: publisher.get_subscription_count() >= count,
            timeout,
            f"{count} subscriber(s) on {publisher.topic_name}",
        )

    def wait_for_publishers(self, topic: str, count: int = 1, timeout: float = 10.0) -> None:
        wait_until(
            lambda: self.node.count_publishers(topic) >= count, timeout, f"{count} publisher(s) on {topic}"
        )

    def wait_for_node(self, name: str, timeout: float = 10.0, process: NodeProcess | None = None) -> None:
        """Wait for a node to join the graph; fail at once if its ``process`` exits first."""

        def joined() -> bool:
            if process is not None and not process.alive:
                raise AssertionError(
                    f"{process.label} exited with code {process.popen.returncode}:\n{process.log()}"
                )
            return name in self.node.get_node_names()

        wait_until(joined, timeout, f"node '{name}' in the graph")

    # Services whose request can be sent again with the same outcome (a parameter set twice ends as once).
    IDEMPOTENT = ("/get_parameters", "/set_parameters", "/describe_parameters", "/list_parameters")
    RESEND_AFTER = 5.0  # s

    def call(self, srv_type: type, name: str, request: Any, timeout: float = 10.0) -> Any:
        """Call a service, waiting for it to be offered first; return the response.

        A parameter service's request is sent again every RESEND_AFTER s until answered: with Fast DDS a
        client can see the service ready (its request matched) before the server's reply writer has matched
        the client, and that first reply is lost (seen once in CI: the controller logged the refusal it sent,
        the test waited 30 s for it)."""
        client = self.node.create_client(srv_type, name)
        try:
            wait_until(lambda: client.service_is_ready(), timeout, f"service {name}")
            deadline = time.monotonic() + timeout
            future = client.call_async(request)
            while not future.done():
                if time.monotonic() >= deadline:
                    raise AssertionError(
                        f"timed out after {timeout:.1f} s waiting for the response of {name}"
                    )
                if name.endswith(self.IDEMPOTENT):
                    resend = min(deadline, time.monotonic() + self.RESEND_AFTER)
                    while not future.done() and time.monotonic() < resend:
                        time.sleep(0.01)
                    if not future.done() and time.monotonic() < deadline:
                        future = client.call_async(request)
                else:
                    time.sleep(0.01)
            return future.result()
        finally:
            self.node.destroy_client(client)

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=5.0)
        self.node.destroy_node()
        self._rclpy.shutdown(context=self.context)
        self._thread.join(timeout=5.0)
