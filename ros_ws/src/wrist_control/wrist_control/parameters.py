"""Moved to wrist_parameters.specs (the parameter machinery every node shares); re-exported for the callers
that still import it from here (wrist_control.tuning, wrist_bringup.demo, bench/bench_control.py)."""

from wrist_parameters.specs import ParameterSpec, load_defaults

__all__ = ["ParameterSpec", "load_defaults"]
