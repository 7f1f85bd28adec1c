"""CoordinationModule: events in, activation flags out, groups gated at the cycle boundary."""

from __future__ import annotations

import logging

import pytest

from mcaframe import Group, Module
from mcaframe.coordination import CoordinationModule, place_element
from mcaframe.errors import StructureError
from mcaframe.nets import load_net
from mcaframe.petri import NetBuilder


class EventSource(Module):
    """Sensor outputs the test sets by name (stands in for task-done / detection signals)."""

    def __init__(self, name: str, names):
        super().__init__(name, sensor_outputs=tuple(names))
        self.levels = dict.fromkeys(names, 0.0)

    def sense(self) -> None:
        for name, value in self.levels.items():
            self.so[self.SO[name]] = value


class CountingController(Module):
    """Counts its sense and control calls; control writes the cycle count into co."""

    controller_outputs = ("command",)

    def __init__(self, name: str):
        super().__init__(name)
        self.sense_calls = 0
        self.control_calls = 0

    def sense(self) -> None:
        self.sense_calls += 1

    def control(self) -> None:
        self.control_calls += 1
        self.co[0] = float(self.control_calls)


def table2_robot():
    net = load_net("table2")
    robot = Group("robot")
    source = robot.add(EventSource("events", net.events))
    coord = robot.add(CoordinationModule("coord", net))
    arms = {}
    for group in ("a", "b", "c"):
        sub = robot.add(Group(f"sub_{group}"))
        arms[group] = sub.add(CountingController("ctl"))
        coord.bind(robot, group, sub)
    robot.sensor_edge(source, coord)
    plan = robot.compile()
    plan.start()
    return plan, source, coord, arms


def pulse_on(source, name):
    source.levels[name] = 1.0


def test_elements_follow_the_net():
    net = load_net("table2")
    coord = CoordinationModule("coord", net)
    assert coord.element_names("si") == net.events
    assert coord.element_names("co") == (
        "a_active", "b_active", "c_active", "last_fired",
        "m_a1", "m_a2", "m_b1", "m_b2", "m_c1", "m_c2")
    assert coord.element_names("so")[-3:] == ("last_fired", "firings", "missed_events")
    assert place_element("Arm 1 active") == "m_arm_1_active"


def test_event_to_first_active_control_pass_is_at_most_one_cycle():
    plan, source, coord, arms = table2_robot()
    for _ in range(3):
        plan.cycle()
    assert arms["a"].control_calls == 0  # m0: all ready, no group active
    assert arms["a"].sense_calls == 3  # an inactive group keeps sensing
    pulse_on(source, "start_a")
    plan.cycle()  # cycle k: the net fires transition 4 in its sense pass
    assert coord.marking.marked == ("A1", "B2", "C2")
    assert coord.co[coord.CO.a_active] == 1.0
    assert coord.co[coord.CO.last_fired] == 3  # index of transition "4"
    fired_at = plan.partitions["main"].cycle_count - 1
    latency = None
    for _ in range(3):
        plan.cycle()
        if arms["a"].control_calls and latency is None:
            latency = plan.partitions["main"].cycle_count - 1 - fired_at
    assert latency == 1
    assert arms["b"].control_calls == 0 and arms["c"].control_calls == 0


def test_inactive_group_holds_its_control_outputs():
    plan, source, coord, arms = table2_robot()
    pulse_on(source, "start_ab")
    for _ in range(4):
        plan.cycle()
    held = arms["a"].co[0]
    assert held == arms["a"].control_calls > 0
    source.levels["start_ab"] = 0.0
    pulse_on(source, "a_done")
    plan.cycle()  # transition 1 fires: A ready again, B still active
    assert coord.marking.marked == ("A2", "B1", "C2")
    calls_a, calls_b = arms["a"].control_calls, arms["b"].control_calls
    sensed = arms["a"].sense_calls
    for _ in range(3):
        plan.cycle()
    # the gate closed at the next boundary: no control pass since, sense passes continue
    assert arms["a"].control_calls == calls_a
    assert arms["a"].co[0] == calls_a  # output held at its last value
    assert arms["a"].sense_calls == sensed + 3
    assert arms["b"].control_calls == calls_b + 3


def test_event_while_not_enabled_is_counted_logged_and_dropped(caplog):
    plan, source, coord, arms = table2_robot()
    with caplog.at_level(logging.WARNING, logger="mcaframe.petri"):
        pulse_on(source, "a_done")  # A is not active: transition 1 is not enabled
        plan.cycle()
    assert coord.missed_events["a_done"] == 1
    assert coord.so[coord.SO.missed_events] == 1
    assert "a_done" in caplog.text and "dropped" in caplog.text
    assert coord.marking.marked == ("A2", "B2", "C2")
    pulse_on(source, "start_a")
    plan.cycle()
    plan.cycle()
    # the dropped a_done was not kept: A stays active although a_done is still high
    assert coord.marking.marked == ("A1", "B2", "C2")
    source.levels["a_done"] = 0.0
    plan.cycle()
    pulse_on(source, "a_done")  # a new rising edge now fires transition 1
    plan.cycle()
    assert coord.marking.marked == ("A2", "B2", "C2")
    assert coord.missed_events["a_done"] == 1


def test_listener_sees_each_firing_with_its_event():
    plan, source, coord, arms = table2_robot()
    seen = []
    coord.add_listener(lambda firing: seen.append((firing.name, firing.event,
                                                   firing.marking.marked)))
    pulse_on(source, "start_bc")
    plan.cycle()
    source.levels["start_bc"] = 0.0
    pulse_on(source, "c_done")
    plan.cycle()
    assert seen == [("8", "start_bc", ("A2", "B1", "C1")), ("3", "c_done", ("A2", "B1", "C2"))]


def guarded_net(initial_active: bool = False):
    return (NetBuilder("guarded")
            .place("idle", initial=0 if initial_active else 1)
            .place("busy", initial=1 if initial_active else 0, group="worker")
            .transition("go", ["idle"], ["busy"], guard="ready > 0.5 and load < 3")
            .transition("stop", ["busy"], ["idle"], event="halt")
            .build())


def test_guarded_controllable_transition_fires_when_condition_holds():
    robot = Group("robot")
    source = robot.add(EventSource("inputs", ("halt", "ready", "load")))
    coord = robot.add(CoordinationModule("coord", guarded_net()))
    worker = robot.add(Group("worker"))
    ctl = worker.add(CountingController("ctl"))
    coord.bind(robot, "worker", worker)
    robot.sensor_edge(source, coord)
    plan = robot.compile()
    plan.start()
    assert coord.element_names("si") == ("halt", "ready", "load")
    source.levels["load"] = 5.0
    source.levels["ready"] = 1.0
    plan.cycle()
    assert coord.marking.marked == ("idle",)  # guard false: load too high
    source.levels["load"] = 1.0
    plan.cycle()
    assert coord.marking.marked == ("busy",)
    plan.cycle()
    assert ctl.control_calls == 1


def test_initially_active_group_runs_from_the_first_cycle():
    robot = Group("robot")
    source = robot.add(EventSource("inputs", ("halt", "ready", "load")))
    coord = robot.add(CoordinationModule("coord", guarded_net(initial_active=True)))
    worker = robot.add(Group("worker"))
    ctl = worker.add(CountingController("ctl"))
    coord.bind(robot, "worker", worker)
    robot.sensor_edge(source, coord)
    plan = robot.compile()
    plan.start()
    plan.cycle()
    assert ctl.control_calls == 1


def test_binding_an_unknown_group_is_refused():
    robot = Group("robot")
    coord = robot.add(CoordinationModule("coord", load_net("table2")))
    other = robot.add(Group("other"))
    with pytest.raises(StructureError, match="no group 'z'"):
        coord.bind(robot, "z", other)


def test_reset_returns_to_m0():
    plan, source, coord, arms = table2_robot()
    pulse_on(source, "start_abc")
    plan.cycle()
    assert coord.marking.marked == ("A1", "B1", "C1")
    source.levels["start_abc"] = 0.0
    plan.reset()
    assert coord.marking.marked == ("A2", "B2", "C2")
    assert coord.co[coord.CO.a_active] == 0.0 and coord.co[coord.CO.m_a2] == 1.0


class SafeController(CountingController):
    """Declares the value its command takes while its group is gated off."""

    safe_controller_outputs = {"command": -1.0}


def test_gated_off_group_takes_its_declared_safe_value():
    net = load_net("table2")
    robot = Group("robot")
    source = robot.add(EventSource("events", net.events))
    coord = robot.add(CoordinationModule("coord", net))
    sub = robot.add(Group("sub_a"))
    ctl = sub.add(SafeController("ctl"))
    coord.bind(robot, "a", sub)
    robot.sensor_edge(source, coord)
    plan = robot.compile()
    plan.start()
    pulse_on(source, "start_a")
    plan.cycle()
    plan.cycle()
    assert ctl.co[0] == 1.0
    source.levels["start_a"] = 0.0
    pulse_on(source, "a_done")
    plan.cycle()
    plan.cycle()
    assert ctl.co[0] == -1.0


def test_net_in_its_own_container_gates_a_group_in_another():
    net = load_net("table2")
    robot = Group("robot")
    source = robot.add(EventSource("events", net.events), container="coord")
    coord = robot.add(CoordinationModule("coord", net), container="coord")
    sub = robot.add(Group("sub_a"))
    ctl = sub.add(CountingController("ctl"))
    coord.bind(robot, "a", sub)
    robot.sensor_edge(source, coord)
    plan = robot.compile()
    plan.start()
    fast, slow = plan.partitions["main"], plan.partitions["coord"]
    fast.cycle()
    pulse_on(source, "start_a")
    slow.cycle()  # the net's container fires transition 4
    assert ctl.control_calls == 0
    fast.cycle()  # the group's next cycle boundary sees the flag
    assert ctl.control_calls == 1
