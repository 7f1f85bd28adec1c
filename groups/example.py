"""The example target: two servo axes under one setpoint generator, a two-level group.

`mcaframe run example --sim` runs it; it is the smallest real picture of MCA2's structure:
each axis group senses bottom-up (axis -> filter -> controller) and is commanded top-down.
"""

from __future__ import annotations

from mcaframe import Group
from mcaframe.modules.servo import LowPassFilter, PDController, SetpointGenerator, SimulatedAxis


def build_axis(name: str, *, inertia: float = 0.05) -> Group:
    """One servo axis: simulated axis, filter and PD controller; exports target and state."""
    axis = Group(name, doc="one servo axis: plant, filter, PD controller")
    plant = axis.add(SimulatedAxis("plant", inertia=inertia))
    filt = axis.add(LowPassFilter("filter", cutoff_hz=40.0))
    pd = axis.add(PDController("pd"))
    axis.sensor_edge(plant, filt)
    axis.sensor_edge(filt, pd)
    axis.control_edge(pd, plant)
    axis.export("ci", pd, ["q_target"])
    axis.export("so", filt, ["q", "dq"])
    axis.export("so", pd, ["error"])
    return axis


def build_example() -> Group:
    """Setpoints on top, two axes below; the second axis is heavier and lags behind."""
    root = Group("example", doc="two servo axes following a stepped target")
    setpoints = root.add(SetpointGenerator("setpoints", high=1.0, period_s=2.0))
    for name, inertia in (("axis_a", 0.05), ("axis_b", 0.2)):
        axis = root.add(build_axis(name, inertia=inertia))
        root.control_edge(setpoints, axis)
        root.export("so", axis, ["q", "error"], rename={"q": f"q_{name}",
                                                      "error": f"error_{name}"})
    return root
