"""Node parameters as data (ROS-free): specs, their YAML defaults, the rules between them, and the protocol
by which a node changes them.

A node describes each parameter with a :class:`ParameterSpec` (name, meaning, type, range or choices,
read-only), loads its defaults from its package YAML through :func:`load_defaults` (which refuses unknown,
missing and out-of-range values with the file and the key), and states what must hold between parameters as
:data:`Rule` s: callables that take the whole candidate (every value as it would be) and return why it cannot
work, or None. :func:`ordered` makes the common one (``min_tension`` below ``max_tension``).

:class:`ParameterSet` holds the values in force and changes them by one protocol, for every node alike:

1. every changed value is checked against its spec, then every rule against the whole candidate (the values
   in force with the batch on top);
2. the node's ``build(candidate)`` makes what it will run on from the candidate (a law, a tracker, request
   limits), raising ValueError with the reason when it cannot;
3. only then is the batch committed: the node's ``apply(built)`` swaps the built object in, and the
   candidate becomes the values in force.

A batch refused at any step leaves the values, and the node, exactly as they were, and says why.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

KINDS = ("float", "int", "float_array", "int_array", "string", "bool")

#: What must hold between parameters: the reason the candidate (every value, as it would be) cannot work,
#: naming the parameters involved, or None.
Rule = Callable[[Mapping[str, Any]], "str | None"]


@dataclass(frozen=True)
class ParameterSpec:
    name: str
    description: str
    kind: str = "float"  # one of KINDS
    minimum: float = -math.inf  # of the number, or of every element of an array
    maximum: float = math.inf
    unit: str = ""
    choices: tuple[str, ...] = ()
    length: int | None = None  # required length of an array
    read_only: bool = False
    constraints: str = ""  # said in the descriptor's additional_constraints (default: the choices)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"parameter {self.name}: unknown kind {self.kind!r}; expected one of {KINDS}")

    @property
    def full_description(self) -> str:
        extra = f" [{self.unit}]" if self.unit else ""
        if self.choices:
            extra += f" (one of {', '.join(self.choices)})"
        return self.description + extra

    @property
    def additional_constraints(self) -> str:
        if self.constraints:
            return self.constraints
        return f"one of {', '.join(self.choices)}" if self.choices else ""

    @property
    def is_array(self) -> bool:
        return self.kind.endswith("_array")

    def plain(self, value: Any) -> Any:
        """``value`` as Python compares it: an array (ROS gives array.array) as a list."""
        return list(value) if self.is_array and not isinstance(value, str | bytes) else value

    def _number(self, value: Any, where: str, integer: bool = False) -> str | None:
        unit = f" {self.unit}" if self.unit else ""
        if integer and (isinstance(value, bool) or not isinstance(value, int)):
            return f"{where} must be an integer, got {value!r}"
        if isinstance(value, bool) or not isinstance(value, int | float):
            return f"{where} must be a number{unit and ' in' + unit}, got {value!r}"
        if not math.isfinite(value) or not (self.minimum <= value <= self.maximum):
            return f"{where} must be in [{self.minimum:g}, {self.maximum:g}]{unit}, got {value}"
        return None

    def check(self, value: Any) -> str | None:
        """None when ``value`` is acceptable, else the reason it is not."""
        if self.kind in ("float", "int"):
            return self._number(value, self.name, integer=self.kind == "int")
        if self.kind == "bool":
            return None if isinstance(value, bool) else f"{self.name} must be true or false, got {value!r}"
        if self.kind == "string":
            if not isinstance(value, str):
                return f"{self.name} must be a string, got {value!r}"
            if self.choices and value not in self.choices:
                return f"{self.name} must be one of {list(self.choices)}, got {value!r}"
            return None
        value = self.plain(value)
        if not isinstance(value, list | tuple) or (self.length is not None and len(value) != self.length):
            what = "integers" if self.kind == "int_array" else "numbers"
            size = f"{self.length} {what}" if self.length is not None else f"a list of {what}"
            return f"{self.name} must be {size}, got {value!r}"
        for index, item in enumerate(value):
            reason = self._number(item, f"{self.name}[{index}]", integer=self.kind == "int_array")
            if reason:
                return reason
        return None

    def coerce(self, value: Any) -> Any:
        """The value in the type ROS declares (ints become floats, arrays lists)."""
        if self.kind == "float":
            return float(value)
        if self.kind == "float_array":
            return [float(v) for v in value]
        if self.kind == "int_array":
            return [int(v) for v in value]
        return value


def ordered(low: str, high: str, *, strict: bool = True, unit: str = "") -> Rule:
    """The rule that parameter ``low`` is below (``strict``) or at most ``high``."""
    relation = "below" if strict else "at most"

    def rule(values: Mapping[str, Any]) -> str | None:
        a, b = values[low], values[high]
        if a < b or (not strict and a == b):
            return None
        u = f" {unit}" if unit else ""
        return f"{low} ({a}{u}) must be {relation} {high} ({b}{u})"

    rule.__name__ = f"{low} {'<' if strict else '<='} {high}"
    return rule


def check_values(
    specs: Iterable[ParameterSpec], values: Mapping[str, Any], rules: Iterable[Rule] = ()
) -> str | None:
    """None if every value in ``values`` fits its spec and every rule holds for them, else the reasons.

    The rules are asked only once each value is right on its own (a rule may compare, add, index them)."""
    for spec in specs:
        if spec.name in values:
            reason = spec.check(spec.plain(values[spec.name]))
            if reason:
                return reason
    reasons = [reason for rule in rules if (reason := rule(values))]
    return "; ".join(reasons) or None


def load_defaults(path: Path | str, node_name: str, specs: Iterable[ParameterSpec]) -> dict[str, Any]:
    """The validated ``ros__parameters`` of ``node_name`` in a params YAML, every spec present."""
    specs = tuple(specs)
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ValueError(f"cannot read the defaults {path}: {error}") from None
    try:
        parameters = data[node_name]["ros__parameters"]
    except (TypeError, KeyError):
        raise ValueError(f"{path}: expected '{node_name}: ros__parameters: {{...}}'") from None
    known = {spec.name for spec in specs}
    unknown = set(parameters) - known - {"use_sim_time"}
    if unknown:
        raise ValueError(f"{path}: unknown parameter(s) {sorted(unknown)}; known: {sorted(known)}")
    for spec in specs:
        if spec.name not in parameters:
            raise ValueError(f"{path}: parameter '{spec.name}' ({spec.description}) is missing")
        reason = spec.check(parameters[spec.name])
        if reason:
            raise ValueError(f"{path}: {reason}")
    return {spec.name: spec.coerce(parameters[spec.name]) for spec in specs}


class ParameterSet(Mapping[str, Any]):
    """The values in force of one node's parameters, changed only by :meth:`change` (module docstring).

    ``build(candidate) -> built`` (default: the candidate itself) raises ValueError with the reason a
    candidate cannot work; ``apply(built)`` swaps it into the node. ``apply`` should not fail: an apply that
    can only tell by trying (ControlLoop.configure builds, then swaps) may raise ValueError, and must then
    have changed nothing. ``apply`` runs before the values in force change: it finds the new ones in what
    ``build`` gave it. ``guard(names) -> reason | None`` refuses a batch by the names it changes, whatever
    their values (the driver's [configure] parameters while it is configured).

    The starting values are checked like a change (ValueError naming what is wrong); they are not built:
    the node builds what it starts with itself, in its own order.
    """

    def __init__(
        self,
        specs: Iterable[ParameterSpec],
        values: Mapping[str, Any],
        *,
        rules: Iterable[Rule] = (),
        build: Callable[[dict[str, Any]], Any] | None = None,
        apply: Callable[[Any], None] | None = None,
        guard: Callable[[frozenset[str]], str | None] | None = None,
    ) -> None:
        self.specs = {spec.name: spec for spec in specs}
        self.rules = tuple(rules)
        self._build, self._apply, self._guard = build, apply, guard
        missing = [name for name in self.specs if name not in values]
        if missing:
            raise ValueError(f"parameter(s) {missing} have no value")
        reason = check_values(self.specs.values(), values, self.rules)
        if reason:
            raise ValueError(reason)
        self._values = {name: spec.coerce(spec.plain(values[name])) for name, spec in self.specs.items()}

    def __getitem__(self, name: str) -> Any:
        return self._values[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        return f"ParameterSet({self._values!r})"

    def change(self, changes: Mapping[str, Any]) -> str | None:
        """Check, build and apply the batch ``changes`` as one: None once it is in force, else the reason it
        was refused (then nothing changed)."""
        unknown = sorted(set(changes) - set(self.specs))
        if unknown:
            return f"unknown parameter(s) {unknown}; known: {sorted(self.specs)}"
        if self._guard is not None:
            reason = self._guard(frozenset(changes))
            if reason:
                return reason
        plain = {name: self.specs[name].plain(value) for name, value in changes.items()}
        for name, value in plain.items():
            reason = self.specs[name].check(value)
            if reason:
                return reason
        candidate = {**self._values, **{name: self.specs[name].coerce(v) for name, v in plain.items()}}
        reason = check_values((), candidate, self.rules)
        if reason:
            return reason
        try:
            built = self._build(dict(candidate)) if self._build is not None else dict(candidate)
            if self._apply is not None:
                self._apply(built)
        except ValueError as error:
            return str(error)
        self._values = candidate
        return None
