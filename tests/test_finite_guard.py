"""The finite-value guard: NaN and inf never reach a module declaring
`finite_controller_inputs`; the last finite value is held, the producer is named, a net can
react, and the run reports it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mcaframe import Group, Module
from mcaframe.batch import Batch
from mcaframe.coordination import CoordinationModule
from mcaframe.executor import Executor
from mcaframe.finite_guard import FiniteGuardMonitor
from mcaframe.petri import NetBuilder

NAN, INF = float("nan"), float("inf")


class Script(Module):
    """Controller outputs from a per-cycle script: {cycle: (u, v)}, else (cycle, -cycle)."""

    controller_outputs = ("u", "v")

    def __init__(self, name, script):
        super().__init__(name)
        self.script = script
        self.k = 0

    def control(self):
        self.co[:] = self.script.get(self.k, (self.k, -self.k))
        self.k += 1


class Actuator(Module):
    """Stands in for a driver: keeps what its control() saw."""

    finite_controller_inputs = True
    controller_inputs = ("a", "b")

    def __init__(self, name):
        super().__init__(name)
        self.seen = []

    def control(self):
        self.seen.append(tuple(float(x) for x in self.ci))


class PlainActuator(Actuator):
    finite_controller_inputs = False


def arm_robot(script, actuator=Actuator, container=None):
    root = Group("robot")
    upper = root.add(Group("planner", container=container))
    source = upper.add(Script("ik", script))
    upper.export("co", source)
    arm = root.add(Group("arm"))
    driver = arm.add(actuator("driver"))
    arm.export("ci", driver, rename={"a": "a", "b": "b"})
    root.control_edge(upper, arm, {"u": "a", "v": "b"})
    return root, driver


def cycles(plan, n):
    for _ in range(n):
        for partition in plan.partitions.values():
            partition.time.cycle = partition.cycle_count
            partition.cycle()


def test_non_finite_values_are_held_and_the_producer_is_named(caplog):
    root, driver = arm_robot({2: (NAN, 5.0), 3: (NAN, INF), 4: (-INF, 1.0)})
    plan = root.compile()
    cycles(plan, 6)
    # cycle k: u = k, v = -k, except where scripted; each bad element keeps its last finite value
    assert driver.seen == [(0, 0), (1, -1), (1, 5), (1, 5), (1, 1), (5, -5)]
    assert all(math.isfinite(x) for row in driver.seen for x in row)
    events = list(plan.finite_guard.events)
    assert [(e.element, repr(e.value), e.held, e.cycle, e.count) for e in events] == [
        ("a", "nan", 1.0, 2, 1), ("a", "nan", 1.0, 3, 2), ("b", "inf", 5.0, 3, 1),
        ("a", "-inf", 1.0, 4, 3)]
    assert {e.module for e in events} == {"robot/arm/driver"}
    assert {e.producer for e in events if e.element == "a"} == {"robot/planner/ik.co.u"}
    assert {e.producer_module for e in events} == {"robot/planner/ik"}
    assert str(events[0]) == ("'robot/arm/driver.ci.a' received nan from robot/planner/ik.co.u "
                              "at cycle 2: holding its last finite value 1")
    # logged once per element, the rest counted
    logged = [r.getMessage() for r in caplog.records if "finite guard" in r.getMessage()]
    assert len(logged) == 2
    assert plan.finite_guard.summary() == [
        {"module": "robot/arm/driver", "element": "a", "count": 3, "first_cycle": 2,
         "first_time": 0.0, "value": "nan", "producer": "robot/planner/ik.co.u"},
        {"module": "robot/arm/driver", "element": "b", "count": 1, "first_cycle": 3,
         "first_time": 0.0, "value": "inf", "producer": "robot/planner/ik.co.v"}]


def test_the_guard_is_opt_in_per_class_and_can_be_switched_off_per_instance():
    root, driver = arm_robot({1: (NAN, 0.0)}, actuator=PlainActuator)
    plan = root.compile()
    cycles(plan, 2)
    assert math.isnan(driver.seen[1][0]) and plan.finite_guard.guarded == []
    root, driver = arm_robot({1: (NAN, 0.0)})
    driver.finite_controller_inputs = False
    plan = root.compile()
    cycles(plan, 2)
    assert math.isnan(driver.seen[1][0]) and not plan.finite_guard.events


def test_an_input_written_from_outside_is_guarded_and_described():
    root = Group("robot")
    driver = root.add(Actuator("driver"))
    root.export("ci", driver)
    plan = root.compile()
    root.ci[:] = (0.5, 0.25)
    cycles(plan, 1)
    root.ci[:] = (NAN, 0.5)
    cycles(plan, 1)
    assert driver.seen == [(0.5, 0.25), (0.5, 0.5)]
    (event,) = plan.finite_guard.events
    assert event.producer == "outside the plan (plan input robot.ci.a)"
    assert event.producer_module is None


def test_values_handed_over_from_another_container_are_guarded():
    root, driver = arm_robot({1: (INF, 0.0)}, container="planning")
    plan = root.compile()
    assert set(plan.partitions) == {"planning", "main"}
    cycles(plan, 3)  # the driver sees the planner's previous completed cycle
    assert all(math.isfinite(x) for row in driver.seen for x in row)
    (event,) = plan.finite_guard.events
    assert event.producer == "robot/planner/ik.co.u" and event.module == "robot/arm/driver"


class BatchedActuator(Actuator):
    """Same, with a batched control pass (the guard must run before the batch)."""

    @classmethod
    def batch_method(cls, phase: str, batch: Batch):
        if phase != "control":
            return None
        members, ci = batch.modules, batch.ci

        def control():
            for module, row in zip(members, ci, strict=True):
                module.seen.append(tuple(float(x) for x in row))

        return control


def test_batched_members_are_guarded_one_by_one():
    root = Group("robot")
    drivers = []
    for k in range(3):
        arm = root.add(Group(f"arm{k}"))
        source = arm.add(Script("ik", {1: (NAN, 0.0)} if k == 1 else {}))
        drivers.append(arm.add(BatchedActuator("driver")))
        arm.control_edge(source, drivers[-1], {"u": "a", "v": "b"})
    plan = root.compile()
    assert plan.partitions["main"].describe_batches()  # the control pass runs batched
    cycles(plan, 3)
    assert drivers[1].seen == [(0, 0), (0, 0), (2, -2)]
    assert drivers[0].seen == drivers[2].seen == [(0, 0), (1, -1), (2, -2)]
    (event,) = plan.finite_guard.events
    assert event.module == "robot/arm1/driver" and event.producer == "robot/arm1/ik.co.u"


def test_an_overflowing_sum_of_finite_values_is_not_a_false_alarm():
    root, driver = arm_robot({1: (1e308, 1e308)})
    plan = root.compile()
    cycles(plan, 2)
    assert driver.seen[1] == (1e308, 1e308) and not plan.finite_guard.events


def halt_net():
    return (NetBuilder("guard_reaction")
            .place("moving", initial=1, group="arm")
            .place("halted")
            .transition("halt", ["moving"], ["halted"], event="held")
            .build())


def test_a_coordination_net_reacts_to_the_guard_through_the_monitor():
    root, driver = arm_robot({3: (NAN, 0.0)})
    monitor = root.add(FiniteGuardMonitor("guard"))
    coordination = root.add(CoordinationModule("coordination", halt_net()))
    root.sensor_edge(monitor, coordination, {"held": "held"})
    coordination.bind(root, "arm", root.find("arm"))
    plan = root.compile()
    plan.start()
    cycles(plan, 8)
    # cycle 3 held a value; the monitor reports it in cycle 4's sense pass, the net fires
    # then, and the arm's control pass is gated off from cycle 5 on
    assert len(driver.seen) == 5
    assert coordination.net_state.is_marked("halted")
    assert monitor.named("so") == {"held": 0.0, "held_total": 1.0}


def test_the_executor_reports_held_values_and_fails_the_run():
    root, driver = arm_robot({5: (NAN, 0.0), 6: (NAN, 0.0)})
    lines = []
    result = Executor(root.compile(), 100.0, log=lines.append, print_table=False).run(cycles=10)
    assert result.exit_code == 1 and result.reason == "end"
    assert result.held == [{
        "module": "robot/arm/driver", "element": "a", "count": 2, "first_cycle": 5,
        "first_time": 0.05, "value": "nan", "held": 4.0, "producer": "robot/planner/ik.co.u",
        "producer_module": "robot/planner/ik"}]
    assert ("error: finite guard: 'robot/arm/driver.ci.a' held 2 non-finite value(s), the first "
            "(nan) at cycle 5 from robot/planner/ik.co.u") in lines


def test_reset_forgets_held_values():
    root, driver = arm_robot({1: (NAN, 0.0)})
    plan = root.compile()
    cycles(plan, 2)
    assert plan.finite_guard.total == 1
    plan.reset()
    assert plan.finite_guard.total == 0 and plan.finite_guard.summary() == []
    source = plan.find("planner/ik")
    source.k, source.script = 0, {0: (NAN, 0.0)}
    cycles(plan, 1)
    assert driver.seen[-1] == (0.0, 0.0)  # the last good value was forgotten too


@pytest.mark.parametrize("value", [NAN, INF, -INF])
def test_every_non_finite_kind_is_caught(value):
    root, driver = arm_robot({1: (value, value)})
    plan = root.compile()
    cycles(plan, 2)
    assert driver.seen[1] == (0.0, 0.0)
    assert len(plan.finite_guard.events) == 2
    assert np.all(np.isfinite(driver.ci))  # what the recorder logs is the held value too
