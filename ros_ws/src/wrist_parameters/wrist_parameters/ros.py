"""Declaring parameter specs (specs.py) on an rclpy node, and changing them by the batch protocol.

:func:`declare` declares every spec with a descriptor built from it (type, range, read-only, meaning),
checks the starting values (the package YAML's defaults, overridden by a params file or ``-p``) against the
specs and the node's rules, and answers every later ``ros2 param set`` (or set_parameters[_atomically]) in
the on-set callback by :meth:`ParameterSet.change`: the whole candidate checked, built, and only then
applied; a refusal carries the reason, and ROS and the node keep what they had. A ``set_parameters`` request
of several parameters is, as rclpy does it, one batch per parameter; ``set_parameters_atomically`` is one
batch.
"""

from __future__ import annotations

import math
import traceback
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

from ament_index_python.packages import get_package_share_directory
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.exceptions import InvalidParameterTypeException

from .specs import ParameterSet, ParameterSpec, Rule, load_defaults

_TYPES = {
    "float": ParameterType.PARAMETER_DOUBLE,
    "int": ParameterType.PARAMETER_INTEGER,
    "float_array": ParameterType.PARAMETER_DOUBLE_ARRAY,
    "int_array": ParameterType.PARAMETER_INTEGER_ARRAY,
    "string": ParameterType.PARAMETER_STRING,
    "bool": ParameterType.PARAMETER_BOOL,
}


def package_defaults(package: str, node_name: str, specs: Iterable[ParameterSpec]) -> dict[str, Any]:
    """Defaults from ``share/<package>/config/<package>.yaml`` (the installed package YAML)."""
    path = Path(get_package_share_directory(package)) / "config" / f"{package}.yaml"
    return load_defaults(path, node_name, specs)


def descriptor(spec: ParameterSpec) -> ParameterDescriptor:
    """The ROS descriptor of ``spec``: what ``ros2 param describe`` shows, and what rclpy checks first."""
    described = ParameterDescriptor(
        description=spec.full_description,
        type=_TYPES[spec.kind],
        read_only=spec.read_only,
        additional_constraints=spec.additional_constraints,
    )
    bounded = math.isfinite(spec.minimum) and math.isfinite(spec.maximum)
    if spec.kind == "float" and bounded:
        described.floating_point_range = [FloatingPointRange(from_value=spec.minimum, to_value=spec.maximum)]
    if spec.kind == "int" and bounded:
        described.integer_range = [
            IntegerRange(from_value=int(spec.minimum), to_value=int(spec.maximum), step=1)
        ]
    return described


def declare_specs(node, specs: Iterable[ParameterSpec], defaults: Mapping[str, Any]) -> dict[str, Any]:
    """Declare the specs ``node`` has not declared yet (``defaults`` has their values; a params file or
    ``-p`` overrides them); return the values of all of them. A node whose other defaults depend on one
    parameter (the driver's on wrist_config) declares that one first."""
    specs = tuple(specs)
    for spec in specs:
        if not node.has_parameter(spec.name):
            try:
                node.declare_parameter(spec.name, spec.coerce(defaults[spec.name]), descriptor(spec))
            except InvalidParameterTypeException as error:
                # A params file or -p value of another type (YAML's [10, 10] is an integer array): the nodes
                # say so and stop ("cannot start: ..."), not a traceback.
                raise ValueError(
                    f"parameter {spec.name}: {error.args[0] if error.args else error}; expected a {spec.kind} "
                    f"value like {spec.coerce(defaults[spec.name])!r} (write floats with a decimal point)"
                ) from None
    return {spec.name: spec.plain(node.get_parameter(spec.name).value) for spec in specs}


def declare(
    node,
    specs: Iterable[ParameterSpec],
    defaults: Mapping[str, Any],
    *,
    rules: Iterable[Rule] = (),
    build: Callable[[dict[str, Any]], Any] | None = None,
    apply: Callable[[Any], None] | None = None,
    guard: Callable[[frozenset[str]], str | None] | None = None,
) -> ParameterSet:
    """Declare every spec, check the starting values (ValueError naming what is wrong), and change them
    from then on only by the batch protocol (specs.ParameterSet: ``rules``, ``build``, ``apply``,
    ``guard``). Returns the set: a mapping of the values in force."""
    specs = tuple(specs)
    parameters = ParameterSet(
        specs, declare_specs(node, specs, defaults), rules=rules, build=build, apply=apply, guard=guard
    )

    def on_set(batch) -> SetParametersResult:
        # rclpy's own parameters (use_sim_time...) are not ours: they pass through untouched.
        changes = {p.name: p.value for p in batch if p.name in parameters.specs}
        if not changes:
            return SetParametersResult(successful=True)
        names = ", ".join(sorted(changes))
        try:
            reason = parameters.change(changes)
        except Exception as error:
            # A bug in the node's build or apply, not a bad value: refused and logged, never a dead node.
            node.get_logger().error(f"changing {names} failed:\n{traceback.format_exc()}")
            return SetParametersResult(
                successful=False, reason=f"{names}: internal error {type(error).__name__}: {error}"
            )
        if reason is not None:
            node.get_logger().warning(f"parameter change refused ({names}): {reason}")
            return SetParametersResult(successful=False, reason=reason)
        changed = ", ".join(f"{name} {parameters[name]!r}" for name in sorted(changes))
        node.get_logger().info(f"parameters changed: {changed}")
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    return parameters
