"""Run by test_model_numerics_path.py as a fresh process: which numerics path the process takes, and whether
it holds for the process's whole life. Prints one JSON line.

``--fail-compile`` first swaps the test double ``doubles/failing_kernel.py`` in for the first kernel the
warm-up calls, so that the kernels do not compile.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import sys
import threading
from pathlib import Path

import numpy as np

records: list[dict] = []


class _Keep(logging.Handler):
    def emit(self, record: logging.LogRecord) -> None:
        records.append({"level": record.levelname, "logger": record.name, "message": record.getMessage()})


def _signatures(compiled) -> dict:
    if not compiled.AVAILABLE:
        return {}
    return {name: len(getattr(compiled, name).signatures) for name in compiled.KERNELS}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--fail-compile", action="store_true")
    args = parser.parse_args()
    logging.getLogger("wrist_model").addHandler(_Keep())
    logging.getLogger("wrist_model").setLevel(logging.INFO)

    from wrist_model import compiled

    if args.fail_compile:
        sys.path.insert(0, str(Path(__file__).parent / "doubles"))
        from failing_kernel import kinematics_that_does_not_compile

        compiled.kinematics = kinematics_that_does_not_compile
    out = {"decided_at_import": compiled._decision is not None}
    threads_before = {thread.name for thread in threading.enumerate()}

    from wrist_model import WristModel
    from wrist_model.plant import WristPlant

    model = WristModel.from_yaml()
    model.ensure_built()
    decision = compiled.decision()
    paths, used = [compiled.path()], [model.compiled_now()]
    signatures_at_decision = _signatures(compiled)
    tensions = model.motor_tensions([2.0, 15.0, 2.0, 15.0], 2.0)
    q = model.statics(tensions)
    zeros = np.zeros(model.n_dof)
    model.dynamics(q, zeros, tensions)
    model.inverse_dynamics(q, zeros, zeros, tensions)
    model.tendon_lengths(q)
    paths.append(compiled.path())
    used.append(model.compiled_now())
    plant = WristPlant.from_yaml(dt=0.005)
    for _ in range(3):
        plant.step(0.01, tensions=[2.0, 12.0, 2.0, 2.0, 12.0])
        plant.step(0.01, motor_targets=[0.0, 0.3, 0.0, 0.3])
    paths.append(compiled.path())
    used.append(plant.model.compiled_now())
    out.update(
        paths=paths,
        used=used,
        decision=dataclasses.asdict(decision),
        same_decision=compiled.decision() is decision,
        new_threads=sorted({thread.name for thread in threading.enumerate()} - threads_before),
        signatures_at_decision=signatures_at_decision,
        signatures_at_end=_signatures(compiled),
        numba_imported="numba" in sys.modules,
        records=records,
    )
    print(json.dumps(out))


if __name__ == "__main__":
    main()
