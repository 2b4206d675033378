"""ros2 launch wrist_bringup rig.launch.py [NAME:=VALUE ...]: the graph of graphs/rig.yaml (see graph.launch.py).

Its arguments are the graph file's (ros2 launch wrist_bringup rig.launch.py --show-args), plus namespace
and set; an empty value keeps the graph's default. Including it more than once (e.g. two namespaces), put each
include in a GroupAction: launch's includes share one scope, so a port or set given to the first would carry
over to the next.
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction, IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource

from wrist_bringup.graph import load_graph

GRAPH = "rig"


def _description(argument) -> str:
    """The graph's description of an argument and what an empty value (its default here) gives."""
    if argument.default == "":  # namespace: the root
        return argument.description
    if argument.default is None:
        text = "null: the params files' value"
    elif isinstance(argument.default, bool):
        text = str(argument.default).lower()
    else:
        text = repr(argument.default)
    return f"{argument.description} (empty: the graph's default, {text})"


def generate_launch_description():
    share = Path(get_package_share_directory("wrist_bringup"))
    graph = load_graph(share / "graphs" / f"{GRAPH}.yaml")
    declared = [
        DeclareLaunchArgument(
            argument.name,
            default_value="",
            description=_description(argument),
        )
        for argument in graph.arguments
    ]
    # Declared before the include's own, so --show-args shows this file's graph, not graph.launch.py's default.
    fixed_graph = DeclareLaunchArgument(
        "graph",
        default_value=GRAPH,
        description=f"fixed: this file starts graphs/{GRAPH}.yaml (graph.launch.py graph:=NAME for another)",
    )
    include = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(str(share / "launch" / "graph.launch.py")),
        launch_arguments={"graph": GRAPH}.items(),
    )
    # Scoped: graph and graph.launch.py's configurations do not leak into a file including this one.
    return LaunchDescription([*declared, GroupAction([fixed_graph, include], scoped=True, forwarding=True)])
