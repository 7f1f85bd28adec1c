"""A nested group behaves exactly like the same modules wired flat."""

import numpy as np
from kernel_blocks import Constant

from mcaframe import Group
from mcaframe.groups.example import build_axis
from mcaframe.modules.servo import LowPassFilter, PDController, SetpointGenerator, SimulatedAxis


def _run(plan, cycles=1500, dt=0.002):
    for partition in plan.partitions.values():
        partition.time.dt = dt
    plan.start()
    trace = []
    for k in range(cycles):
        for partition in plan.partitions.values():
            partition.time.now = k * dt
        plan.cycle()
        trace.append(plan.buffer.copy())
    return trace


def _leaf_values(plan, trace, path):
    module = plan.find(path)
    start = plan.slot(module, "si", 0) if len(module.si) else plan.slot(module, "so", 0)
    width = sum(len(module.element_names(v)) for v in ("si", "so", "ci", "co"))
    return np.array([row[start:start + width] for row in trace])


def test_nested_two_level_group_equals_flat_wiring():
    nested = Group("robot")
    setpoints = nested.add(SetpointGenerator("setpoints", period_s=1.0))
    axis = nested.add(build_axis("axis", inertia=0.1))
    nested.control_edge(setpoints, axis)
    nested_plan = nested.compile()

    flat = Group("robot")
    f_setpoints = flat.add(SetpointGenerator("setpoints", period_s=1.0))
    plant = flat.add(SimulatedAxis("plant", inertia=0.1))
    filt = flat.add(LowPassFilter("filter", cutoff_hz=40.0))
    pd = flat.add(PDController("pd"))
    flat.sensor_edge(plant, filt)
    flat.sensor_edge(filt, pd)
    flat.control_edge(pd, plant)
    flat.control_edge(f_setpoints, pd)
    flat_plan = flat.compile()

    nested_trace = _run(nested_plan)
    flat_trace = _run(flat_plan)
    for inner, outer in (("axis/plant", "plant"), ("axis/filter", "filter"), ("axis/pd", "pd")):
        assert np.array_equal(
            _leaf_values(nested_plan, nested_trace, f"robot/{inner}"),
            _leaf_values(flat_plan, flat_trace, f"robot/{outer}"),
        ), inner
    # and the servo really tracked its stepped target
    assert abs(plant.named("so")["q"] - f_setpoints.co[0]) < 0.05


def test_group_vectors_show_the_exported_values():
    root = Group("robot")
    src = root.add(Constant("src", {"x": 2.5}))
    arm = root.add(Group("arm"))
    inner = arm.add(Group("wrist"))
    from kernel_blocks import Scale

    scale = inner.add(Scale("scale", gain=2.0))
    inner.export("si", scale)
    inner.export("so", scale, rename={"x": "x_out"})
    arm.export("si", inner)
    arm.export("so", inner)
    root.sensor_edge(src, arm)
    root.export("so", arm)
    root.compile().cycle()
    assert scale.si[0] == 2.5
    assert inner.named("so") == {"x_out": 5.0}
    assert arm.named("si") == {"x": 2.5}
    assert root.named("so") == {"x_out": 5.0}
