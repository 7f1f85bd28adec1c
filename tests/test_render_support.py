"""Shared by the render tests: a known nested robot built with the kernel, and a DOT reader.

The reader understands the DOT subset the renderer emits (through the graphviz package): graph,
subgraph, node, edge and attribute statements; bare, "quoted" and <HTML> IDs. It is written here,
independently of the renderer, so that tests check the DOT text itself rather than trusting the
code that produced it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import pytest

from mcaframe import Group, Module, Structure

# --- a known nested group ------------------------------------------------------------------------

JOINTS = ("q_s", "q_e", "q_w")
COMMANDS = ("cmd_s", "cmd_e", "cmd_w")


class Driver(Module):
    """Joint driver: reports positions, takes commands (bottom of the graph)."""

    sensor_outputs = JOINTS
    controller_inputs = COMMANDS

    def control(self):
        pass


class Filter(Module):
    """Turns joint positions into one position and one command into joint commands."""

    sensor_inputs = JOINTS
    sensor_outputs = ("pos",)
    controller_inputs = ("pos_cmd",)
    controller_outputs = COMMANDS

    def sense(self):
        self.so[0] = self.si.mean()

    def control(self):
        self.co[:] = self.ci[0]


class Planner(Module):
    """Plans towards a target; reads the measured position through a cross edge."""

    sensor_inputs = ("pos",)
    sensor_outputs = ("done",)
    controller_inputs = ("target", "pos_meas")
    controller_outputs = ("pos_cmd",)


class Camera(Module):
    """Sees a person."""

    sensor_outputs = ("person_x", "person_y")


class Tracker(Module):
    """Says whether a person is seen."""

    sensor_inputs = ("person_x", "person_y")
    sensor_outputs = ("seen",)


class Coordinator(Module):
    """Top of the graph: switches groups on and off (head at once, the arm from cycle 2 on)."""

    sensor_inputs = ("arm_done", "person_seen")
    controller_outputs = ("arm_active", "head_active")
    ARM_FROM_CYCLE = 2

    def start(self):
        self.cycles = 0

    def control(self):
        self.co[self.CO.head_active] = 1.0
        self.co[self.CO.arm_active] = 1.0 if self.cycles >= self.ARM_FROM_CYCLE else 0.0
        self.cycles += 1


def build_robot() -> Group:
    """robot{coord, arm{planner, filter, driver[fast]}, head{eyes{camera}, tracker}}."""
    robot = Group("robot")
    coord = robot.add(Coordinator("coord"))
    arm = robot.add(Group("arm"))
    planner = arm.add(Planner("planner"))
    filt = arm.add(Filter("filter"))
    driver = arm.add(Driver("driver"), container="fast")
    arm.sensor_edge(driver, filt, src_start=0, count=3, dst_start=0)
    arm.sensor_edge(filt, planner)
    arm.control_edge(planner, filt)
    arm.control_edge(filt, driver, dict(zip(COMMANDS, COMMANDS, strict=True)))
    arm.cross_edge(filt, "so", planner, "ci", {"pos": "pos_meas"})
    arm.export("so", planner, names=["done"])
    arm.export("ci", planner, names=["target"])

    head = robot.add(Group("head"))
    eyes = head.add(Group("eyes"))
    camera = eyes.add(Camera("camera"))
    eyes.export("so", camera)
    tracker = head.add(Tracker("tracker"))
    head.sensor_edge(eyes, tracker)
    head.export("so", tracker)

    robot.sensor_edge(arm, coord, {"done": "arm_done"})
    robot.sensor_edge(head, coord, {"seen": "person_seen"})
    robot.delay_edge(coord, "co", arm, "ci", {"arm_active": "target"})
    robot.gate(arm, coord, "arm_active")
    robot.gate(head, coord, "head_active")
    return robot


LEAVES = {
    "robot/coord",
    "robot/arm/planner",
    "robot/arm/filter",
    "robot/arm/driver",
    "robot/head/eyes/camera",
    "robot/head/tracker",
}
# cluster -> the cluster it is drawn in (None: the graph itself)
CLUSTERS = {
    "cluster_robot": None,
    "cluster_robot/arm": "cluster_robot",
    "cluster_robot/head": "cluster_robot",
    "cluster_robot/head/eyes": "cluster_robot/head",
}
# node -> cluster it must be declared in
NODE_CLUSTER = {
    "robot/coord": "cluster_robot",
    "robot/arm/planner": "cluster_robot/arm",
    "robot/arm/filter": "cluster_robot/arm",
    "robot/arm/driver": "cluster_robot/arm",
    "robot/arm#top": "cluster_robot/arm",
    "robot/head#top": "cluster_robot/head",
    "robot/head/tracker": "cluster_robot/head",
    "robot/head/eyes#top": "cluster_robot/head/eyes",
    "robot/head/eyes/camera": "cluster_robot/head/eyes",
}
# (kind, where the data comes from, where it goes) as drawn with every group open;
# a group's own vectors are drawn as its interface node "<path>#top" (so, ci) / "#bottom" (si, co)
EDGES = [
    ("sensor", "robot/arm/driver", "robot/arm/filter"),
    ("sensor", "robot/arm/filter", "robot/arm/planner"),
    ("control", "robot/arm/planner", "robot/arm/filter"),
    ("control", "robot/arm/filter", "robot/arm/driver"),
    ("cross", "robot/arm/filter", "robot/arm/planner"),
    ("sensor", "robot/arm/planner", "robot/arm#top"),
    ("control", "robot/arm#top", "robot/arm/planner"),
    ("sensor", "robot/head/eyes/camera", "robot/head/eyes#top"),
    ("sensor", "robot/head/eyes#top", "robot/head/tracker"),
    ("sensor", "robot/head/tracker", "robot/head#top"),
    ("sensor", "robot/arm#top", "robot/coord"),
    ("sensor", "robot/head#top", "robot/coord"),
    ("delay", "robot/coord", "robot/arm#top"),
    ("gate", "robot/coord", "robot/arm#top"),
    ("gate", "robot/coord", "robot/head#top"),
]


def known_structure() -> Structure:
    """The structure of `build_robot()`, as the kernel describes it."""
    return build_robot().compile().structure()


# --- a reader for the DOT the renderer writes ---------------------------------------------


@dataclass
class DotEdge:
    tail: str
    head: str
    attrs: dict[str, str]

    @property
    def kinds(self) -> set[str]:
        return set(self.attrs.get("class", "").split())

    @property
    def flow(self) -> tuple[str, str]:
        """Where the data really goes: a `dir=back` edge is drawn head -> tail."""
        if self.attrs.get("dir") == "back":
            return self.head, self.tail
        return self.tail, self.head


@dataclass
class DotGraph:
    name: str
    attrs: dict[str, str] = field(default_factory=dict)
    nodes: dict[str, dict[str, str]] = field(default_factory=dict)  # every node, any depth
    node_graph: dict[str, str | None] = field(default_factory=dict)  # node -> its subgraph
    subgraphs: dict[str, dict[str, str]] = field(default_factory=dict)
    subgraph_parent: dict[str, str | None] = field(default_factory=dict)
    edges: list[DotEdge] = field(default_factory=list)


_TOKEN = re.compile(
    r'\s*(?:(?P<op>->|[{}\[\];,=])|"(?P<quoted>(?:[^"\\]|\\.)*)"|(?P<bare>[A-Za-z0-9_.\-]+)|(?P<html><))',
    re.S,
)


def _tokens(text: str) -> list[tuple[str, str]]:
    out: list[tuple[str, str]] = []
    pos = 0
    space = re.compile(r"\s*")
    while True:
        pos = space.match(text, pos).end()
        if pos == len(text):
            break
        match = _TOKEN.match(text, pos)
        if not match:
            raise ValueError(f"DOT: unexpected text at {pos}: {text[pos:pos + 40]!r}")
        if match.group("op"):
            out.append(("op", match.group("op")))
            pos = match.end()
        elif match.group("quoted") is not None:
            out.append(("id", match.group("quoted").replace('\\"', '"')))
            pos = match.end()
        elif match.group("bare"):
            out.append(("id", match.group("bare")))
            pos = match.end()
        else:  # HTML string: balanced < >
            start = match.end() - 1
            depth, i = 0, start
            while True:
                if text[i] == "<":
                    depth += 1
                elif text[i] == ">":
                    depth -= 1
                    if depth == 0:
                        break
                i += 1
            out.append(("html", text[start + 1 : i]))
            pos = i + 1
    return out


def parse_dot(text: str) -> DotGraph:
    tokens = _tokens(text)
    pos = 0

    def peek(offset: int = 0) -> tuple[str, str]:
        return tokens[pos + offset] if pos + offset < len(tokens) else ("eof", "")

    def take(kind: str, value: str | None = None) -> str:
        nonlocal pos
        k, v = peek()
        if k != kind or (value is not None and v != value):
            raise ValueError(f"DOT: expected {value or kind}, got {v!r} (token {pos})")
        pos += 1
        return v

    def attr_list() -> dict[str, str]:
        nonlocal pos
        attrs: dict[str, str] = {}
        while peek() == ("op", "["):
            take("op", "[")
            while peek() != ("op", "]"):
                key = take("id")
                take("op", "=")
                kind, value = peek()
                pos += 1
                attrs[key] = value
                if peek() in (("op", ","), ("op", ";")):
                    pos += 1
            take("op", "]")
        return attrs

    take("id", "digraph")
    graph = DotGraph(name=take("id") if peek()[0] == "id" else "")

    def body(current: str | None, attrs: dict[str, str]) -> None:
        nonlocal pos
        take("op", "{")
        while peek() != ("op", "}"):
            kind, value = peek()
            if (kind, value) == ("op", ";"):
                pos += 1
            elif kind == "id" and value == "subgraph":
                pos += 1
                name = take("id")
                graph.subgraphs[name] = {}
                graph.subgraph_parent[name] = current
                body(name, graph.subgraphs[name])
            elif kind == "id" and value in ("graph", "node", "edge") and peek(1) == ("op", "["):
                pos += 1
                values = attr_list()
                if value == "graph":
                    attrs.update(values)
            elif kind == "id" and peek(1) == ("op", "="):
                pos += 1
                take("op", "=")
                attrs[value] = peek()[1]
                pos += 1
            elif kind == "id":
                pos += 1
                chain = [value]
                while peek() == ("op", "->"):
                    pos += 1
                    chain.append(take("id"))
                values = attr_list()
                for name in chain:
                    if name not in graph.nodes:
                        graph.nodes[name] = {}
                        graph.node_graph[name] = current
                if len(chain) == 1:
                    graph.nodes[value].update(values)
                for tail, head in zip(chain, chain[1:], strict=False):
                    graph.edges.append(DotEdge(tail, head, values))
            else:
                raise ValueError(f"DOT: unexpected {value!r} (token {pos})")
        take("op", "}")

    body(None, graph.attrs)
    return graph


def cluster_chain(graph: DotGraph, node: str) -> list[str]:
    """Clusters around `node`, innermost first."""
    chain = []
    current = graph.node_graph[node]
    while current is not None:
        chain.append(current)
        current = graph.subgraph_parent[current]
    return chain


# --- the reader itself is tested against hand-written DOT ----------------------------------


def test_reader_reads_nesting_html_labels_and_edges():
    text = """digraph g {
        graph [rankdir=BT]
        subgraph cluster_a {
            label="a b" style=filled
            "x/y" [label=<<TABLE><TR><TD PORT="so">1 &lt; 2</TD></TR></TABLE>>]
            subgraph "cluster_a/b" { z [shape=box] }
        }
        "x/y" -> z [class="sensor export" dir=back tailport="so:n"]
        w -> z
    }"""
    graph = parse_dot(text)
    assert graph.attrs == {"rankdir": "BT"}
    assert graph.subgraphs["cluster_a"] == {"label": "a b", "style": "filled"}
    assert graph.subgraph_parent == {"cluster_a": None, "cluster_a/b": "cluster_a"}
    assert graph.nodes["x/y"]["label"].startswith("<TABLE><TR><TD PORT")
    assert cluster_chain(graph, "z") == ["cluster_a/b", "cluster_a"]
    assert graph.node_graph["w"] is None
    first, second = graph.edges
    assert first.kinds == {"sensor", "export"}
    assert first.flow == ("z", "x/y")
    assert second.flow == ("w", "z")


def test_reader_rejects_what_it_does_not_understand():
    with pytest.raises(ValueError):
        parse_dot("digraph g { a -> }")


# --- a large robot: several hundred modules in three levels of groups ---------------------------


class JointDriver(Module):
    """One joint's driver."""

    sensor_outputs = ("q",)
    controller_inputs = ("cmd",)


class JointServo(Module):
    """One joint's position loop."""

    sensor_inputs = ("q",)
    sensor_outputs = ("q_f",)
    controller_inputs = ("q_ref",)
    controller_outputs = ("cmd",)


def build_large_robot(subsystems: int = 16, joints: int = 8) -> Group:
    """big{coord, s0..{kinematics, j0..{driver, servo, monitor}}}: 1 + subsystems*(1 + 3*joints)."""
    robot = Group("big")
    coord = robot.add(Module("coord", sensor_inputs=[f"s{i}_ok" for i in range(subsystems)],
                             controller_outputs=[f"s{i}_on" for i in range(subsystems)]))
    for s in range(subsystems):
        sub = robot.add(Group(f"s{s}"), container="fast" if s % 4 == 0 else None)
        names = [f"j{j}" for j in range(joints)]
        kin = sub.add(Module("kinematics", sensor_inputs=[f"{n}_q" for n in names],
                             sensor_outputs=["ok"], controller_inputs=["target"],
                             controller_outputs=[f"{n}_ref" for n in names]))
        for n in names:
            joint = sub.add(Group(n))
            driver = joint.add(JointDriver("driver"))
            servo = joint.add(JointServo("servo"))
            monitor = joint.add(Module("monitor", sensor_inputs=["q"]))
            joint.sensor_edge(driver, servo)
            joint.sensor_edge(driver, monitor)
            joint.control_edge(servo, driver)
            joint.export("so", servo, rename={"q_f": f"{n}_q"})
            joint.export("ci", servo, rename={"q_ref": f"{n}_ref"})
            sub.sensor_edge(joint, kin)
            sub.control_edge(kin, joint)
        sub.export("so", kin)
        sub.export("ci", kin)
        robot.sensor_edge(sub, coord, {"ok": f"s{s}_ok"})
        robot.delay_edge(coord, "co", sub, "ci", {f"s{s}_on": "target"})
        robot.gate(sub, coord, f"s{s}_on")
    return robot
