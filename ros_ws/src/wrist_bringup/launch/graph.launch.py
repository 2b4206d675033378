"""ros2 launch wrist_bringup graph.launch.py graph:=sim namespace:=/left port:=/tmp/left/tty mode:=pid

Starts the nodes of a graph YAML (wrist_bringup/graphs/<graph>.yaml, or a path) with launch_ros, reading
the same file as the launch-free ``graph_runner`` and through the same code (wrist_bringup.graph.launch_graph),
so both start the same graph with the same arguments: the graph's own (``graph_runner GRAPH --show-args``;
sim.launch.py and rig.launch.py declare them), ``namespace`` (or an including file's PushRosNamespace), and
``set:="NODE.PARAM=VALUE ..."`` for any parameter.
"""

import shutil
import tempfile
from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, RegisterEventHandler, Shutdown
from launch.event_handlers import OnShutdown
from launch_ros.actions import Node

from wrist_bringup.graph import GraphError, launch_graph, namespaced_params_yaml, resolve_share_path


def graph_file(name: str) -> Path:
    path = Path(name)
    if path.suffix in (".yaml", ".yml"):
        return path
    return Path(get_package_share_directory("wrist_bringup")) / "graphs" / f"{name}.yaml"


def _nodes(context):
    configurations = dict(context.launch_configurations)
    graph = launch_graph(
        graph_file(configurations.get("graph", "sim")),
        configurations,
        configurations.get("ros_namespace", ""),
    )
    workdir = None  # the namespaced params files, removed when launch shuts down
    actions = []
    for spec in graph.nodes:
        parameters = []
        for index, name in enumerate(spec.params_files):
            path = resolve_share_path(name, get_package_share_directory)
            if not path.is_file():  # launch_ros would only warn and start the node without it
                raise GraphError(f"{graph.source}: node {spec.name}: params file {path} does not exist")
            if spec.namespace:  # bare node-name keys apply only in the root namespace
                if workdir is None:
                    workdir = Path(tempfile.mkdtemp(prefix="wrist-launch-"))
                rewritten = workdir / f"{spec.name}.params-{index}.yaml"
                rewritten.write_text(namespaced_params_yaml(path, spec.namespace))
                path = rewritten
            parameters.append(str(path))
        if spec.parameters:
            parameters.append(spec.parameters)
        actions.append(
            Node(
                package=spec.package,
                executable=spec.executable,
                name=spec.name,
                namespace=spec.namespace or "/",
                parameters=parameters,
                remappings=list(spec.remappings.items()),
                arguments=list(spec.arguments),
                output="screen",
                on_exit=Shutdown() if spec.required else None,
            )
        )
    if workdir is not None:
        actions.append(
            RegisterEventHandler(
                OnShutdown(on_shutdown=lambda event, context: shutil.rmtree(workdir, ignore_errors=True))
            )
        )
    return actions


def graph_arguments():
    """The arguments every graph has; a graph's own are declared by its launch file (sim, rig)."""
    return [
        DeclareLaunchArgument("graph", default_value="sim", description="graph name or YAML path"),
        DeclareLaunchArgument(
            "namespace", default_value="", description="namespace of every node ('' = the root, e.g. /left)"
        ),
        DeclareLaunchArgument(
            "set",
            default_value="",
            description="parameter overrides 'NODE.PARAM=VALUE ...' (as graph_runner --set)",
        ),
    ]


def generate_launch_description():
    return LaunchDescription([*graph_arguments(), OpaqueFunction(function=_nodes)])
