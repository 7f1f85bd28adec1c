"""`mcaframe graph --net`: the coordination net with its marking, from code and from a log."""

from __future__ import annotations

import re

import pytest
from test_render_support import parse_dot

from mcaframe import Group, Module
from mcaframe.cli import main
from mcaframe.coordination import CoordinationModule
from mcaframe.log import Recorder
from mcaframe.nets.table2 import table2_net
from mcaframe.petri.pnml import write_pnml

TARGET = "test_render_net:build_coordinated"
PERIOD = 0.01
START_AB_CYCLE = 2


class StartAB(Module):
    """Raises the start_ab event from cycle 2 on (a rising edge, so it fires once)."""

    sensor_outputs = ("start_ab",)

    def start(self):
        self.cycles = 0

    def sense(self):
        self.so[0] = 1.0 if self.cycles >= START_AB_CYCLE else 0.0
        self.cycles += 1


def build_coordinated() -> Group:
    """robot{events, coord (Table 2 net), a, b, c}: groups gated by the net's A1, B1, C1."""
    robot = Group("robot")
    events = robot.add(StartAB("events"))
    coord = robot.add(CoordinationModule("coord", table2_net()))
    robot.sensor_edge(events, coord)
    subsystems = {}
    for name in ("a", "b", "c"):
        subsystems[name] = robot.add(Group(name))
        subsystems[name].add(Module("work"))
    coord.bind_groups(robot, subsystems)
    return robot


def _marked_places(dot_text: str) -> set[str]:
    graph = parse_dot(dot_text)
    return {attrs["xlabel"].split("\n")[0] for name, attrs in graph.nodes.items()
            if name.startswith("p_") and attrs.get("label")}


def _inactive(dot_text: str) -> set[str]:
    graph = parse_dot(dot_text)
    return {name for name, attrs in graph.subgraphs.items() if "(inactive)" in attrs["label"]}


@pytest.fixture
def coordinated_log(tmp_path):
    path = tmp_path / "coordinated.mcap"
    plan = build_coordinated().compile()
    with Recorder(str(path), plan, writer_thread=False,
                  net_pnml=write_pnml(table2_net())) as recorder:
        plan.start()
        for cycle in range(5):
            for partition in plan.partitions.values():
                partition.cycle()
                recorder.on_cycle(partition, cycle * PERIOD)
        plan.stop()
    return path


def test_net_of_a_code_target_in_its_initial_marking(capsys):
    assert main(["graph", TARGET, "--net", "-o", "-"]) == 0
    text = capsys.readouterr().out
    assert _marked_places(text) == {"A2", "B2", "C2"}
    transitions = [n for n in parse_dot(text).nodes if n.startswith("t_")]
    assert len(transitions) == 10


def test_net_and_activity_from_a_log_at_a_time(coordinated_log, tmp_path):
    out = tmp_path / "net.dot"
    fired = START_AB_CYCLE * PERIOD
    assert main(["graph", str(coordinated_log), "--net", "-o", str(out), "--at", "0"]) == 0
    assert _marked_places(out.read_text()) == {"A2", "B2", "C2"}
    assert main(["graph", str(coordinated_log), "--net", "-o", str(out), "--at", f"{fired}"]) == 0
    assert _marked_places(out.read_text()) == {"A1", "B1", "C2"}
    assert main(["graph", str(coordinated_log), "--net", "-o", str(out)]) == 0  # no --at: m0
    assert _marked_places(out.read_text()) == {"A2", "B2", "C2"}

    structure = tmp_path / "structure.dot"
    assert main(["graph", str(coordinated_log), "-o", str(structure), "--at", "0"]) == 0
    assert _inactive(structure.read_text()) == {"cluster_robot/a", "cluster_robot/b",
                                                "cluster_robot/c"}
    assert main(["graph", str(coordinated_log), "-o", str(structure), "--at", f"{fired}"]) == 0
    assert _inactive(structure.read_text()) == {"cluster_robot/c"}


def test_a_target_without_a_net_says_so(capsys):
    assert main(["graph", "test_render_support:build_robot", "--net", "-o", "-"]) == 1
    assert "no coordination net to draw" in capsys.readouterr().err
    assert main(["graph", TARGET, "--net", "--group", "a", "-o", "-"]) == 1
    assert "no coordination net" in capsys.readouterr().err


def test_gates_into_groups_without_own_vectors_add_no_empty_node(capsys):
    assert main(["graph", TARGET, "-o", "-"]) == 0
    graph = parse_dot(capsys.readouterr().out)
    assert not [n for n in graph.nodes if n.endswith("#top") or n.endswith("#bottom")]
    gates = sorted((e.attrs["ltail"], e.tail, e.flow) for e in graph.edges if "gate" in e.kinds)
    assert gates == [
        (f"cluster_robot/{g}", f"robot/{g}/work", ("robot/coord", f"robot/{g}/work"))
        for g in "abc"
    ]


@pytest.mark.parametrize("ports", [False, True])
def test_inputs_no_edge_drives_are_marked_not_warned_about(capsys, ports):
    assert main(["graph", TARGET, "-o", "-", *(["--ports"] if ports else [])]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""  # the kernel's unconnected-inputs warning is drawn instead
    graph = parse_dot(captured.out)
    label = graph.nodes["robot/coord"]["label"]
    assert "a_done ∅" in label and "start_ab ∅" not in label
    assert "si (10, 9 ∅)" in re.sub(r"<[^>]+>", "", label)
    assert "input no edge drives" in graph.attrs["label"]
    assert "∅" not in graph.nodes["robot/events"]["label"]
