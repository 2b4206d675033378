"""Starting a process that evaluates the model (a node): the numerics first, and a stop is a stop.

``start("wrist_control.controller_node:main")`` is what the node executables run (each package's
``entry_points``). It decides the numerics path (``compiled.decision()``: loading numba's cache, or compiling
the kernels on a first start with an empty cache, tens of seconds) before the node module is imported and
before ``rclpy.init``, so that

- a SIGINT meanwhile is Python's KeyboardInterrupt, which interrupts the compilation at once: the process
  exits 0, as an rclpy node does on SIGINT. Under rclpy's own handler (installed by ``rclpy.init``) the
  signal only shut the context down: the compilation ran on for 17 s and the node then failed to create its
  services on the dead context, exit 1 with a traceback;
- a SIGINT while the node is being built (after ``rclpy.init``, before it spins) is a stop too: rclpy then
  raises "context is invalid" from whatever the constructor was creating;
- so is a SIGINT whose KeyboardInterrupt lands inside one of rclpy's C calls, which re-raises it as another
  error (a TypeError from ``deserialize_message``, caused by the KeyboardInterrupt).

Anything else a node raises goes through unchanged.
"""

from __future__ import annotations

import sys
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


def start(main_path: str, args: list[str] | None = None) -> None:
    """Run ``main_path`` ("package.module:function") as the process's node (module docstring)."""
    try:
        from wrist_model import compiled

        compiled.decision()
        main = _target(main_path)
    except KeyboardInterrupt:
        sys.exit(0)
    try:
        main(args)
    except KeyboardInterrupt:
        sys.exit(0)
    except Exception as error:
        if _stopped_while_starting(error) or _interrupted(error):
            sys.exit(0)
        raise
