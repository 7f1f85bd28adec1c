"""Algebraic loops are found per element, printed whole, and broken only on purpose."""

import pytest
from kernel_blocks import Constant, Scale

from mcaframe import AlgebraicLoopError, Group, Module, StructureError


def test_loop_between_modules_is_reported_with_every_hop():
    root = Group("robot")
    a = root.add(Scale("a", inputs=("x",), outputs=("y",)))
    b = root.add(Scale("b", inputs=("y",), outputs=("x",)))
    root.sensor_edge(a, b)
    root.sensor_edge(b, a)
    with pytest.raises(AlgebraicLoopError) as error:
        root.compile()
    text = str(error.value)
    assert "robot/a.so.y -> robot/b.si.y" in text
    assert "robot/b.so.x -> robot/a.si.x" in text
    assert "delay_edge" in text


def test_loop_through_group_boundaries_names_the_leaves():
    root = Group("robot")
    left = root.add(Group("left"))
    la = left.add(Scale("a", inputs=("x",), outputs=("y",)))
    left.export("si", la)
    left.export("so", la)
    right = root.add(Group("right"))
    rb = right.add(Scale("b", inputs=("y",), outputs=("x",)))
    right.export("si", rb)
    right.export("so", rb)
    root.sensor_edge(left, right)
    root.sensor_edge(right, left)
    with pytest.raises(AlgebraicLoopError, match=r"robot/left/a\.so\.y -> robot/right/b\.si\.y"):
        root.compile()


def test_groups_feeding_each_other_through_independent_elements_are_not_a_loop():
    # left: a (x -> y) and c (z -> w); right: b (y -> z). Group-level the two feed each other,
    # element-level the path is a -> b -> c: no loop.
    root = Group("robot")
    src = root.add(Constant("src", {"x": 1.0}))
    left = root.add(Group("left"))
    a = left.add(Scale("a", inputs=("x",), outputs=("y",), gain=2.0))
    c = left.add(Scale("c", inputs=("z",), outputs=("w",), gain=5.0))
    left.export("si", a)
    left.export("si", c)
    left.export("so", a)
    left.export("so", c)
    right = root.add(Group("right"))
    b = right.add(Scale("b", inputs=("y",), outputs=("z",), gain=3.0))
    right.export("si", b)
    right.export("so", b)
    root.sensor_edge(src, left, {"x": "x"})
    root.sensor_edge(left, right, {"y": "y"})
    root.sensor_edge(right, left, {"z": "z"})
    plan = root.compile()
    plan.cycle()
    assert c.so[0] == 1.0 * 2.0 * 3.0 * 5.0
    order = plan.structure().order.sense
    assert order.index("robot/left/a") < order.index("robot/right/b") < order.index("robot/left/c")


def test_delay_edge_breaks_a_loop_with_one_cycle_of_delay():
    root = Group("robot")
    src = root.add(Constant("src", {"x": 1.0}))
    adder = root.add(Scale("adder", inputs=("x", "fb"), outputs=("y", "unused"), gain=1.0))
    half = root.add(Scale("half", inputs=("y",), outputs=("fb",), gain=0.5))
    root.sensor_edge(src, adder)
    root.sensor_edge(adder, half, {"y": "y"})
    root.delay_edge(half, "so", adder, "si", {"fb": "fb"})
    plan = root.compile()
    seen = []
    for _ in range(3):
        plan.cycle()
        seen.append((float(adder.so[1]), float(half.so[0])))
    # adder.so.unused mirrors the fb it saw: nothing in cycle 1, cycle 1's half of y in cycle 2
    assert seen[0] == (0.0, 0.5)
    assert seen[1] == (0.5, 0.5)
    assert [e.kind for e in plan.structure().edges].count("delay") == 1


def test_self_loop_requires_a_delay_and_works_with_one():
    class Counter(Module):
        sensor_inputs = ("total", "step")
        sensor_outputs = ("total",)

        def sense(self):
            self.so[0] = self.si[0] + self.si[1]

    root = Group("robot")
    a = root.add(Scale("a", gain=1.0))
    with pytest.raises(StructureError, match="to itself"):
        root.sensor_edge(a, a)
    counter = root.add(Counter("counter"))
    one = root.add(Constant("one", {"step": 1.0}))
    root.sensor_edge(one, counter)
    root.delay_edge(counter, "so", counter, "si", {"total": "total"})
    plan = root.compile()
    totals = []
    for _ in range(3):
        plan.cycle()
        totals.append(float(counter.so[0]))
    assert totals == [1.0, 2.0, 3.0]
