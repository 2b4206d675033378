"""ros2 launch wrist_bringup rig.launch.py [NAME:=VALUE ...]: the graph of graphs/rig.yaml (see graph.launch.py).

Its arguments are the graph file's (ros2 launch wrist_bringup rig.launch.py --show-args), plus namespace
and set; an empty value keeps the graph's default.
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource

from wrist_bringup.graph import load_graph

GRAPH = "rig"


def generate_launch_description():
    share = Path(get_package_share_directory("wrist_bringup"))
    graph = load_graph(share / "graphs" / f"{GRAPH}.yaml")
    declared = [
        DeclareLaunchArgument(
            argument.name,
            default_value="",
            description=f"{argument.description} (default: {argument.default!r})",
        )
        for argument in graph.arguments
        if argument.name != "namespace"
    ]
    include = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(str(share / "launch" / "graph.launch.py")),
        launch_arguments={"graph": GRAPH}.items(),
    )
    return LaunchDescription([*declared, include])
