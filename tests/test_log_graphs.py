"""Graphs the log tests record, replay and re-simulate (importable as a TARGET module).

Every class here has the plain Module constructor, so replay can also rebuild these graphs from
the class paths stored in a log.
"""

from __future__ import annotations

import math

import numpy as np

from mcaframe import Group, Module, Parameter


class Wave(Module):
    """Deterministic test signal from the cycle time: stands in for a sensor driver."""

    sensor_outputs = ("q_shoulder", "q_elbow", "q_wrist")
    controller_inputs = ("cmd",)
    controller_outputs = ("applied",)
    frequency = Parameter(3.0, range=(0.0, 100.0), doc="signal frequency (Hz)")

    def sense(self) -> None:
        t = self.time.now
        for k in range(3):
            self.so[k] = math.sin(2 * math.pi * self.frequency * t + k) * (k + 1)

    def control(self) -> None:
        self.co[0] = self.ci[0]


class Gain(Module):
    """Scales measurements up and commands down: the module whose gain tests change."""

    sensor_inputs = ("q_shoulder", "q_elbow", "q_wrist")
    sensor_outputs = ("q_shoulder", "q_elbow", "q_wrist")
    controller_inputs = ("cmd",)
    controller_outputs = ("cmd",)
    gain = Parameter(2.0, range=(-10.0, 10.0), doc="scale factor")

    def sense(self) -> None:
        np.multiply(self.si, self.gain, out=self.so)

    def control(self) -> None:
        self.co[0] = self.gain * self.ci[0] + 0.1 * self.so[1]


class Integrator(Module):
    """Integrates its input over the cycle time: state that re-simulation must reproduce."""

    sensor_inputs = ("rate",)
    sensor_outputs = ("value",)
    controller_inputs = ("setpoint",)
    controller_outputs = ("error",)

    def __init__(self, name, **kwargs):
        super().__init__(name, **kwargs)
        self._value = 0.0

    def reset(self) -> None:
        self._value = 0.0

    def sense(self) -> None:
        self._value += self.si[0] * self.time.dt
        self.so[0] = self._value

    def control(self) -> None:
        self.co[0] = self.ci[0] - self.so[0]


class Planner(Module):
    """Top of the graph: commands from what it senses."""

    sensor_inputs = ("value", "q_elbow")
    controller_outputs = ("setpoint", "cmd", "tick")

    def control(self) -> None:
        self.co[0] = 0.5 * self.si[1]
        self.co[1] = math.cos(self.time.now)
        self.co[2] = float(self.time.cycle)


def build(gain: float = 2.0, containers: bool = False) -> Group:
    """robot/arm/{wave, gain}, robot/integrator, robot/planner; optionally two containers."""
    robot = Group("robot")
    arm = robot.add(Group("arm"))
    wave = arm.add(Wave("wave"))
    scale = arm.add(Gain("gain", gain=gain))
    arm.sensor_edge(wave, scale)
    arm.control_edge(scale, wave, {"cmd": "cmd"})
    arm.export("so", scale, names=["q_elbow"])
    arm.export("ci", scale, names=["cmd"])
    integrator = robot.add(Integrator("integrator"))
    planner = robot.add(Planner("planner"), container="coord" if containers else None)
    robot.sensor_edge(arm, planner, {"q_elbow": "q_elbow"})
    robot.sensor_edge(integrator, planner, {"value": "value"})
    robot.control_edge(planner, arm, {"cmd": "cmd"})
    robot.control_edge(planner, integrator, {"setpoint": "setpoint"})
    robot.delay_edge(arm, "so", integrator, "si", {"q_elbow": "rate"})
    return robot


class Switch(Module):
    """Turns the arm's control pass on and off every 37 cycles (a coordination stand-in)."""

    controller_outputs = ("arm_active",)

    def control(self) -> None:
        self.co[0] = 1.0 if (self.time.cycle // 37) % 2 == 0 else 0.0


def build_gated() -> Group:
    """`build()` plus a gate: the arm's control pass runs only while switch.co.arm_active."""
    robot = build()
    switch = robot.add(Switch("switch"))
    robot.gate(robot.find("robot/arm"), switch, "arm_active")
    return robot


def build_changed() -> Group:
    """The same graph with a different gain: what `replay --check` must catch."""
    return build(gain=2.5)


def run(plan, recorder, cycles: int, dt: float = 0.001) -> list[np.ndarray]:
    """Drive every partition like the simulated executor; returns buffer snapshots per step."""
    snapshots = []
    plan.start()
    for k in range(cycles):
        for partition in plan.partitions.values():
            partition.time.dt = dt
            partition.time.now = k * dt
            partition.time.cycle = k
            partition.cycle()
            if recorder is not None:
                recorder.on_cycle(partition, k * dt)
        snapshots.append(plan.buffer.copy())
    return snapshots


def test_graph_builds_and_runs():
    plan = build().compile()
    snapshots = run(plan, None, 5)
    assert len(plan.partitions) == 1
    assert snapshots[-1].any()


def test_two_container_variant_has_two_partitions():
    plan = build(containers=True).compile()
    assert sorted(plan.partitions) == ["coord", "main"]
