"""Port message types are named by what they describe (class, or a plain group's name) as
`mcaframe/msg/Type`: the same layout gets the same name in every scenario, and layouts that
would share a name in one file get a deterministic layout-hash suffix instead."""

from __future__ import annotations

import logging
import re

import pytest
from test_log_graphs import Gain, Wave

from mcaframe import Group, Module
from mcaframe.log.schema import GRANULARITIES, topic_layouts

TYPE_NAME = re.compile(r"^mcaframe/msg/[A-Z][A-Za-z0-9]*$")  # ROS 2: pkg/msg/CamelCase
FIELD_NAME = re.compile(r"^[a-z](?:_?[a-z0-9]+)*$")  # ROS 2: lower_snake, no __ or trailing _
SUFFIXED = re.compile(r"^mcaframe/msg/([A-Za-z0-9]+)L[0-9a-f]{6,}$")


class Joints(Module):
    """The same class with a layout per instance (its element names are given per instance)."""


def _arm(name: str, joints: list[str]) -> Group:
    arm = Group(name)
    arm.add(Joints("driver", sensor_outputs=joints, controller_inputs=joints))
    arm.add(Wave("wave"))
    return arm


def _scenario(root_name: str, arms: list[tuple[str, list[str]]]) -> dict[str, tuple[str, str]]:
    root = Group(root_name)
    for name, joints in arms:
        root.add(_arm(name, joints))
    root.add(Gain("gain"))
    logging.disable(logging.WARNING)  # unconnected inputs: not what this is about
    try:
        plan = root.compile()
    finally:
        logging.disable(logging.NOTSET)
    return {lay.topic.split("/", 2)[-1]: (lay.schema_name, lay.schema_text)
            for lay in topic_layouts(plan.structure(), "group")}


def _definitions(text: str) -> dict[str, str]:
    """`MSG:` name -> its body, for every nested type of a schema."""
    out = {}
    for section in text.split("=" * 80)[1:]:
        head, _, body = section.strip().partition("\n")
        out[head.removeprefix("MSG: ")] = body
    return out


def test_the_same_layout_gets_the_same_name_in_every_scenario():
    one = _scenario("fetch", [("left_arm", ["q1", "q2"])])
    other = _scenario("pour_tea", [("left_arm", ["q1", "q2"])])
    assert one["left_arm"][0] == "mcaframe/msg/LeftArm"  # a plain group: by its name
    assert one["gain"][0] == "mcaframe/msg/Gain"  # a module: by its class
    assert one == other  # names and schema texts alike, whatever the scenario is called
    assert "Fetch" not in one["left_arm"][1] and "PourTea" not in other["left_arm"][1]
    nested = _definitions(one["left_arm"][1])
    assert set(nested) >= {"mcaframe/msg/Joints", "mcaframe/msg/JointsSo",
                           "mcaframe/msg/Wave", "mcaframe/msg/WaveSo"}


def test_different_layouts_never_share_a_name_and_the_suffix_is_deterministic():
    arms = [("left_arm", ["q1", "q2"]), ("right_arm", ["q1", "q2", "q3"])]
    first = _scenario("two_arms", arms)
    swapped = _scenario("two_arms", list(reversed(arms)))
    assert first == swapped  # not the order topics happen to be built in
    left, right = (_definitions(first[name][1]) for name in ("left_arm", "right_arm"))
    left_driver = [n for n in left if SUFFIXED.match(n) and "JointsL" in n]
    right_driver = [n for n in right if SUFFIXED.match(n) and "JointsL" in n]
    assert len(left_driver) == len(right_driver) == 1 and left_driver != right_driver
    assert "mcaframe/msg/Joints" not in left and "mcaframe/msg/Joints" not in right
    # the same clash elsewhere: the same layout keeps its suffixed name
    again = _scenario("elsewhere", [("right_arm", ["q1", "q2", "q3"]),
                                    ("left_arm", ["q1", "q2"])])
    assert again["left_arm"] == first["left_arm"]
    # the same-layout Wave in both arms stays one unsuffixed type
    assert left["mcaframe/msg/Wave"] == right["mcaframe/msg/Wave"]


@pytest.mark.parametrize("granularity", GRANULARITIES)
def test_every_name_follows_ros2_rules_and_names_one_layout(granularity):
    from mcaframe.groups.scenarios.fetch_and_place.scenario import build

    root, _ = build()
    logging.disable(logging.WARNING)
    try:
        structure = root.compile().structure()
    finally:
        logging.disable(logging.NOTSET)
    bodies: dict[str, str] = {}
    for layout in topic_layouts(structure, granularity):
        assert TYPE_NAME.match(layout.schema_name), layout.schema_name
        assert "FetchAndPlace" not in layout.schema_name or layout.topic == "/fetch_and_place"
        top = layout.schema_text.split("=" * 80)[0].strip()
        for name, body in [(layout.schema_name, top), *_definitions(layout.schema_text).items()]:
            assert TYPE_NAME.match(name), name
            assert bodies.setdefault(name, body) == body, f"{name} names two layouts"
            for line in body.splitlines():
                kind, field = line.split()
                assert FIELD_NAME.match(field), line
                assert kind == "float64" or re.match(r"^[A-Z][A-Za-z0-9]*$", kind), line
                if kind != "float64":  # a nested type is one of this file's mcaframe types
                    assert f"mcaframe/msg/{kind}" in _definitions(layout.schema_text)


def test_the_robot_has_one_type_in_every_shipped_scenario():
    from mcaframe.groups.scenarios.dual_arm.scenario import build as dual_arm
    from mcaframe.groups.scenarios.fetch_and_place.scenario import build as fetch_and_place
    from mcaframe.groups.scenarios.tasks.world import build as task_world
    from mcaframe.nets.tasks import task_file
    from mcaframe.task import read_task

    def hand_over():  # a task file in the same world: the robot with its task interfaces
        return task_world(read_task(task_file("hand_over")))

    seen = []
    logging.disable(logging.WARNING)
    try:
        for build in (fetch_and_place, hand_over, dual_arm):
            root, _ = build()
            layouts = topic_layouts(root.compile().structure(), "group")
            [robot] = [lay for lay in layouts if lay.topic.endswith("/armar")]
            seen.append((robot.schema_name, robot.schema_text))
    finally:
        logging.disable(logging.NOTSET)
    assert seen[0][0] == "mcaframe/msg/Armar" and seen[0] == seen[1] == seen[2]
