"""A group that uses every part of a structure description, for the structure format tests.

`tests/data/structure_v1/` holds this group's descriptions as the `mcaframe.structure/1` code
wrote them (see the README there). Those files are a record of an old format, so this group must
not change: a test compares them with what the current code says about the same group.
"""

from __future__ import annotations

from mcaframe import Group, Module, Parameter


class Source(Module):
    """Produces two values and a mode switch."""

    sensor_outputs = ("a", "b")
    controller_outputs = ("enable",)
    gain = Parameter(2.0, range=(0.0, 10.0), doc="scales both values")
    steps = Parameter(3, range=(1, 100), doc="an int parameter")

    def sense(self):
        self.so[:] = self.gain

    def control(self):
        self.co[0] = 1.0


class Mixer(Module):
    """Mixes the two values; one controller input is left unconnected on purpose."""

    sensor_inputs = ("a", "b")
    sensor_outputs = ("sum",)
    controller_inputs = ("target", "measured", "spare")
    controller_outputs = ("command",)
    mode = Parameter("fast", choices=("fast", "slow"), doc="a str parameter with choices")
    clamp = Parameter(True, doc="a bool parameter")

    def sense(self):
        self.so[0] = self.si.sum()

    def control(self):
        self.co[0] = self.ci[0]


class Actuator(Module):
    """Takes the command; runs in its own container."""

    controller_inputs = ("command",)
    sensor_outputs = ("position",)

    def sense(self):
        self.so[0] = 0.5


def build_sample() -> Group:
    """sample{source, inner{mixer, actuator[fast]}}: sensor, control, cross, delay, range and
    export edges, a gate, two containers and one unconnected input (`mixer.ci.spare`)."""
    sample = Group("sample", doc="every part of a structure description")
    source = sample.add(Source("source"))
    inner = sample.add(Group("inner", doc="a subsystem"))
    mixer = inner.add(Mixer("mixer"))
    actuator = inner.add(Actuator("actuator"), container="fast")
    inner.export("si", mixer, names=["a", "b"])
    inner.export("so", mixer, names=["sum"])
    inner.export("ci", mixer, names=["target"])
    inner.control_edge(mixer, actuator)
    inner.cross_edge(actuator, "so", mixer, "ci", {"position": "measured"})
    sample.sensor_edge(source, inner, src_start=0, count=2, dst_start=0)
    sample.delay_edge(inner, "so", inner, "ci", {"sum": "target"})
    sample.gate(inner, source, "enable")
    sample.export("so", inner, names=["sum"], rename={"sum": "total"})
    return sample
