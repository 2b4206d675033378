"""One numerics path per process (``wrist_model.compiled.path()``): decided before the first evaluation,
never changed, numpy with WRIST_MODEL_COMPILED=0 or when the kernels do not compile (with one warning).

Each case runs ``numerics_probe.py`` in a fresh process, since the decision is once per process.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from wrist_model import compiled

PROBE = Path(__file__).with_name("numerics_probe.py")
NUMBA_INSTALLED = importlib.util.find_spec("numba") is not None
needs_numba = pytest.mark.skipif(not NUMBA_INSTALLED, reason="numba is not installed")


def _probe(*args: str, **env: str) -> dict:
    environment = {key: value for key, value in os.environ.items() if key != "WRIST_MODEL_COMPILED"}
    environment.update(env)
    result = subprocess.run(
        [sys.executable, str(PROBE), *args],
        env=environment,
        capture_output=True,
        text=True,
        timeout=280,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1])


def _warnings(out: dict) -> list[str]:
    return [r["message"] for r in out["records"] if r["level"] == "WARNING"]


def test_the_path_is_decided_at_the_first_model_build_and_never_changes():
    out = _probe()
    expected = "numba" if NUMBA_INSTALLED else "numpy"
    assert not out["decided_at_import"]  # importing wrist_model compiles nothing
    assert out["paths"] == [expected] * 3  # after the build, after evaluations, after a plant run
    assert out["used"] == [expected == "numba"] * 3  # and the models follow it
    assert out["same_decision"]
    assert out["new_threads"] == []  # nothing compiles in the background
    assert _warnings(out) == []


@needs_numba
def test_the_warm_up_covers_the_argument_types_the_models_pass():
    """Every kernel specialisation a model, statics and the plant use exists once the path is decided: a
    process whose cache was filled by ``warm_kernels`` compiles nothing while it runs."""
    out = _probe()
    assert out["signatures_at_decision"] == dict.fromkeys(compiled.KERNELS, 1)
    assert out["signatures_at_end"] == out["signatures_at_decision"]
    assert out["decision"]["loaded"] + out["decision"]["compiled"] == len(compiled.KERNELS)


def test_wrist_model_compiled_0_gives_numpy_without_importing_numba():
    out = _probe(WRIST_MODEL_COMPILED="0")
    assert out["paths"] == ["numpy"] * 3
    assert out["used"] == [False] * 3
    assert out["decision"]["reason"] == "WRIST_MODEL_COMPILED=0"
    assert not out["numba_imported"]
    assert _warnings(out) == []


@needs_numba
def test_a_kernel_that_does_not_compile_leaves_the_process_on_numpy_with_one_warning():
    out = _probe("--fail-compile")
    assert out["paths"] == ["numpy"] * 3
    assert out["used"] == [False] * 3
    (warning,) = _warnings(out)  # said once, though two models were built and many evaluations made
    assert "failed to compile" in warning
    assert "TypingError" in warning  # names the error
    assert "numpy" in warning
    assert out["decision"]["path"] == "numpy"
    assert set(out["signatures_at_end"].values()) == {0}  # no kernel ran, during the warm-up or after
