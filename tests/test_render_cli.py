"""`mcaframe graph`: from a code target to a file, and the path for machines without `dot`."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from test_render_support import LEAVES, NODE_CLUSTER, parse_dot

import mcaframe.render.writer as writer
from mcaframe import AlgebraicLoopError, Group, Module
from mcaframe.cli import main
from mcaframe.render import structure_graph, write_graph

TARGET = "test_render_support:build_robot"
TESTS = Path(__file__).resolve().parent
needs_dot = pytest.mark.skipif(shutil.which("dot") is None, reason="needs graphviz 'dot'")


def test_dash_prints_the_dot_of_a_code_target(capsys):
    assert main(["graph", TARGET, "-o", "-"]) == 0
    graph = parse_dot(capsys.readouterr().out)
    assert set(graph.nodes) == set(NODE_CLUSTER)


def test_depth_group_and_ports_reach_the_renderer(tmp_path, capsys):
    out = tmp_path / "arm.dot"
    assert main(["graph", TARGET, "-o", str(out), "--group", "arm", "--ports"]) == 0
    graph = parse_dot(out.read_text())
    assert set(graph.subgraph_parent) == {"cluster_robot/arm"}
    assert any(e.attrs.get("tailport", "").startswith("so_") for e in graph.edges)
    assert main(["graph", TARGET, "-o", str(out), "--depth", "1"]) == 0
    assert set(parse_dot(out.read_text()).nodes) == {"robot/coord", "robot/arm", "robot/head"}
    assert capsys.readouterr().out.count("wrote ") == 2


@needs_dot
def test_svg_file_from_a_code_target(tmp_path, capsys):
    out = tmp_path / "robot.svg"
    assert main(["graph", TARGET, "-o", str(out)]) == 0
    text = out.read_text()
    assert text.lstrip().startswith("<?xml") and "</svg>" in text
    for path in LEAVES:
        assert f">{path.rsplit('/', 1)[-1]}</text>" in text, path
    assert capsys.readouterr().out.strip() == f"wrote {out} (6 modules, 13 edges)"


def test_without_dot_the_writer_keeps_the_dot_file(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(writer, "find_dot", lambda: None)
    structure = __import__("test_render_support").build_robot().compile().structure()
    written = write_graph(structure_graph(structure), tmp_path / "robot.png")
    assert written == tmp_path / "robot.dot" and not (tmp_path / "robot.png").exists()
    assert set(parse_dot(written.read_text()).nodes) == set(NODE_CLUSTER)
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and "apt-get install graphviz" in lines[0]


def test_without_dot_on_path_the_command_exits_0_with_one_hint(tmp_path):
    """A real bare machine: a PATH with no `dot` at all, the command in its own process."""
    empty = tmp_path / "bin"
    empty.mkdir()
    env = {**os.environ, "PATH": str(empty), "PYTHONPATH": str(TESTS)}
    result = subprocess.run(
        [sys.executable, "-m", "mcaframe", "graph", TARGET, "-o", "robot.svg"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120,
    )
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert "robot.dot" in lines[0] and "apt-get install graphviz" in lines[0]
    assert result.stdout == ""
    assert not (tmp_path / "robot.svg").exists()
    assert set(parse_dot((tmp_path / "robot.dot").read_text()).nodes) == set(NODE_CLUSTER)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["graph", "no_such_package.mod:factory"], "cannot import"),
        (["graph", TARGET, "--at", "1.5"], "--at 1.5 needs a log"),
        (["graph", TARGET, "-o", "robot.jpeg"], "unknown suffix .jpeg"),
        (["graph", TARGET, "--group", "legs", "-o", "-"], "no module 'legs'"),
        (["graph", "missing.mcap"], "no such log file"),
    ],
)
def test_user_errors_are_one_message(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert message in err and err.startswith("mcaframe: error:") and "Traceback" not in err


def test_negative_depth_is_an_argument_error(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["graph", TARGET, "--depth", "-1"])
    assert exit_info.value.code == 2
    assert "--depth must be >= 0" in capsys.readouterr().err


class Echo(Module):
    """Passes x to y (two of them in a ring make an algebraic loop)."""

    sensor_inputs = ("x",)
    sensor_outputs = ("y",)


def build_loop() -> Group:
    ring = Group("ring")
    a, b = ring.add(Echo("a")), ring.add(Echo("b"))
    ring.sensor_edge(a, b, {"y": "x"})
    ring.sensor_edge(b, a, {"y": "x"})
    return ring


def test_a_group_that_does_not_compile_is_drawn_as_declared(capsys):
    with pytest.raises(AlgebraicLoopError):
        build_loop().compile()
    assert main(["graph", "test_render_cli:build_loop", "-o", "-"]) == 0
    captured = capsys.readouterr()
    assert "does not compile" in captured.err and "ring/a" in captured.err
    graph = parse_dot(captured.out)
    assert sorted(e.flow for e in graph.edges) == [("ring/a", "ring/b"), ("ring/b", "ring/a")]


def test_a_graph_or_net_drawing_that_cannot_be_written_is_one_line(capsys):
    from mcaframe.cli import main

    assert main(["graph", "example", "-o", "/proc/mcaframe-no/x.svg"]) == 1
    assert main(["net", "show", "table2", "-o", "/proc/mcaframe-no/t.svg"]) == 1
    err = capsys.readouterr().err
    assert err.count("mcaframe: error: cannot write /proc/mcaframe-no/") == 2
    assert "Traceback" not in err
