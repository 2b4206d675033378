"""Declaring parameter specs (parameters.py) on an rclpy node: the ROS half of parameters.py."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ament_index_python.packages import get_package_share_directory
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, ParameterType, SetParametersResult

from .parameters import ParameterSpec, load_defaults

_TYPES = {
    "float": ParameterType.PARAMETER_DOUBLE,
    "int": ParameterType.PARAMETER_INTEGER,
    "float_array": ParameterType.PARAMETER_DOUBLE_ARRAY,
    "string": ParameterType.PARAMETER_STRING,
    "bool": ParameterType.PARAMETER_BOOL,
}


def package_defaults(package: str, node_name: str, specs: tuple[ParameterSpec, ...]) -> dict[str, Any]:
    """Defaults from ``share/<package>/config/<package>.yaml`` (the installed package YAML)."""
    path = Path(get_package_share_directory(package)) / "config" / f"{package}.yaml"
    return load_defaults(path, node_name, specs)


def declare(
    node,
    specs: tuple[ParameterSpec, ...],
    defaults: dict[str, Any],
    on_change: Callable[[str, Any], None] | None = None,
    on_changes: Callable[[dict[str, Any]], None] | None = None,
) -> dict[str, Any]:
    """Declare every spec with a descriptor; refuse bad runtime values with the spec's reason.

    Values given on the command line or in a params file override the defaults, and are checked the same way
    (a bad one raises ValueError naming the parameter). Returns the values in force.
    """
    for spec in specs:
        descriptor = ParameterDescriptor(
            description=spec.full_description, type=_TYPES[spec.kind], read_only=spec.read_only
        )
        if spec.kind == "float" and (math.isfinite(spec.minimum) and math.isfinite(spec.maximum)):
            descriptor.floating_point_range = [
                FloatingPointRange(from_value=spec.minimum, to_value=spec.maximum)
            ]
        node.declare_parameter(spec.name, defaults[spec.name], descriptor)
    values = {}
    for spec in specs:
        value = node.get_parameter(spec.name).value
        reason = spec.check(list(value) if spec.kind == "float_array" else value)
        if reason:
            raise ValueError(f"parameter {reason}")
        values[spec.name] = spec.coerce(value)
    by_name = {spec.name: spec for spec in specs}

    def validate(parameters) -> SetParametersResult:
        for parameter in parameters:
            spec = by_name.get(parameter.name)
            if spec is None:
                continue
            value = list(parameter.value) if spec.kind == "float_array" else parameter.value
            reason = spec.check(value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        changes = {p.name: by_name[p.name].coerce(p.value) for p in parameters if p.name in by_name}
        if on_changes is not None and changes:
            # All at once, before ROS keeps them: a combination the node cannot use (min_tension above
            # max_tension) is refused here with its reason, and neither ROS nor the node keeps any of it.
            try:
                on_changes(changes)
            except ValueError as error:
                return SetParametersResult(successful=False, reason=str(error))
        if on_change is not None:
            for name, value in changes.items():
                on_change(name, value)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(validate)
    return values
