"""Every build-time mistake is refused with a message naming both ends."""

import logging

import pytest
from kernel_blocks import Constant, Relay, Scale

from mcaframe import Group, StructureError


def _pair():
    root = Group("robot")
    src = root.add(Constant("src", {"a": 1.0, "b": 2.0}))
    dst = root.add(Scale("dst", inputs=("a", "b")))
    return root, src, dst


def test_unknown_element_names_both_ends():
    root, src, dst = _pair()
    with pytest.raises(StructureError) as error:
        root.sensor_edge(src, dst, {"c": "a"})
    text = str(error.value)
    assert "robot/src.so -> robot/dst.si" in text and "unknown element 'c'" in text


def test_unknown_destination_element():
    root, src, dst = _pair()
    with pytest.raises(StructureError, match=r"unknown element 'z' in robot/dst\.si"):
        root.sensor_edge(src, dst, {"a": "z"})


def test_size_mismatch_in_index_range():
    root, src, dst = _pair()
    with pytest.raises(StructureError) as error:
        root.sensor_edge(src, dst, src_start=1, count=2)
    text = str(error.value)
    assert "size mismatch" in text and "robot/src.so" in text and "robot/dst.si" in text


def test_edge_against_the_direction():
    root = Group("robot")
    src = root.add(Constant("src", {"u": 1.0}))
    relay = root.add(Relay("relay"))
    with pytest.raises(StructureError) as error:
        root._connect("sensor", src, "so", relay, "ci", None, None, None, None)
    text = str(error.value)
    assert "robot/src.so -> robot/relay.ci" in text and "cross_edge" in text


def test_input_driven_twice():
    root = Group("robot")
    one = root.add(Constant("one", {"a": 1.0}))
    two = root.add(Constant("two", {"a": 2.0}))
    dst = root.add(Scale("dst", inputs=("a",)))
    root.sensor_edge(one, dst)
    with pytest.raises(StructureError) as error:
        root.sensor_edge(two, dst)
    text = str(error.value)
    assert "robot/dst.si.a is driven twice" in text
    assert "robot/one.so" in text and "robot/two.so" in text


def test_module_added_twice_and_duplicate_names():
    root = Group("robot")
    arm = root.add(Group("arm"))
    ik = arm.add(Scale("ik"))
    with pytest.raises(StructureError, match="already part of 'robot/arm'"):
        root.add(ik)
    with pytest.raises(StructureError, match="duplicate name 'ik'"):
        arm.add(Scale("ik"))
    with pytest.raises(StructureError, match="inside itself"):
        arm.add(root)


def test_edge_to_a_module_outside_the_group():
    root = Group("robot")
    arm = root.add(Group("arm"))
    inner = arm.add(Scale("inner"))
    outer = root.add(Constant("outer", {"x": 1.0}))
    with pytest.raises(StructureError, match="'robot/arm/inner' is not a child of this group"):
        root.sensor_edge(outer, inner)


def test_bad_element_names_are_refused():
    with pytest.raises(StructureError, match="not a lowercase identifier"):
        Scale("m", inputs=("Q-elbow",))
    with pytest.raises(StructureError, match="declared twice"):
        Scale("m", inputs=("q", "q"))


def test_unconnected_inputs_warn_by_default_and_fail_when_strict(caplog):
    root = Group("robot")
    root.add(Scale("lonely", inputs=("x", "y")))
    with caplog.at_level(logging.WARNING, logger="mcaframe.plan"):
        plan = root.compile()
    assert plan.unconnected == ["robot/lonely.si.x", "robot/lonely.si.y"]
    assert "robot/lonely.si.x" in caplog.text
    with pytest.raises(StructureError, match=r"unconnected inputs: robot/lonely\.si\.x"):
        root.compile(strict=True)


def test_group_output_exported_twice():
    arm = Group("arm")
    a = arm.add(Scale("a"))
    b = arm.add(Scale("b"))
    arm.export("so", a)
    with pytest.raises(StructureError, match="driven twice"):
        arm.export("so", b)
