"""Graph descriptions: validation with errors that name the problem, overrides, command lines."""

from pathlib import Path

import pytest
import yaml

from wrist_bringup.graph import (
    GraphError,
    launch_graph,
    load_graph,
    namespaced_params_yaml,
    normalize_namespace,
    overrides_yaml,
    parse_argument_assignments,
    parse_graph,
    resolve_share_path,
    ros_arguments,
    with_overrides,
)

GRAPHS = Path(__file__).parents[1] / "graphs"
MINIMAL = {"nodes": [{"name": "wrist_sim", "package": "wrist_sim", "executable": "sim_node"}]}


@pytest.mark.parametrize("graph_file", sorted(GRAPHS.glob("*.yaml")), ids=lambda p: p.stem)
def test_shipped_graphs_are_valid(graph_file):
    graph = load_graph(graph_file)
    assert graph.nodes


def test_minimal_graph_gets_defaults():
    node = parse_graph(MINIMAL).nodes[0]
    assert node.required is True
    assert node.parameters == {} and node.params_files == ()


def test_missing_nodes_is_refused():
    with pytest.raises(GraphError, match="'nodes'"):
        parse_graph({"description": "x"})


def test_unknown_node_key_is_named():
    data = {"nodes": [{**MINIMAL["nodes"][0], "param": {}}]}
    with pytest.raises(GraphError, match=r"nodes\[0\]: unknown key\(s\) \['param'\]"):
        parse_graph(data)


def test_missing_executable_is_named():
    data = {"nodes": [{"name": "a", "package": "wrist_sim"}]}
    with pytest.raises(GraphError, match=r"nodes\[0\]\.executable: expected a string"):
        parse_graph(data)


def test_invalid_node_name_is_refused():
    data = {"nodes": [{**MINIMAL["nodes"][0], "name": "wrist-sim"}]}
    with pytest.raises(GraphError, match="not a valid ROS name"):
        parse_graph(data)


def test_duplicate_node_names_are_refused():
    with pytest.raises(GraphError, match="more than once"):
        parse_graph({"nodes": MINIMAL["nodes"] * 2})


def test_required_must_be_boolean():
    data = {"nodes": [{**MINIMAL["nodes"][0], "required": "yes"}]}
    with pytest.raises(GraphError, match="required: expected true or false"):
        parse_graph(data)


def test_invalid_yaml_file_is_reported(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("nodes: [\n")
    with pytest.raises(GraphError, match="not valid YAML"):
        load_graph(bad)


def test_missing_file_is_reported(tmp_path):
    with pytest.raises(GraphError, match="does not exist"):
        load_graph(tmp_path / "absent.yaml")


def test_override_sets_typed_value():
    graph = with_overrides(parse_graph(MINIMAL), ["wrist_sim.real_time_factor=2.5", "wrist_sim.name=abc"])
    assert graph.nodes[0].parameters == {"real_time_factor": 2.5, "name": "abc"}


@pytest.mark.parametrize("override", ["wrist_sim=1", "real_time_factor", "other.x=1"])
def test_bad_override_is_refused(override):
    with pytest.raises(GraphError, match="override"):
        with_overrides(parse_graph(MINIMAL), [override])


def test_share_path_resolution():
    assert resolve_share_path("pkg/config/a.yaml", lambda p: f"/share/{p}") == Path(
        "/share/pkg/config/a.yaml"
    )
    assert resolve_share_path("/abs/a.yaml", lambda p: "unused") == Path("/abs/a.yaml")
    with pytest.raises(GraphError, match="expected '<package>/<path"):
        resolve_share_path("pkg", lambda p: "unused")


def test_ros_arguments_name_the_node_and_keep_order():
    spec = parse_graph(
        {"nodes": [{**MINIMAL["nodes"][0], "remappings": {"/a": "/b"}, "parameters": {"x": 1}}]}
    ).nodes[0]
    args = ros_arguments(spec, [Path("/p/defaults.yaml")], Path("/tmp/o.yaml"))
    assert args == [
        "--ros-args", "-r", "__node:=wrist_sim",
        "--params-file", "/p/defaults.yaml", "--params-file", "/tmp/o.yaml",
        "-r", "/a:=/b",
    ]  # fmt: skip
    assert yaml.safe_load(overrides_yaml(spec)) == {"wrist_sim": {"ros__parameters": {"x": 1}}}


# -- arguments and namespaces ------------------------------------------------------------------------------
WITH_ARGUMENTS = {
    "arguments": {
        "port": {"default": "/tmp/sim$(var namespace)/tty", "description": "the port"},
        "mode": {"default": None, "description": "the law"},
        "use_sim_time": {"default": True, "description": "sim time"},
    },
    "remappings": {"/clock": "clock"},
    "nodes": [
        {
            "name": "wrist_sim",
            "package": "wrist_sim",
            "executable": "sim_node",
            "parameters": {"link_path": "$(var port)", "mode": "$(var mode)", "clock": "$(var use_sim_time)"},
            "remappings": {"wrist/joint_states": "sim/tracker/joint_states"},
        }
    ],
}


def test_arguments_take_their_defaults_and_a_null_leaves_the_parameter_to_the_params_files():
    graph = parse_graph(WITH_ARGUMENTS)
    node = graph.nodes[0]
    assert node.parameters == {"link_path": "/tmp/sim/tty", "clock": True}
    assert node.namespace == "" and graph.values["namespace"] == ""
    assert [a.name for a in graph.arguments] == ["namespace", "port", "mode", "use_sim_time"]


def test_given_arguments_are_typed_like_yaml_and_the_namespace_moves_the_default_port():
    node = parse_graph(WITH_ARGUMENTS, arguments={"namespace": "left", "use_sim_time": "false"}).nodes[0]
    assert node.namespace == "/left"
    assert node.parameters == {"link_path": "/tmp/sim/left/tty", "clock": False}
    node = parse_graph(WITH_ARGUMENTS, arguments={"mode": "pid", "port": "/dev/x"}).nodes[0]
    assert node.parameters["mode"] == "pid" and node.parameters["link_path"] == "/dev/x"


def test_graph_remappings_reach_every_node_and_a_node_keeps_its_own():
    node = parse_graph(WITH_ARGUMENTS).nodes[0]
    assert node.remappings == {"/clock": "clock", "wrist/joint_states": "sim/tracker/joint_states"}


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"nobody": "1"}, r"no argument named nobody \(arguments of this graph: namespace, port, mode"),
        ({"namespace": "/left/1x"}, "'1x' must be letters, digits and _"),
    ],
)
def test_bad_arguments_are_named(arguments, message):
    with pytest.raises(GraphError, match=message):
        parse_graph(WITH_ARGUMENTS, arguments=arguments)


def test_an_undeclared_variable_is_named_with_where_it_is():
    data = {"nodes": [{**MINIMAL["nodes"][0], "parameters": {"x": "$(var porrt)"}}]}
    with pytest.raises(GraphError, match=r"nodes\[0\]\.parameters\.x: \$\(var porrt\) names no argument"):
        parse_graph(data)


def test_namespace_is_built_in_and_cannot_be_redeclared():
    data = {**MINIMAL, "arguments": {"namespace": {"default": "/x"}}}
    with pytest.raises(GraphError, match="'namespace' is built in"):
        parse_graph(data)


@pytest.mark.parametrize(
    ("given", "expected"), [("", ""), ("/", ""), ("left", "/left"), ("/lab/left/", "/lab/left")]
)
def test_namespaces_are_normalised(given, expected):
    assert normalize_namespace(given) == expected


def test_argument_assignments_use_launch_syntax():
    assert parse_argument_assignments(["port:=/a:=b", "mode:=pid"]) == {"port": "/a:=b", "mode": "pid"}
    with pytest.raises(GraphError, match="'port=/a' is not NAME:=VALUE"):
        parse_argument_assignments(["port=/a"])


def test_a_namespaced_node_gets_its_namespace_and_params_keyed_by_its_full_name(tmp_path):
    spec = parse_graph({**WITH_ARGUMENTS}, arguments={"namespace": "/left"}).nodes[0]
    assert ros_arguments(spec, [], None)[:5] == ["--ros-args", "-r", "__node:=wrist_sim", "-r", "__ns:=/left"]
    assert set(yaml.safe_load(overrides_yaml(spec))) == {"/left/wrist_sim"}
    # A bare node-name key applies only in the root namespace: it is put under the namespace; others stay.
    params = tmp_path / "p.yaml"
    params.write_text("wrist_sim:\n  ros__parameters: {a: 1}\n/**:\n  ros__parameters: {b: 2}\n")
    assert yaml.safe_load(namespaced_params_yaml(params, "/left")) == {
        "/left/wrist_sim": {"ros__parameters": {"a": 1}},
        "/**": {"ros__parameters": {"b": 2}},
    }


def test_the_shipped_sim_graph_moves_its_port_and_clock_with_the_namespace():
    graph = load_graph(GRAPHS / "sim.yaml", {"namespace": "/left"})
    assert graph.node("wrist_sim").parameters["link_path"] == "/tmp/wrist_sim/left/ttyWRIST"
    assert graph.node("wrist_driver").parameters["port"] == "/tmp/wrist_sim/left/ttyWRIST"
    assert all(node.remappings["/clock"] == "clock" for node in graph.nodes)
    assert all(node.namespace == "/left" for node in graph.nodes)


def test_launch_takes_the_same_arguments_as_the_runner(tmp_path):
    path = tmp_path / "g.yaml"
    path.write_text(yaml.safe_dump(WITH_ARGUMENTS))
    # launch passes every declared argument: empty ones keep the graph's defaults
    configurations = {"graph": str(path), "namespace": "", "port": "", "mode": "pid", "use_sim_time": ""}
    graph = launch_graph(path, {**configurations, "set": "wrist_sim.seed=3 wrist_sim.name='a b'"})
    node = graph.nodes[0]
    assert node.namespace == ""
    assert node.parameters == {
        "link_path": "/tmp/sim/tty", "mode": "pid", "clock": True, "seed": 3, "name": "a b",
    }  # fmt: skip
    assert graph == with_overrides(
        load_graph(path, {"mode": "pid"}), ["wrist_sim.seed=3", "wrist_sim.name=a b"]
    )


@pytest.mark.parametrize(
    ("pushed", "given", "expected"),
    [("", "/left", "/left"), ("/lab", "left", "/lab/left"), ("/lab", "", "/lab"), ("/lab", "/left", "/left")],
)
def test_launch_joins_the_namespace_onto_a_pushed_one(tmp_path, pushed, given, expected):
    path = tmp_path / "g.yaml"
    path.write_text(yaml.safe_dump(WITH_ARGUMENTS))
    graph = launch_graph(path, {"namespace": given}, pushed_namespace=pushed)
    assert graph.namespace == expected
    assert graph.nodes[0].parameters["link_path"] == f"/tmp/sim{expected}/tty"


def test_launch_files_declare_the_graph_arguments_the_runner_has():
    """sim/rig.launch.py declare what their graph file declares (read from it), graph.launch.py the rest."""
    launch = Path(__file__).parents[1] / "launch"
    for name in ("sim", "rig"):
        text = (launch / f"{name}.launch.py").read_text()
        assert f'GRAPH = "{name}"' in text and "load_graph(" in text and "graph.arguments" in text
        # its include scoped, so graph.launch.py's configurations do not leak into a file including this one
        assert "GroupAction([fixed_graph, include], scoped=True" in text
    text = (launch / "graph.launch.py").read_text()
    for argument in ("graph", "namespace", "set"):
        assert (
            f'DeclareLaunchArgument(\n            "{argument}"' in text
            or f'DeclareLaunchArgument("{argument}"' in text
        )
    assert "launch_graph(" in text
    # a missing params file is an error, as in graph_runner (launch_ros alone would warn and drop it)
    assert "is_file()" in text and "GraphError(" in text
