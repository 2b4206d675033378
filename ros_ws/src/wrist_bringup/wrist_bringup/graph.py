"""Graph descriptions: which node executables to start, with which parameters and remappings.

One YAML file describes a graph; the launch-free runner (``graph_runner``) and the ``launch/*.launch.py``
files both read it, so a full ROS install and a PyPI-only machine start the same graph. ROS-free.

Format (every key but ``nodes`` optional)::

    description: what this graph is for
    arguments:                           # what a user may set, as ros2 launch's NAME:=VALUE
      port: {default: /tmp/wrist_sim$(var namespace)/ttyWRIST, description: the emulated serial port}
    remappings: {/clock: clock}          # applied to every node (a node's own win)
    nodes:
      - name: wrist_sim                  # node name (also the log prefix); unique in the graph
        package: wrist_sim
        executable: sim_node
        params_files: [wrist_sim/config/wrist_sim.yaml]   # "<package>/<path in its share dir>" or absolute
        parameters: {use_sim_time: false}                  # overrides, applied after the files
        remappings: {/camera/image_raw: /sim/image}
        arguments: []                    # extra command-line arguments before --ros-args
        required: true                   # when it exits, the whole graph stops (default true)

``$(var NAME)`` anywhere in a node's entry is replaced by the argument's value (launch's substitution): as
text inside a longer string; as the YAML value itself when it is the whole string (``$(var use_sim_time)``
gives a bool), and a parameter whose value comes out null is left to the params files. ``namespace`` is
always an argument ("" = the root): every node goes under it, and with relative topic names the whole wrist
moves with it; ``$(var namespace)`` is "" or "/left", so paths can follow it too.
"""

from __future__ import annotations

import re
import shlex
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

NODE_KEYS = {
    "name",
    "package",
    "executable",
    "params_files",
    "parameters",
    "remappings",
    "arguments",
    "required",
}
GRAPH_KEYS = {"description", "arguments", "remappings", "nodes"}
NAME_PATTERN = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
VARIABLE = re.compile(r"\$\(var ([^)]*)\)")
NAMESPACE_DESCRIPTION = (
    "namespace of every node of the graph ('' = the root, e.g. /left): its topics, services and the paths "
    "that use $(var namespace) move with it"
)


class GraphError(ValueError):
    """A graph description that cannot be run; the message names the file, the node and the key."""


@dataclass(frozen=True)
class GraphArgument:
    name: str
    default: Any
    description: str = ""


@dataclass(frozen=True)
class NodeSpec:
    name: str
    package: str
    executable: str
    params_files: tuple[str, ...] = ()
    parameters: dict[str, Any] = field(default_factory=dict)
    remappings: dict[str, str] = field(default_factory=dict)
    arguments: tuple[str, ...] = ()
    required: bool = True
    namespace: str = ""  # "" (the root) or an absolute namespace such as "/left"


@dataclass(frozen=True)
class Graph:
    source: str
    description: str
    nodes: tuple[NodeSpec, ...]
    arguments: tuple[GraphArgument, ...] = ()
    values: dict[str, Any] = field(default_factory=dict)  # the arguments' values this graph was built with
    namespace: str = ""

    def node(self, name: str) -> NodeSpec:
        for spec in self.nodes:
            if spec.name == name:
                return spec
        raise GraphError(
            f"{self.source}: no node named '{name}' (nodes: {', '.join(n.name for n in self.nodes)})"
        )


def _expect(value: Any, kind: type | tuple[type, ...], where: str, expected: str) -> Any:
    if not isinstance(value, kind):
        raise GraphError(f"{where}: expected {expected}, got {type(value).__name__} {value!r}")
    return value


def normalize_namespace(namespace: str, where: str = "namespace") -> str:
    """ "" or "/" → "" (the root); "left", "/left/" → "/left". Each part must be a valid ROS name."""
    _expect(namespace, str, where, "a namespace such as /left (or '' for the root)")
    parts = [part for part in namespace.strip().split("/") if part]
    for part in parts:
        if not NAME_PATTERN.match(part):
            raise GraphError(
                f"{where}: '{namespace}' is not a valid namespace: '{part}' must be letters, digits and _, "
                "starting with a letter (e.g. /left or /lab/left)"
            )
    return "".join(f"/{part}" for part in parts)


def parse_argument_assignments(assignments: list[str], where: str = "arguments") -> dict[str, str]:
    """``["port:=/tmp/x", "namespace:=/left"]`` (ros2 launch's syntax) → ``{"port": "/tmp/x", ...}``."""
    values: dict[str, str] = {}
    for assignment in assignments:
        name, sep, value = assignment.partition(":=")
        if not sep or not NAME_PATTERN.match(name):
            raise GraphError(f"{where}: '{assignment}' is not NAME:=VALUE (e.g. namespace:=/left)")
        values[name] = value
    return values


def launch_graph(path: Path | str, configurations: dict[str, str], pushed_namespace: str = "") -> Graph:
    """The graph as ``ros2 launch`` starts it (launch/graph.launch.py; the same as graph_runner's):

    - each graph argument from the launch configuration of its name, an empty value meaning the graph's
      default (launch passes every declared argument, set or not);
    - the namespace joined onto one pushed by an including file's PushRosNamespace (an absolute one wins);
    - ``set``: overrides as graph_runner's --set, separated by spaces (``wrist_sim.seed=2 wrist_controller.kp=8``).
    """
    graph = load_graph(path)
    values = {
        argument.name: configurations[argument.name]
        for argument in graph.arguments
        if configurations.get(argument.name, "") != ""
    }
    namespace = values.get("namespace", "")
    if not namespace.startswith("/"):
        namespace = f"{pushed_namespace}/{namespace}"
    values["namespace"] = namespace
    overrides = shlex.split(configurations.get("set", ""))
    return with_overrides(load_graph(path, values), overrides)


def _arguments(data: Any, source: str) -> tuple[GraphArgument, ...]:
    declared = _expect(data, dict, f"{source}: 'arguments'", "a mapping NAME: {default, description}")
    arguments = [GraphArgument("namespace", "", NAMESPACE_DESCRIPTION)]
    for name, entry in declared.items():
        where = f"{source}: arguments.{name}"
        if not isinstance(name, str) or not NAME_PATTERN.match(name):
            raise GraphError(f"{where}: not a valid argument name (letters, digits, _)")
        if name == "namespace":
            raise GraphError(f"{where}: 'namespace' is built in (every graph has it); choose another name")
        _expect(entry, dict, where, "a mapping with 'default' (and 'description')")
        unknown = set(entry) - {"default", "description"}
        if unknown or "default" not in entry:
            raise GraphError(f"{where}: expected keys 'default' and 'description', got {sorted(entry)}")
        description = _expect(entry.get("description", ""), str, f"{where}.description", "a string")
        arguments.append(GraphArgument(name, entry["default"], description))
    return tuple(arguments)


def _value_text(value: Any) -> str:
    return "" if value is None else str(value).lower() if isinstance(value, bool) else str(value)


def substitute(value: Any, values: dict[str, Any], where: str) -> Any:
    """Replace ``$(var NAME)`` in strings (nested in lists and mappings) by the arguments' values."""
    if isinstance(value, dict):
        return {key: substitute(item, values, f"{where}.{key}") for key, item in value.items()}
    if isinstance(value, list):
        return [substitute(item, values, f"{where}[{i}]") for i, item in enumerate(value)]
    if not isinstance(value, str):
        return value

    def lookup(name: str) -> Any:
        if name not in values:
            raise GraphError(
                f"{where}: $(var {name}) names no argument of the graph (arguments: {', '.join(values)})"
            )
        return values[name]

    whole = VARIABLE.fullmatch(value)
    if whole:
        found = lookup(whole.group(1))
        if isinstance(found, str):
            try:
                found = yaml.safe_load(found) if found else None
            except yaml.YAMLError as error:
                raise GraphError(f"{where}: value {found!r} is not valid YAML: {error}") from None
        return found
    return VARIABLE.sub(lambda match: _value_text(lookup(match.group(1))), value)


def parse_graph(data: Any, source: str = "<graph>", arguments: dict[str, str] | None = None) -> Graph:
    """Validate a loaded YAML document and turn it into a :class:`Graph`, its arguments set to
    ``arguments`` (NAME → value as text, as given on a command line) or their defaults."""
    _expect(data, dict, source, "a mapping with a 'nodes' list")
    unknown = set(data) - GRAPH_KEYS
    if unknown:
        raise GraphError(f"{source}: unknown key(s) {sorted(unknown)}; expected {sorted(GRAPH_KEYS)}")
    declared = _arguments(data.get("arguments", {}), source)
    given = dict(arguments or {})
    names = [argument.name for argument in declared]
    strangers = sorted(set(given) - set(names))
    if strangers:
        raise GraphError(
            f"{source}: no argument named {', '.join(strangers)} (arguments of this graph: {', '.join(names)})"
        )
    namespace = normalize_namespace(given.get("namespace", ""), f"{source}: namespace")
    values: dict[str, Any] = {"namespace": namespace}
    for argument in declared[1:]:
        default = argument.default
        if isinstance(default, str):
            default = substitute(default, {"namespace": namespace}, f"{source}: arguments.{argument.name}")
        values[argument.name] = given.get(argument.name, default)
    common_remappings = _expect(data.get("remappings", {}), dict, f"{source}: 'remappings'", "a mapping")
    nodes_data = _expect(data.get("nodes"), list, f"{source}: 'nodes'", "a non-empty list of nodes")
    if not nodes_data:
        raise GraphError(f"{source}: 'nodes' is empty; a graph needs at least one node")
    nodes = []
    for index, entry in enumerate(nodes_data):
        where = f"{source}: nodes[{index}]"
        _expect(entry, dict, where, "a mapping with name, package and executable")
        unknown = set(entry) - NODE_KEYS
        if unknown:
            raise GraphError(
                f"{where}: unknown key(s) {sorted(unknown)}; expected some of {sorted(NODE_KEYS)}"
            )
        entry = substitute(entry, values, where)
        for key in ("name", "package", "executable"):
            value = _expect(entry.get(key), str, f"{where}.{key}", "a string")
            if key != "executable" and not NAME_PATTERN.match(value):
                raise GraphError(f"{where}.{key}: '{value}' is not a valid ROS name (letters, digits, _)")
        params_files = _expect(
            entry.get("params_files", []), list, f"{where}.params_files", "a list of paths"
        )
        for path in params_files:
            _expect(path, str, f"{where}.params_files", "paths as strings")
        parameters = _expect(entry.get("parameters", {}), dict, f"{where}.parameters", "a mapping")
        # An argument left null leaves the parameter to the params files (e.g. the controller YAML's mode).
        parameters = {key: value for key, value in parameters.items() if value is not None}
        remappings = _expect(entry.get("remappings", {}), dict, f"{where}.remappings", "a mapping from: to")
        remappings = {**common_remappings, **remappings}
        for source_name, target in remappings.items():
            _expect(source_name, str, f"{where}.remappings", "topic names as strings")
            _expect(target, str, f"{where}.remappings['{source_name}']", "a topic name")
        node_arguments = _expect(entry.get("arguments", []), list, f"{where}.arguments", "a list of strings")
        required = _expect(entry.get("required", True), bool, f"{where}.required", "true or false")
        nodes.append(
            NodeSpec(
                name=entry["name"],
                package=entry["package"],
                executable=entry["executable"],
                params_files=tuple(params_files),
                parameters=dict(parameters),
                remappings=dict(remappings),
                arguments=tuple(str(a) for a in node_arguments),
                required=required,
                namespace=namespace,
            )
        )
    node_names = [n.name for n in nodes]
    duplicates = sorted({n for n in node_names if node_names.count(n) > 1})
    if duplicates:
        raise GraphError(f"{source}: node name(s) {duplicates} appear more than once")
    description = _expect(data.get("description", ""), str, f"{source}: 'description'", "a string")
    return Graph(
        source=source,
        description=description,
        nodes=tuple(nodes),
        arguments=declared,
        values=values,
        namespace=namespace,
    )


def load_graph(path: Path | str, arguments: dict[str, str] | None = None) -> Graph:
    """Read and validate a graph YAML file, its arguments set (see :func:`parse_graph`)."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise GraphError(f"graph file {path} does not exist") from None
    except yaml.YAMLError as error:
        raise GraphError(f"{path}: not valid YAML: {error}") from None
    return parse_graph(data, str(path), arguments)


def with_overrides(graph: Graph, overrides: list[str]) -> Graph:
    """Apply ``node.param=value`` overrides (value parsed as YAML) to a graph."""
    nodes = {spec.name: spec for spec in graph.nodes}
    for override in overrides:
        target, sep, value_text = override.partition("=")
        node_name, dot, parameter = target.partition(".")
        if not sep or not dot or not parameter:
            raise GraphError(f"override '{override}': expected NODE.PARAMETER=VALUE, e.g. wrist_sim.rate=100")
        if node_name not in nodes:
            raise GraphError(f"override '{override}': no node '{node_name}' in {graph.source}")
        try:
            value = yaml.safe_load(value_text)
        except yaml.YAMLError as error:
            raise GraphError(f"override '{override}': value is not valid YAML: {error}") from None
        spec = nodes[node_name]
        nodes[node_name] = replace(spec, parameters={**spec.parameters, parameter: value})
    return replace(graph, nodes=tuple(nodes[s.name] for s in graph.nodes))


def resolve_share_path(path: str, share_directory) -> Path:
    """``<package>/<relative path>`` → that file in the package's share directory; absolute paths stay."""
    if Path(path).is_absolute():
        return Path(path)
    package, _, relative = path.partition("/")
    if not relative:
        raise GraphError(
            f"params file '{path}': expected '<package>/<path in its share dir>' or an absolute path"
        )
    return Path(share_directory(package)) / relative


def ros_arguments(spec: NodeSpec, params_files: list[Path], overrides_file: Path | None) -> list[str]:
    """The ``--ros-args`` part of a node's command line."""
    args = ["--ros-args", "-r", f"__node:={spec.name}"]
    if spec.namespace:
        args += ["-r", f"__ns:={spec.namespace}"]
    for path in params_files:
        args += ["--params-file", str(path)]
    if overrides_file is not None:
        args += ["--params-file", str(overrides_file)]
    for source_name, target in spec.remappings.items():
        args += ["-r", f"{source_name}:={target}"]
    return args


def fully_qualified_name(spec: NodeSpec) -> str:
    return f"{spec.namespace}/{spec.name}"


def overrides_yaml(spec: NodeSpec) -> str:
    """A params file holding a node's inline parameters (exact YAML types, unlike ``-p`` strings), keyed by
    the node's fully qualified name (a bare node name matches only a node in the root namespace)."""
    key = fully_qualified_name(spec) if spec.namespace else spec.name
    return yaml.safe_dump({key: {"ros__parameters": spec.parameters}}, sort_keys=False)


def namespaced_params_yaml(path: Path, namespace: str) -> str:
    """A params file with its bare node-name keys (``wrist_controller:``) put under ``namespace``: ROS
    applies such a key only to a node of that name in the root namespace, so under /left its values would
    be dropped without a word (nav2's RewrittenYaml(root_key=) does the same). Keys that are already
    absolute or wildcards (``/**``) stay."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as error:
        raise GraphError(f"params file {path}: cannot be read as YAML: {error}") from None
    if not isinstance(data, dict):
        raise GraphError(f"params file {path}: expected a mapping of node names to ros__parameters")
    return yaml.safe_dump(
        {(key if str(key).startswith("/") else f"{namespace}/{key}"): value for key, value in data.items()},
        sort_keys=False,
    )
