"""A deployed group drawn with its parts as the outermost clusters: which module is in which
part's copy of its groups, which edges cross parts (dashed, with the delay and the key), that
dot renders it, and that a log of a deployed run draws the same from its config alone."""

from __future__ import annotations

import shutil
import subprocess

import pytest
from test_render_support import build_robot, cluster_chain, parse_dot

from mcaframe.cli import main
from mcaframe.parts import Deployment, Part
from mcaframe.render.parts_graph import parts_graph
from mcaframe.render.parts_layout import PartsLayout

DEPLOYMENT_TOML = """
[deployment]
name = "split"

[parts.low]
modules = ["arm/driver", "arm/filter"]
rate_hz = 1000
realtime = true

[parts.high]
rest = true
rate_hz = 100

[parts.cam]
modules = ["head/eyes"]
rate_hz = 50

[parts.log]
record = true
"""


def deployment() -> Deployment:
    return Deployment("split", (
        Part("low", modules=("arm/driver", "arm/filter"), rate_hz=1000.0, realtime=True),
        Part("high", rest=True, rate_hz=100.0),
        Part("cam", modules=("head/eyes",), rate_hz=50.0),
        Part("log", record=True)))


def _graph():
    robot = build_robot()
    layout = PartsLayout.from_deployment(deployment(), robot)
    return parse_dot(parts_graph(robot.structure(strict=False), layout).source)


def test_parts_are_the_outermost_clusters_with_name_rate_and_real_time():
    graph = _graph()
    tops = {name for name, parent in graph.subgraph_parent.items() if parent is None}
    assert tops == {"cluster_part_low", "cluster_part_high", "cluster_part_cam",
                    "cluster_part_log"}
    label = {name: graph.subgraphs[name]["label"] for name in tops}
    assert label["cluster_part_low"].startswith("part low · 1000 Hz · real time")
    assert label["cluster_part_high"].startswith("part high · 100 Hz · not real time")
    assert label["cluster_part_cam"].startswith("part cam · 50 Hz · not real time")
    assert label["cluster_part_log"].startswith("part log · records the run")


def test_a_group_split_across_parts_appears_in_each_with_its_modules_there():
    graph = _graph()
    chains = {
        "robot/arm/driver": ["cluster_low:robot/arm", "cluster_low:robot", "cluster_part_low"],
        "robot/arm/filter": ["cluster_low:robot/arm", "cluster_low:robot", "cluster_part_low"],
        "robot/arm/planner": ["cluster_high:robot/arm", "cluster_high:robot",
                              "cluster_part_high"],
        "robot/coord": ["cluster_high:robot", "cluster_part_high"],
        "robot/head/tracker": ["cluster_high:robot/head", "cluster_high:robot",
                               "cluster_part_high"],
        "robot/head/eyes/camera": ["cluster_cam:robot/head/eyes", "cluster_cam:robot/head",
                                   "cluster_cam:robot", "cluster_part_cam"],
    }
    modules = {n for n in graph.nodes if n.startswith("robot/")}
    assert modules == set(chains), "each module once, no group interface nodes"
    for node, chain in chains.items():
        assert cluster_chain(graph, node) == chain, node
    arm_low = graph.subgraphs["cluster_low:robot/arm"]["label"]
    assert arm_low.startswith("arm (2 of 3 modules)")
    assert graph.subgraphs["cluster_high:robot/arm"]["label"].startswith("arm (1 of 3 modules)")


def test_cross_part_edges_are_dashed_and_name_the_delay_and_the_key():
    graph = _graph()
    crossing = {}
    inside = set()
    for edge in graph.edges:
        if "gate" in edge.kinds:
            continue
        kind = next(iter(edge.kinds - {"cross-part"}))
        if "cross-part" in edge.kinds:
            crossing[(kind, *edge.flow)] = edge.attrs
        else:
            inside.add((kind, *edge.flow))
    # from the known structure: the arm's filter talks to its planner across low/high, the
    # camera to the tracker across cam/high (through the eyes' export)
    assert set(crossing) == {
        ("sensor", "robot/arm/filter", "robot/arm/planner"),
        ("cross", "robot/arm/filter", "robot/arm/planner"),
        ("control", "robot/arm/planner", "robot/arm/filter"),
        ("sensor", "robot/head/eyes/camera", "robot/head/tracker"),
    }
    assert inside == {
        ("sensor", "robot/arm/driver", "robot/arm/filter"),
        ("control", "robot/arm/filter", "robot/arm/driver"),
        ("sensor", "robot/arm/planner", "robot/coord"),  # through the arm's exported so
        ("sensor", "robot/head/tracker", "robot/coord"),
        ("delay", "robot/coord", "robot/arm/planner"),  # through the arm's exported ci
    }
    for attrs in crossing.values():
        assert attrs["style"] == "dashed"
    up = crossing[("sensor", "robot/arm/filter", "robot/arm/planner")]["label"]
    assert "low→high · 1 cycle = 10 ms" in up and "…/data/arm/filter" in up
    down = crossing[("control", "robot/arm/planner", "robot/arm/filter")]["label"]
    assert "high→low · 1 cycle = 1 ms" in down and "…/data/arm/planner" in down
    seen = crossing[("sensor", "robot/head/eyes/camera", "robot/head/tracker")]["label"]
    assert "person_x, person_y" in seen and "cam→high" in seen


def test_gates_reach_the_gated_group_in_every_part_that_holds_some_of_it():
    graph = _graph()
    gates = {}
    for edge in graph.edges:
        if "gate" in edge.kinds:
            source, anchor = edge.flow
            assert source == "robot/coord"
            cluster = edge.attrs["ltail"]  # drawn to the border of the group's share
            assert cluster in cluster_chain(graph, anchor), (anchor, cluster)
            gates[cluster] = "cross-part" in edge.kinds
    assert gates == {"cluster_low:robot/arm": True, "cluster_high:robot/arm": False,
                     "cluster_high:robot/head": False, "cluster_cam:robot/head": True}


def test_depth_collapses_groups_within_each_part():
    robot = build_robot()
    layout = PartsLayout.from_deployment(deployment(), robot)
    graph = parse_dot(parts_graph(robot.structure(strict=False), layout, depth=1).source)
    assert {n for n in graph.nodes if "@" in n} == {"robot/arm@low", "robot/arm@high",
                                                   "robot/head@high", "robot/head@cam"}
    flows = {edge.flow for edge in graph.edges if "cross-part" in edge.kinds
             and "gate" not in edge.kinds}
    assert flows == {("robot/arm@low", "robot/arm@high"), ("robot/arm@high", "robot/arm@low"),
                     ("robot/head@cam", "robot/head@high")}


@pytest.mark.skipif(shutil.which("dot") is None, reason="graphviz's dot is not installed")
def test_the_command_draws_a_deployment_file_and_dot_renders_it(tmp_path, capsys):
    (tmp_path / "split.toml").write_text(DEPLOYMENT_TOML)
    target = "test_render_support:build_robot"
    assert main(["graph", target, "--deployment", str(tmp_path / "split.toml"), "-o",
                 str(tmp_path / "parts.dot")]) == 0
    assert "6 modules" in capsys.readouterr().out
    source = (tmp_path / "parts.dot").read_text()
    assert source == parts_graph(build_robot().structure(strict=False), PartsLayout.from_deployment(
        deployment(), build_robot())).source
    svg = subprocess.run(["dot", "-Tsvg"], input=source, capture_output=True, text=True,
                         check=True).stdout
    for title in ("cluster_part_low", "cluster_part_high", "cluster_part_cam",
                  "cluster_low:robot/arm", "cluster_high:robot/arm"):
        assert f"<title>{title}</title>" in svg
    assert svg.count('class="edge sensor cross&#45;part"') == 2  # dot escapes the dash


def test_a_log_of_a_deployed_run_draws_the_same_parts(tmp_path, capsys):
    (tmp_path / "split.toml").write_text(DEPLOYMENT_TOML)
    log = tmp_path / "run.mcap"
    assert main(["run", "test_render_support:build_robot", "--sim", "--duration", "0.05",
                 "--json", "--deployment", str(tmp_path / "split.toml"),
                 "--record", str(log)]) == 0
    capsys.readouterr()
    assert main(["graph", str(log), "-o", "-"]) == 0
    from_log = capsys.readouterr().out
    assert main(["graph", "test_render_support:build_robot", "--deployment",
                 str(tmp_path / "split.toml"), "-o", "-"]) == 0
    assert from_log == capsys.readouterr().out
    assert "cluster_part_low" in from_log


def test_a_log_refuses_a_deployment_and_a_plain_log_has_no_parts(tmp_path, capsys):
    log = tmp_path / "plain.mcap"
    assert main(["run", "test_render_support:build_robot", "--sim", "--duration", "0.05",
                 "--json", "--record", str(log)]) == 0
    capsys.readouterr()
    assert main(["graph", str(log), "-o", "-"]) == 0
    assert "cluster_part_" not in capsys.readouterr().out
    assert main(["graph", str(log), "--deployment", "x.toml", "-o", "-"]) != 0
    assert "--deployment is for a group TARGET" in capsys.readouterr().err
