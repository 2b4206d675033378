"""The graph runner's and the demo's command lines refuse bad input with a message, before starting anything."""

import pytest

from wrist_bringup import demo, graph_runner


def test_runner_refuses_a_non_positive_duration(capsys):
    assert graph_runner.main(["sim", "--duration", "-1"]) == 2
    assert "--duration must be > 0 s" in capsys.readouterr().err


def test_runner_names_an_unknown_graph(capsys):
    assert graph_runner.main(["no_such_graph"]) == 2
    assert "no graph named 'no_such_graph'" in capsys.readouterr().err


def test_runner_names_a_bad_override(capsys):
    assert graph_runner.main(["sim", "--set", "nobody.x=1", "--dry-run"]) == 2
    assert "no node 'nobody'" in capsys.readouterr().err


def test_runner_dry_run_prints_every_node_command(capsys):
    assert graph_runner.main(["sim", "--dry-run", "--set", "wrist_controller.mode=pid"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 5
    assert all("--ros-args -r __node:=" in line for line in lines)


def test_runner_takes_the_graphs_arguments_as_ros2_launch_does(capsys):
    argv = ["sim", "namespace:=/left", "--dry-run", "mode:=pid", "port:=/tmp/left/tty"]
    assert graph_runner.main(argv) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert all("-r __ns:=/left" in line and "-r /clock:=clock" in line for line in lines)


def test_runner_shows_the_graphs_arguments(capsys):
    assert graph_runner.main(["sim", "--show-args", "namespace:=/right"]) == 0
    out = capsys.readouterr().out
    for name in ("'namespace'", "'port'", "'mode'", "'use_sim_time'"):
        assert name in out
    assert "here: '/tmp/wrist_sim/right/ttyWRIST'" in out


def test_runner_names_an_unknown_argument(capsys):
    assert graph_runner.main(["sim", "prot:=/tmp/x", "--dry-run"]) == 2
    assert "no argument named prot" in capsys.readouterr().err


def test_runner_names_an_invalid_graph_file(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("nodes:\n  - name: x\n")
    assert graph_runner.main([str(bad)]) == 2
    assert "nodes[0].package: expected a string" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--motions", "twist"], "unknown motion"),
        (["--amplitude-deg", "60"], "--amplitude-deg must be in (0, 50]"),
        (["--controllers", "lqr"], "unknown controller(s) ['lqr']"),
        (["--plants", "stiff"], "unknown plant(s) ['stiff']"),
        (["--profiles", "ramp"], "unknown profile(s) ['ramp']"),
        (["--real-time-factor", "-1"], "--real-time-factor must be >= 0"),
        (["--set", "nonode.x=1"], "--set: override 'nonode.x=1': no node 'nonode'"),
        (["--set", "wrist_controller"], "expected NODE.PARAMETER=VALUE"),
    ],
)
def test_demo_refuses_bad_flags(argv, message, capsys):
    assert demo.main(argv) == 2
    assert message in capsys.readouterr().err
