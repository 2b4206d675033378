"""graph_runner: start a graph of node processes from one YAML file, without ros2 launch.

    graph_runner sim                       # a graph shipped in wrist_bringup/graphs/sim.yaml
    graph_runner sim namespace:=/left mode:=pid   # the graph's arguments, as ros2 launch takes them
    graph_runner sim --show-args           # which arguments a graph has
    graph_runner path/to/graph.yaml --set wrist_sim.real_time_factor=2.0 --duration 30

Logs of every node stream to stdout with the node's name as prefix. Ctrl-C (or SIGTERM) stops all nodes;
so does the exit of a node marked required. Exit code 0 when the graph was stopped on request and every node
stopped cleanly; 1 when a node failed; 2 for a bad graph or command line.
"""

from __future__ import annotations

import argparse
import signal
import sys
import tempfile
from pathlib import Path

from wrist_bringup.graph import (
    Graph,
    GraphError,
    load_graph,
    namespaced_params_yaml,
    overrides_yaml,
    parse_argument_assignments,
    resolve_share_path,
    ros_arguments,
    with_overrides,
)
from wrist_bringup.runner import ChildSpec, GraphProcesses, install_stop_handlers


def _share_directory(package: str) -> str:
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        return get_package_share_directory(package)
    except PackageNotFoundError:
        raise GraphError(
            f"package '{package}' is not in the ament index: build the workspace (make setup) and "
            "source ros_ws/install/setup.bash (or tools/env.sh)"
        ) from None


def _executable(package: str, executable: str) -> Path:
    from ament_index_python.packages import get_package_prefix

    _share_directory(package)  # a missing package gets the explanatory error
    path = Path(get_package_prefix(package)) / "lib" / package / executable
    if not path.exists():
        raise GraphError(f"package '{package}' has no executable '{executable}' (looked for {path})")
    return path


def graph_path(name_or_path: str) -> Path:
    """A graph file path, or the name of a graph shipped in wrist_bringup's share/graphs."""
    candidate = Path(name_or_path)
    if candidate.suffix in (".yaml", ".yml") or candidate.exists():
        return candidate
    shipped = Path(_share_directory("wrist_bringup")) / "graphs" / f"{name_or_path}.yaml"
    if not shipped.exists():
        available = sorted(p.stem for p in shipped.parent.glob("*.yaml"))
        raise GraphError(
            f"no graph named '{name_or_path}' (shipped graphs: {', '.join(available) or 'none'})"
        )
    return shipped


def child_specs(graph: Graph, workdir: Path) -> list[ChildSpec]:
    """Command lines for every node of the graph (inline parameters written to params files in workdir)."""
    children = []
    for spec in graph.nodes:
        params_files = [resolve_share_path(p, _share_directory) for p in spec.params_files]
        for path in params_files:
            if not path.exists():
                raise GraphError(f"{graph.source}: node {spec.name}: params file {path} does not exist")
        if spec.namespace:
            namespaced = []
            for index, path in enumerate(params_files):
                namespaced.append(workdir / f"{spec.name}.params-{index}.yaml")
                namespaced[-1].write_text(namespaced_params_yaml(path, spec.namespace))
            params_files = namespaced
        overrides = None
        if spec.parameters:
            overrides = workdir / f"{spec.name}.overrides.yaml"
            overrides.write_text(overrides_yaml(spec))
        command = [str(_executable(spec.package, spec.executable)), *spec.arguments]
        command += ros_arguments(spec, params_files, overrides)
        children.append(ChildSpec(spec.name, command, spec.required))
    return children


def show_arguments(graph: Graph) -> str:
    """The graph's arguments, their descriptions and values, as ``ros2 launch --show-args`` lists them."""
    lines = [f"Arguments of {graph.source} (pass arguments as '<name>:=<value>'):"]
    for argument in graph.arguments:
        default = "null: the params files' value" if argument.default is None else repr(argument.default)
        lines += [
            "",
            f"    '{argument.name}':",
            f"        {argument.description}",
            f"        (default: {default}; here: {graph.values[argument.name]!r})",
        ]
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="graph_runner", description=__doc__.split("\n\n")[0])
    parser.add_argument("graph", help="a graph YAML file, or the name of a graph shipped in wrist_bringup")
    parser.add_argument(
        "arguments", nargs="*", metavar="NAME:=VALUE", help="the graph's arguments (see --show-args)"
    )
    parser.add_argument("--show-args", action="store_true", help="list the graph's arguments and exit")
    parser.add_argument(
        "--set", action="append", default=[], metavar="NODE.PARAM=VALUE", help="override a parameter"
    )
    parser.add_argument("--duration", type=float, default=None, help="stop the graph after this many seconds")
    parser.add_argument("--stop-timeout", type=float, default=10.0, help="seconds between SIGINT and SIGKILL")
    parser.add_argument("--dry-run", action="store_true", help="print the command lines and exit")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_intermixed_args(argv)
    if args.duration is not None and args.duration <= 0:
        print(f"graph_runner: --duration must be > 0 s, got {args.duration}", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="graph-runner-") as workdir:
        try:
            values = parse_argument_assignments(args.arguments, "graph_runner")
            graph = with_overrides(load_graph(graph_path(args.graph), values), args.set)
            children = child_specs(graph, Path(workdir))
        except GraphError as error:
            print(f"graph_runner: {error}", file=sys.stderr)
            return 2
        if args.show_args:
            print(show_arguments(graph))
            return 0
        if args.dry_run:
            for child in children:
                print(" ".join(child.command))
            return 0
        processes = GraphProcesses(children, stop_timeout=args.stop_timeout)
        install_stop_handlers(processes.request_stop)
        processes.start()
        processes.wait(args.duration)
        print(f"graph: stopping ({processes.stop_reason})", flush=True)
        results = processes.stop()
        # The graph is down. A second Ctrl-C (or a supervisor's repeated SIGINT) arriving while Python
        # finalises, after it restored the default handlers, killed the runner with -2 though every node had
        # exited 0 (tests/test_namespaces.py, twice): from here on there is nothing left to stop.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
    failed = [r for r in results if r.killed or (r.returncode not in (0, None))]
    for result in results:
        state = "killed" if result.killed else f"exit code {result.returncode}"
        print(f"graph: {result.name}: {state}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
