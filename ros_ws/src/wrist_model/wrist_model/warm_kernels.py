"""``python -m wrist_model.warm_kernels``: fill numba's on-disk cache with the model's kernels (``make setup``).

Decides this process's numerics path the way every process does (``compiled.path()``): the kernels are
compiled for the argument types the models use, or loaded if the cache already holds them, into numba's
cache next to the kernel modules (``kernels_*.py``; ``__pycache__``, with colcon's ``--symlink-install`` the
source tree's, the one the nodes load). Prints one line; exits 1 when the kernels do not compile (the
processes would then use numpy), 0 otherwise, also when numba is absent or WRIST_MODEL_COMPILED=0 (nothing
to compile).
"""

from __future__ import annotations

import logging
import os

from . import compiled


def main() -> int:
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(message)s")
    d = compiled.decision()
    if d.path == "numba":
        print(
            f"wrist_model kernels: numba, {d.compiled} compiled and {d.loaded} loaded from the cache "
            f"in {d.seconds:.1f} s ({os.path.realpath(d.cache_path)})"
        )
        return 0
    print(f"wrist_model kernels: numpy ({d.reason})")
    return 1 if compiled.AVAILABLE else 0


if __name__ == "__main__":
    raise SystemExit(main())
