"""The DOT the renderer writes for a known nested group, read back with an independent parser."""

from __future__ import annotations

import re
from collections import Counter

import pytest
from test_render_support import (
    CLUSTERS,
    EDGES,
    LEAVES,
    NODE_CLUSTER,
    build_robot,
    cluster_chain,
    known_structure,
    parse_dot,
)

from mcaframe import Group
from mcaframe.describe import declared_structure
from mcaframe.errors import StructureFormatError
from mcaframe.render import RenderError, structure_graph


@pytest.fixture
def robot_structure() -> dict:
    return known_structure()


def _ports_of(label: str) -> set[str]:
    return set(re.findall(r'PORT="([^"]+)"', label))


def test_every_module_is_a_node_in_its_cluster(robot_structure):
    graph = parse_dot(structure_graph(robot_structure).source)
    assert set(graph.subgraph_parent) == set(CLUSTERS)
    assert graph.subgraph_parent == CLUSTERS
    assert set(graph.nodes) == set(NODE_CLUSTER), "no node missing, none invented by an edge"
    for node, cluster in NODE_CLUSTER.items():
        assert graph.node_graph[node] == cluster, node
    assert cluster_chain(graph, "robot/head/eyes/camera") == [
        "cluster_robot/head/eyes",
        "cluster_robot/head",
        "cluster_robot",
    ]
    assert LEAVES <= set(graph.nodes)


def test_every_edge_with_its_direction_and_kind(robot_structure):
    graph = parse_dot(structure_graph(robot_structure).source)
    drawn = Counter()
    for edge in graph.edges:
        kinds = edge.kinds - {"export", "cross-container"}
        assert len(kinds) == 1, edge
        drawn[(kinds.pop(), *edge.flow)] += 1
    assert drawn == Counter(EDGES)


def test_sensor_flows_up_and_control_down_in_one_layout_direction(robot_structure):
    """rankdir=BT: an edge's tail is laid out below its head; control edges are written reversed."""
    graph = parse_dot(structure_graph(robot_structure).source)
    assert graph.attrs["rankdir"] == "BT"
    by_kind = {}
    for edge in graph.edges:
        by_kind.setdefault(min(edge.kinds & {"sensor", "control", "cross", "delay", "gate"}), []
                           ).append(edge)
    for edge in by_kind["sensor"]:
        assert "dir" not in edge.attrs and edge.attrs.get("constraint") != "false"
    for edge in by_kind["control"] + by_kind["gate"]:
        assert edge.attrs["dir"] == "back"  # the driver (data's destination) is the lower tail
    driver_filter = [e for e in by_kind["control"] if e.flow == ("robot/arm/filter",
                                                                  "robot/arm/driver")]
    assert [(e.tail, e.head) for e in driver_filter] == [("robot/arm/driver", "robot/arm/filter")]
    for edge in by_kind["cross"] + by_kind["delay"]:
        assert edge.attrs["constraint"] == "false"  # closes loops/sideways: must not move ranks
    styles = {kind: (edges[0].attrs.get("style"), edges[0].attrs.get("color"))
              for kind, edges in by_kind.items()}
    assert len(set(styles.values())) == len(styles), f"edge kinds look alike: {styles}"


def test_delay_and_cross_container_edges_are_marked(robot_structure):
    graph = parse_dot(structure_graph(robot_structure).source)
    delays = [e for e in graph.edges if "delay" in e.kinds]
    assert len(delays) == 1 and "z⁻¹" in delays[0].attrs["label"]
    crossing = [e for e in graph.edges if "cross-container" in e.kinds]
    assert sorted(e.flow for e in crossing) == [
        ("robot/arm/driver", "robot/arm/filter"),
        ("robot/arm/filter", "robot/arm/driver"),
    ]
    for edge in crossing:
        assert float(edge.attrs["penwidth"]) > 1
        assert "fast" in edge.attrs["label"] and "main" in edge.attrs["label"]
    plain = [e for e in graph.edges if "cross-container" not in e.kinds]
    assert all("penwidth" not in e.attrs for e in plain)


def test_edges_attach_to_the_vector_cells(robot_structure):
    graph = parse_dot(structure_graph(robot_structure).source)
    for edge in graph.edges:
        for end, other, attr in ((edge.tail, edge.head, "tailport"),
                                 (edge.head, edge.tail, "headport")):
            if attr not in edge.attrs:
                assert "ltail" in edge.attrs and end == edge.tail, edge
                continue
            port, compass = edge.attrs[attr].split(":")
            assert port in _ports_of(graph.nodes[end]["label"]), (end, port)
            top = port in ("so", "ci")
            if end.endswith("#top"):  # a group's own vectors: inner edges use the lower face
                group = end.removesuffix("#top")
                top = not other.startswith(group + "/")
            assert compass == ("n" if top else "s"), edge
    [sensor] = [e for e in graph.edges if e.flow == ("robot/arm/driver", "robot/arm/filter")
                and "sensor" in e.kinds]
    assert (sensor.attrs["tailport"], sensor.attrs["headport"]) == ("so:n", "si:s")
    assert "so[0:3]→si[0:3]" in sensor.attrs["label"]  # the MCA2 index range


def test_ports_attach_element_to_element(robot_structure):
    """Element cells stack in columns, control left and sensor right: edges attach sideways."""
    graph = parse_dot(structure_graph(robot_structure, ports=True).source)
    commands = [e for e in graph.edges if "control" in e.kinds
                and e.flow == ("robot/arm/filter", "robot/arm/driver")]
    # written reversed: tail is the driver's ci element, head the filter's co element
    assert sorted((e.attrs["headport"], e.attrs["tailport"]) for e in commands) == [
        ("co_0:w", "ci_0:w"), ("co_1:w", "ci_1:w"), ("co_2:w", "ci_2:w")]
    positions = [e for e in graph.edges if "sensor" in e.kinds
                 and e.flow == ("robot/arm/driver", "robot/arm/filter")]
    assert sorted((e.attrs["tailport"], e.attrs["headport"]) for e in positions) == [
        ("so_0:e", "si_0:e"), ("so_1:e", "si_1:e"), ("so_2:e", "si_2:e")]
    assert [e.attrs["label"].split("\n")[0] for e in positions if "label" in e.attrs] == [
        "so[0:3]→si[0:3]"]
    driver_ports = _ports_of(graph.nodes["robot/arm/driver"]["label"])
    assert {"so_0", "so_1", "so_2", "ci_0", "ci_1", "ci_2"} <= driver_ports
    # the exported target reaches planner.ci element 0 from the arm's own ci element 0
    [target] = [e for e in graph.edges if "export" in e.kinds and "control" in e.kinds]
    assert target.flow == ("robot/arm#top", "robot/arm/planner")
    assert (target.attrs["tailport"], target.attrs["headport"]) == ("ci_0:w", "ci_0:w")
    # the cross edge reads filter.so[pos] into planner.ci[pos_meas] (element 1)
    [cross] = [e for e in graph.edges if "cross" in e.kinds]
    assert (cross.attrs["tailport"], cross.attrs["headport"]) == ("so_0:e", "ci_1:w")


def _row_of_ports(label: str) -> list[list[str]]:
    """Ports per table row of an HTML label, top to bottom."""
    return [re.findall(r'PORT="([^"]+)"', row) for row in label.split("<TR>")[1:]]


def test_ports_stack_elements_control_left_sensor_right(robot_structure):
    graph = parse_dot(structure_graph(robot_structure, ports=True).source)
    rows = [r for r in _row_of_ports(graph.nodes["robot/arm/filter"]["label"]) if r]
    assert rows == [["ci", "so"], ["ci_0", "so_0"], ["co_0", "si_0"], ["co_1", "si_1"],
                    ["co_2", "si_2"], ["co", "si"]]


def test_depth_collapses_deeper_groups_into_one_node(robot_structure):
    graph = parse_dot(structure_graph(robot_structure, depth=1).source)
    assert graph.subgraph_parent == {"cluster_robot": None}
    assert set(graph.nodes) == {"robot/coord", "robot/arm", "robot/head"}
    flows = Counter((min(e.kinds), *e.flow) for e in graph.edges)
    assert flows == Counter({
        ("sensor", "robot/arm", "robot/coord"): 1,
        ("sensor", "robot/head", "robot/coord"): 1,
        ("delay", "robot/coord", "robot/arm"): 1,
        ("gate", "robot/coord", "robot/arm"): 1,
        ("gate", "robot/coord", "robot/head"): 1,
    })
    assert "3 modules" in graph.nodes["robot/arm"]["label"]

    two = parse_dot(structure_graph(robot_structure, depth=2).source)
    assert set(two.subgraph_parent) == {"cluster_robot", "cluster_robot/arm", "cluster_robot/head"}
    assert two.node_graph["robot/head/eyes"] == "cluster_robot/head"
    assert ("sensor", "robot/head/eyes", "robot/head/tracker") in {
        (min(e.kinds), *e.flow) for e in two.edges}

    single = parse_dot(structure_graph(robot_structure, depth=0).source)
    assert set(single.nodes) == {"robot"} and not single.edges and not single.subgraphs


def test_group_draws_one_subtree(robot_structure):
    for path in ("robot/head", "head"):
        graph = parse_dot(structure_graph(robot_structure, group=path).source)
        assert graph.subgraph_parent == {
            "cluster_robot/head": None, "cluster_robot/head/eyes": "cluster_robot/head"}
        assert set(graph.nodes) == {"robot/head#top", "robot/head/tracker",
                                    "robot/head/eyes#top", "robot/head/eyes/camera"}
        assert {e.flow for e in graph.edges} == {
            ("robot/head/eyes/camera", "robot/head/eyes#top"),
            ("robot/head/eyes#top", "robot/head/tracker"),
            ("robot/head/tracker", "robot/head#top"),
        }
    with pytest.raises(RenderError, match="no module 'legs'.*robot/arm"):
        structure_graph(robot_structure, group="legs")


def test_inactive_groups_are_greyed(robot_structure):
    graph = parse_dot(structure_graph(robot_structure, inactive=["robot/arm"]).source)
    arm = graph.subgraphs["cluster_robot/arm"]
    head = graph.subgraphs["cluster_robot/head"]
    assert "(inactive)" in arm["label"] and "(inactive)" not in head["label"]
    assert arm["fillcolor"] != head["fillcolor"] and "dashed" in arm["style"]
    grey_fonts = {n: set(re.findall(r'FONT COLOR="([^"]+)"', graph.nodes[n]["label"]))
                  for n in graph.nodes}
    assert len(grey_fonts["robot/arm/driver"]) == 1  # every text of an inactive module greyed
    assert grey_fonts["robot/arm/driver"] == grey_fonts["robot/arm/planner"]
    assert not grey_fonts["robot/arm/driver"] & grey_fonts["robot/head/tracker"]


def test_gated_groups_name_their_gate(robot_structure):
    graph = parse_dot(structure_graph(robot_structure).source)
    assert "gated by robot/coord.co[arm_active]" in graph.subgraphs["cluster_robot/arm"]["label"]
    gates = {e.attrs["ltail"]: e for e in graph.edges if "gate" in e.kinds}
    assert set(gates) == {"cluster_robot/arm", "cluster_robot/head"}
    assert gates["cluster_robot/arm"].attrs["headport"] == "co:s"


def test_a_leaf_alone_is_one_node(robot_structure):
    graph = parse_dot(structure_graph(robot_structure, group="robot/arm/driver").source)
    assert set(graph.nodes) == {"robot/arm/driver"} and not graph.edges and not graph.subgraphs


def test_malformed_structures_are_refused_with_a_reason(robot_structure):
    data = robot_structure.to_dict()
    with pytest.raises(StructureFormatError, match="format.*something/2"):
        structure_graph({**data, "format": "something/2"})
    broken = {**data, "edges": [*data["edges"], {**data["edges"][0], "dst": "nowhere"}]}
    with pytest.raises(StructureFormatError, match=r"edges\[\d+\].*dst 'nowhere'"):
        structure_graph(broken)
    with pytest.raises(RenderError, match="depth"):
        structure_graph(robot_structure, depth=-1)


def test_the_legend_names_only_the_edge_kinds_drawn(robot_structure):
    full = parse_dot(structure_graph(robot_structure).source).attrs["label"]
    for text in ("sensor data, flows up", "control, flows down", "controller input",
                 "one-cycle delay", "gate", "crosses thread containers"):
        assert text in full, text
    top = parse_dot(structure_graph(robot_structure, depth=1).source).attrs["label"]
    assert "flows up" in top and "delay" in top and "gate" in top
    assert "flows down" not in top and "controller input" not in top and "containers" not in top


def test_an_empty_group_is_a_node_not_an_invisible_cluster():
    robot = build_robot()
    robot.add(Group("spare"))
    graph = parse_dot(structure_graph(robot.compile().structure()).source)
    assert graph.node_graph["robot/spare"] == "cluster_robot"
    assert "cluster_robot/spare" not in graph.subgraphs


def test_the_declared_structure_draws_like_the_compiled_one(robot_structure):
    declared = declared_structure(build_robot())
    for options in ({}, {"ports": True}, {"depth": 1}):
        assert (structure_graph(declared, **options).source
                == structure_graph(robot_structure, **options).source)
