"""Process supervision for a graph: start every node, prefix and stream their logs, stop them together.

ROS-free: works on any command lines. Stops the whole graph on Ctrl-C / SIGTERM, when a required node exits,
or after an optional duration; every child gets SIGINT first (rclpy shuts down cleanly on it), then SIGKILL
after a deadline. Fast DDS shared-memory files that a killed process left behind are cleaned at the end.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO


@dataclass
class ChildSpec:
    name: str
    command: list[str]
    required: bool = True


@dataclass
class ChildResult:
    name: str
    returncode: int | None
    killed: bool


class GraphProcesses:
    """A set of child processes started, watched and stopped as one."""

    def __init__(
        self,
        children: list[ChildSpec],
        env: dict[str, str] | None = None,
        output: TextIO = sys.stdout,
        stop_timeout: float = 10.0,
    ) -> None:
        self.children = children
        self.env = env
        self.output = output
        self.stop_timeout = stop_timeout
        self._popens: dict[str, subprocess.Popen] = {}
        self._pumps: list[threading.Thread] = []
        self._write_lock = threading.Lock()
        self._stop_requested = threading.Event()
        self.stop_reason = ""
        self.killed: set[str] = set()
        width = max((len(c.name) for c in children), default=0)
        self._prefix = {c.name: f"[{c.name:<{width}}] " for c in children}

    def _emit(self, text: str) -> None:
        with self._write_lock:
            self.output.write(text)
            self.output.flush()

    def _pump(self, name: str, stream) -> None:
        for raw in iter(stream.readline, b""):
            self._emit(self._prefix[name] + raw.decode(errors="replace").rstrip("\n") + "\n")
        stream.close()

    def start(self) -> None:
        for child in self.children:
            popen = subprocess.Popen(
                child.command,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                env=self.env,
                # Ctrl-C at the terminal reaches the runner only: it stops the children in order.
                start_new_session=True,
            )
            self._popens[child.name] = popen
            pump = threading.Thread(target=self._pump, args=(child.name, popen.stdout), daemon=True)
            pump.start()
            self._pumps.append(pump)
            self._emit(f"graph: started {child.name} (pid {popen.pid}): {' '.join(child.command)}\n")

    def returncode(self, name: str) -> int | None:
        """The exit code of child ``name``, None while it runs (or was never started)."""
        popen = self._popens.get(name)
        return None if popen is None else popen.poll()

    def request_stop(self, reason: str) -> None:
        if not self._stop_requested.is_set():
            self.stop_reason = reason
            self._stop_requested.set()

    def wait(self, duration: float | None = None, poll: float = 0.05) -> None:
        """Block until a stop is requested, a required child exits, or ``duration`` seconds have passed."""
        deadline = None if duration is None else time.monotonic() + duration
        while not self._stop_requested.is_set():
            for child in self.children:
                code = self._popens[child.name].poll()
                if code is not None and child.required:
                    self.request_stop(f"required node {child.name} exited with code {code}")
                    break
            if deadline is not None and time.monotonic() >= deadline:
                self.request_stop(f"duration of {duration:g} s reached")
            self._stop_requested.wait(poll)

    def stop(self) -> list[ChildResult]:
        """SIGINT every running child (last started first), SIGKILL what is left after the deadline."""
        for child in reversed(self.children):
            popen = self._popens.get(child.name)
            if popen is not None and popen.poll() is None:
                popen.send_signal(signal.SIGINT)
        deadline = time.monotonic() + self.stop_timeout
        for child in reversed(self.children):
            popen = self._popens.get(child.name)
            if popen is None:
                continue
            try:
                popen.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                self._emit(f"graph: {child.name} did not stop within {self.stop_timeout:g} s: killing it\n")
                os.killpg(popen.pid, signal.SIGKILL)
                popen.wait()
                self.killed.add(child.name)
        for pump in self._pumps:
            pump.join(timeout=2.0)
        if self.killed:
            clean_fastdds_shared_memory()
        return [
            ChildResult(c.name, self._popens[c.name].returncode, c.name in self.killed)
            for c in self.children
            if c.name in self._popens
        ]


def clean_fastdds_shared_memory() -> None:
    """Remove the Fast DDS shared-memory segments that no live process uses (``fastdds shm clean``)."""
    fastdds = Path(sys.prefix) / "bin" / "fastdds"
    command = [str(fastdds)] if fastdds.exists() else ["fastdds"]
    with contextlib.suppress(FileNotFoundError, subprocess.TimeoutExpired):
        subprocess.run([*command, "shm", "clean"], capture_output=True, timeout=30, check=False)


def install_stop_handlers(request_stop: Callable[[str], None]) -> None:
    """Turn SIGINT and SIGTERM into a graceful stop of the graph."""

    def handler(signum, _frame) -> None:
        request_stop(f"received {signal.Signals(signum).name}")

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
