"""A first start with an empty numba cache, stopped mid-compilation: every node that evaluates the model stops on
SIGINT within 2 s with exit code 0 and no traceback (issue 11).

Before, rclpy's SIGINT handler shut the context down while the kernels compiled (17 s on this machine), the
node then failed to create its services on the dead context, and exited 1 with a traceback.
"""

from __future__ import annotations

import pytest
from harness import wait_until

NODES = [
    ("wrist_model", "model_node", {}),
    ("wrist_control", "controller_node", {}),
    ("wrist_driver", "driver_node", {}),
    ("wrist_sim", "sim_node", {"link_path": None}),  # filled with a private path
]


@pytest.mark.parametrize(("package", "executable", "parameters"), NODES, ids=[n[1] for n in NODES])
def test_sigint_during_the_first_compilation_stops_the_node_at_once(
    package, executable, parameters, launch_node, tmp_path
):
    cache = tmp_path / "numba-cache"
    cache.mkdir()
    parameters = {k: (str(tmp_path / "ttyWRIST") if v is None else v) for k, v in parameters.items()}
    process = launch_node(package, executable, parameters=parameters, env={"NUMBA_CACHE_DIR": str(cache)})
    # numba writes a kernel's cache files when it has compiled it: the first one there, the others still to do.
    wait_until(
        lambda: (not process.alive) or any(cache.rglob("*.nbi")), 180.0, f"{executable} compiling its kernels"
    )
    assert process.alive, process.log()
    assert process.stop(timeout=2.0) == 0, process.log()[-3000:]  # SIGKILL after 2 s would give -9
    assert "Traceback" not in process.log(), process.log()[-3000:]
