"""Edges by name, by mapping and by MCA2 index range carry exactly the right numbers."""

import numpy as np
import pytest
from kernel_blocks import Constant, Relay, Scale

from mcaframe import Group, Module, ParameterError


def test_name_matched_edge_copies_common_elements_only():
    root = Group("robot")
    src = root.add(Constant("src", {"a": 1.0, "b": 2.0, "c": 3.0}))
    dst = root.add(Scale("dst", inputs=("c", "a"), gain=10.0))
    root.sensor_edge(src, dst)
    plan = root.compile()
    plan.cycle()
    assert dst.named("si") == {"c": 3.0, "a": 1.0}
    assert dst.named("so") == {"c": 30.0, "a": 10.0}


def test_mapping_edge_renames_elements():
    root = Group("robot")
    src = root.add(Constant("src", {"q_elbow": 0.25, "q_wrist": -0.5}))
    dst = root.add(Scale("dst", inputs=("joint_0", "joint_1"), gain=1.0))
    root.sensor_edge(src, dst, {"q_wrist": "joint_0", "q_elbow": "joint_1"})
    root.compile().cycle()
    assert list(dst.so) == [-0.5, 0.25]


def test_index_range_edge_like_mca2():
    root = Group("robot")
    src = root.add(Constant("src", {f"s{k}": float(k) for k in range(6)}))
    dst = root.add(Scale("dst", inputs=tuple(f"d{k}" for k in range(5)), gain=1.0))
    root.sensor_edge(src, dst, src_start=2, count=3, dst_start=1)
    root.compile().cycle()
    assert list(dst.si) == [0.0, 2.0, 3.0, 4.0, 0.0]
    edge = root.compile().structure().edges[0]
    assert (edge.index_range.src_start, edge.index_range.count,
            edge.index_range.dst_start) == (2, 3, 1)
    assert edge.pairs == (("s2", "d1"), ("s3", "d2"), ("s4", "d3"))


def test_many_scattered_elements_use_one_gather_and_stay_correct():
    names = [f"e{k}" for k in range(12)]
    root = Group("robot")
    src = root.add(Constant("src", {n: float(k + 1) for k, n in enumerate(names)}))
    dst = root.add(Scale("dst", inputs=tuple(names), gain=1.0))
    reversed_map = dict(zip(names, reversed(names), strict=True))
    root.sensor_edge(src, dst, reversed_map)
    root.compile().cycle()
    assert list(dst.si) == [float(k) for k in range(12, 0, -1)]


def test_control_edges_flow_down_in_the_same_cycle():
    root = Group("robot")
    top = root.add(Relay("top"))
    mid = root.add(Relay("mid"))
    bottom = root.add(Relay("bottom"))
    root.control_edge(mid, bottom)
    root.control_edge(top, mid)
    root.export("ci", top)
    plan = root.compile()
    root.ci[0] = 7.0
    plan.cycle()
    assert bottom.co[0] == 7.0
    assert plan.structure().order.control == ("robot/top", "robot/mid", "robot/bottom")


def test_cross_edge_feeds_sensor_data_into_a_controller_input_same_cycle():
    class Follower(Module):
        controller_inputs = ("x",)
        controller_outputs = ("cmd",)

        def control(self):
            self.co[0] = -self.ci[0]

    root = Group("robot")
    src = root.add(Constant("src", {"x": 4.0}))
    follower = root.add(Follower("follower"))
    root.cross_edge(src, "so", follower, "ci")
    root.compile().cycle()
    assert follower.co[0] == -4.0


def test_element_index_namespaces_and_named_views():
    module = Scale("m", inputs=("q_elbow", "q_wrist"))
    assert module.SI.q_wrist == 1
    assert module.SI["q_elbow"] == 0
    assert module.SO.names == ("q_elbow", "q_wrist")
    assert len(module.SI) == 2


def test_parameters_validate_and_change_while_running():
    root = Group("robot")
    src = root.add(Constant("src", {"x": 1.0}))
    inner = root.add(Group("arm"))
    scale = inner.add(Scale("ik", gain=3.0))
    inner.export("si", scale)
    root.sensor_edge(src, inner)
    plan = root.compile()
    plan.cycle()
    assert scale.so[0] == 3.0
    scale.gain = -1.5
    plan.cycle()
    assert scale.so[0] == -1.5
    with pytest.raises(ParameterError) as refused:
        scale.set_parameter("gain", 1000.0)
    message = str(refused.value)
    assert "robot/arm/ik" in message and "gain" in message and "[-100.0, 100.0]" in message
    with pytest.raises(ParameterError, match="no parameter 'gian'"):
        scale.set_parameter("gian", 1.0)
    with pytest.raises(ParameterError, match="refuses 'fast'"):
        scale.gain = "fast"
    assert scale.parameters()["gain"]["value"] == -1.5


def test_changed_flag_reports_changes_only():
    module = Scale("m")
    assert module.changed("si") is True
    assert module.changed("si") is False
    module.si[0] = 2.0
    assert module.changed("si") is True
    assert module.changed("si") is False


def test_buffer_is_one_array_and_group_subtrees_are_contiguous():
    root = Group("robot")
    arm = root.add(Group("arm"))
    a = arm.add(Scale("a"))
    b = arm.add(Scale("b"))
    arm.sensor_edge(a, b)
    arm.export("si", a)
    arm.export("so", b)
    head = root.add(Scale("head"))
    root.sensor_edge(arm, head)
    plan = root.compile(strict=False)
    offsets = {m.path: m.offsets for m in plan.structure().modules}
    assert offsets["robot/arm"].si < offsets["robot/arm/a"].si < offsets["robot/arm/b"].si
    assert offsets["robot/head"].si >= offsets["robot/arm/b"].co
    assert np.shares_memory(a.so, plan.buffer) and np.shares_memory(head.si, plan.buffer)
