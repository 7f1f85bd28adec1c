"""A log alone draws the same graph as the code that recorded it, plus the state at a time."""

from __future__ import annotations

import pytest
from test_render_support import Coordinator, build_robot, parse_dot

from mcaframe.cli import main
from mcaframe.log import Recorder, read_structure
from mcaframe.render import structure_graph

TARGET = "test_render_support:build_robot"
PERIOD = 0.01
CYCLES = 5


def record(path, granularity: str = "module"):
    plan = build_robot().compile()
    with Recorder(str(path), plan, writer_thread=False, granularity=granularity) as recorder:
        plan.start()
        for cycle in range(CYCLES):
            for partition in plan.partitions.values():
                partition.cycle()
                recorder.on_cycle(partition, cycle * PERIOD)
        plan.stop()
    return path


@pytest.fixture
def robot_log(tmp_path):
    return record(tmp_path / "robot.mcap")


def test_log_draws_the_same_graph_as_the_code(robot_log, tmp_path):
    from_log, from_code = tmp_path / "log.dot", tmp_path / "code.dot"
    assert main(["graph", str(robot_log), "-o", str(from_log)]) == 0
    assert main(["graph", TARGET, "-o", str(from_code)]) == 0
    log_graph, code_graph = parse_dot(from_log.read_text()), parse_dot(from_code.read_text())
    assert log_graph.nodes == code_graph.nodes
    assert log_graph.subgraph_parent == code_graph.subgraph_parent
    assert [(e.tail, e.head, e.attrs) for e in log_graph.edges] == [
        (e.tail, e.head, e.attrs) for e in code_graph.edges]
    assert from_log.read_text() == from_code.read_text()
    for options in ({"ports": True}, {"depth": 1}, {"group": "head"}):
        assert (structure_graph(read_structure(str(robot_log)), **options).source
                == structure_graph(build_robot().compile().structure(), **options).source)


def _inactive_clusters(path) -> set[str]:
    graph = parse_dot(path.read_text())
    return {name for name, attrs in graph.subgraphs.items() if "(inactive)" in attrs["label"]}


def test_at_greys_the_groups_their_gate_held_off(robot_log, tmp_path):
    out = tmp_path / "at.dot"
    arm_on = Coordinator.ARM_FROM_CYCLE * PERIOD
    assert main(["graph", str(robot_log), "-o", str(out), "--at", "0"]) == 0
    assert _inactive_clusters(out) == {"cluster_robot/arm"}
    assert main(["graph", str(robot_log), "-o", str(out), "--at", f"{arm_on - PERIOD / 2}"]) == 0
    assert _inactive_clusters(out) == {"cluster_robot/arm"}
    assert main(["graph", str(robot_log), "-o", str(out), "--at", f"{arm_on}"]) == 0
    assert _inactive_clusters(out) == set()


@pytest.mark.parametrize("granularity", ["vector", "group", "partition"])
def test_at_reads_gates_whatever_the_topic_granularity(tmp_path, granularity):
    path = record(tmp_path / f"{granularity}.mcap", granularity)
    out = tmp_path / "at.dot"
    assert main(["graph", str(path), "-o", str(out), "--at", "0"]) == 0
    assert _inactive_clusters(out) == {"cluster_robot/arm"}
    assert main(["graph", str(path), "-o", str(out), "--at", f"{CYCLES * PERIOD - PERIOD}"]) == 0
    assert _inactive_clusters(out) == set()


def test_at_outside_the_log_is_an_error(robot_log, capsys):
    assert main(["graph", str(robot_log), "-o", "-", "--at", "5"]) == 1
    assert "past the end of the log" in capsys.readouterr().err


def test_a_log_without_the_mcap_suffix_is_still_a_log(robot_log, tmp_path):
    renamed = tmp_path / "recording"
    renamed.write_bytes(robot_log.read_bytes())
    out = tmp_path / "renamed.dot"
    assert main(["graph", str(renamed), "-o", str(out)]) == 0
    assert out.read_text() == structure_graph(build_robot().compile().structure()).source
