"""Starting a process that evaluates the model (a node): the numerics first, and a stop is a stop.

``start("wrist_control.controller_node:main")`` is what the node executables run (each package's
``entry_points``). It decides the numerics path (``compiled.decision()``: loading numba's cache, or compiling
the kernels on a first start with an empty cache, tens of seconds) before the node module is imported and
before ``rclpy.init``, so that

- a SIGINT meanwhile is Python's KeyboardInterrupt, and the process exits 0 at once, as an rclpy node does on
  SIGINT. The kernels are decided on a worker thread while the main thread only waits: Python handles a
  signal between bytecodes of the main thread, and LLVM can spend seconds in one call of a compilation (a
  first start on a quiet machine once took over 2 s to stop, killed by the test's SIGKILL). Nothing is left
  to clean up then (numba writes its cache files whole, by renaming), so the process ends without waiting
  for the worker. Under rclpy's own handler (installed by ``rclpy.init``) the signal only shut the context
  down: the compilation ran on for 17 s and the node then failed to create its services on the dead
  context, exit 1 with a traceback;
- a SIGINT while the node is being built (after ``rclpy.init``, before it spins) is a stop too: rclpy then
  raises "context is invalid" from whatever the constructor was creating;
- so is a SIGINT whose KeyboardInterrupt lands inside one of rclpy's C calls, which re-raises it as another
  error (a TypeError from ``deserialize_message``, caused by the KeyboardInterrupt).

Anything else a node raises goes through unchanged.
"""

from __future__ import annotations

import os
import sys
import threading
from collections.abc import Callable
from importlib import import_module


def _target(path: str) -> Callable:
    module, _, name = path.partition(":")
    return getattr(import_module(module), name)


def _stopped_while_starting(error: BaseException) -> bool:
    """rclpy's error for a handle created on a context that SIGINT/SIGTERM has shut down."""
    text = str(error)
    return type(error).__name__ == "RCLError" and (
        "context is invalid" in text or "context is not valid" in text
    )


def _interrupted(error: BaseException) -> bool:
    """The SIGINT's KeyboardInterrupt landed inside a C call, which turned it into another error (seen:
    rclpy's deserialize_message raising "TypeError: Unable to convert function return value" from it)."""
    seen = set()
    while error is not None and id(error) not in seen:
        if isinstance(error, KeyboardInterrupt):
            return True
        seen.add(id(error))
        error = error.__cause__ or error.__context__
    return False


def _decide_numerics() -> None:
    """``compiled.decision()`` on a worker thread, the main thread waiting (module docstring); re-raises what
    the decision raised."""
    from wrist_model import compiled

    failure: list[BaseException] = []
    done = threading.Event()

    def decide() -> None:
        try:
            compiled.decision()
        except BaseException as error:  # handed to the main thread as it is
            failure.append(error)
        finally:
            done.set()

    threading.Thread(target=decide, name="wrist_model-numerics", daemon=True).start()
    while not done.wait(0.05):
        pass
    if failure:
        raise failure[0]


def _exit_now() -> None:
    """Exit 0 at once, whatever a worker thread is in the middle of (a compilation)."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


def start(main_path: str, args: list[str] | None = None) -> None:
    """Run ``main_path`` ("package.module:function") as the process's node (module docstring)."""
    try:
        _decide_numerics()
        main = _target(main_path)
    except KeyboardInterrupt:
        _exit_now()
    try:
        main(args)
    except KeyboardInterrupt:
        sys.exit(0)
    except Exception as error:
        if _stopped_while_starting(error) or _interrupted(error):
            sys.exit(0)
        raise
