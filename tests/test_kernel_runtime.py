"""Run-time behaviour of a plan: failures, gating, containers, lifecycle hooks."""

import pytest
from kernel_blocks import Constant, Explodes, LateEstimate, Relay, Scale

from mcaframe import Group, Module, ModuleError
from mcaframe.structure import ContainerInfo, GateInfo


def _two_subsystems():
    root = Group("robot")
    src = root.add(Constant("src", {"x": 1.0}))
    arm = root.add(Group("arm"))
    bad = arm.add(Explodes("sensor", at_cycle=2))
    after = arm.add(Scale("after"))
    arm.sensor_edge(bad, after)
    arm.export("si", bad)
    head = root.add(Group("head"))
    good = head.add(Scale("good", gain=3.0))
    head.export("si", good)
    root.sensor_edge(src, arm)
    root.sensor_edge(src, head)
    return root, bad, after, good


def test_exception_stops_the_modules_group_and_names_path_and_cycle():
    root, bad, after, good = _two_subsystems()
    plan = root.compile()
    plan.start()
    plan.cycle()
    plan.cycle()
    with pytest.raises(ModuleError) as error:
        plan.cycle()
    assert error.value.path == "robot/arm/sensor"
    assert error.value.cycle == 2
    assert error.value.phase == "sense"
    assert "sensor cable cut" in str(error.value)
    assert bad.lifecycle == "error" and bad.stopped
    assert after.lifecycle == "stopped"
    assert plan.errors and plan.errors[0] is error.value
    # the rest of the robot keeps running; the failed group stays out
    good.so[0] = 0.0
    plan.cycle()
    assert good.so[0] == 3.0  # recomputed: its sense() ran
    assert bad.calls == 2


def test_gate_holds_control_pass_and_switches_at_the_next_cycle():
    class Switch(Module):
        controller_outputs = ("arm_active",)

        def __init__(self, name):
            super().__init__(name)
            self.on = 0.0

        def control(self):
            self.co[0] = self.on

    class Deactivated(Relay):
        def __init__(self, name):
            super().__init__(name)
            self.deactivations = 0

        def on_deactivate(self):
            self.deactivations += 1
            self.co[0] = -1.0  # declared safe value

    root = Group("robot")
    switch = root.add(Switch("net"))
    arm = root.add(Group("arm"))
    relay = arm.add(Deactivated("relay"))
    arm.export("ci", relay)
    root.gate(arm, switch, "arm_active")
    plan = root.compile()
    arm.ci[0] = 0.0
    plan.cycle()  # gate reads 0 at this boundary -> arm inactive from the next cycle
    plan.cycle()
    assert relay.deactivations == 1 and relay.co[0] == -1.0
    arm.ci[0] = 4.0
    switch.on = 1.0
    plan.cycle()  # switch writes 1 during this control pass
    assert relay.co[0] == -1.0  # held: activation takes effect at the next boundary
    plan.cycle()
    assert relay.co[0] == 4.0
    assert plan.structure().gates == (GateInfo("robot/arm", "robot/net", "arm_active"),)


def test_set_active_by_path_and_declared_safe_outputs():
    class Brake(Relay):
        safe_controller_outputs = {"u": -9.0}

    root = Group("robot")
    arm = root.add(Group("arm"))
    relay = arm.add(Relay("relay"))
    brake = arm.add(Brake("brake", inputs=("u",)))
    arm.export("ci", brake)
    arm.export("ci", relay)
    plan = root.compile()
    arm.ci[0] = 1.0
    plan.cycle()
    assert brake.co[0] == 1.0
    plan.set_active("robot/arm", False)
    plan.cycle()
    assert relay.co[0] == 1.0 and brake.co[0] == -9.0  # last value held / declared safe value
    assert not plan.is_active("robot/arm")
    plan.set_active("robot/arm", True)
    plan.cycle()
    assert relay.co[0] == 1.0 and brake.co[0] == 1.0


def test_containers_hand_over_latest_complete_value():
    root = Group("robot")
    src = root.add(Constant("src", {"a": 1.0, "b": 2.0}), container="fast")
    slow = root.add(Scale("slow", inputs=("a", "b"), gain=1.0), container="slow")
    root.sensor_edge(src, slow)
    plan = root.compile()
    assert set(plan.partitions) == {"fast", "slow"}
    fast, slow_part = plan.partitions["fast"], plan.partitions["slow"]
    slow_part.cycle()
    assert list(slow.so) == [0.0, 0.0]  # nothing published yet
    fast.cycle()
    src._values = [10.0, 20.0]
    slow_part.cycle()
    assert list(slow.so) == [1.0, 2.0]  # the last publication, not the module's new state
    fast.cycle()
    slow_part.cycle()
    assert list(slow.so) == [10.0, 20.0]
    assert plan.structure().containers == (ContainerInfo("fast", ("robot/src",)),
                                           ContainerInfo("slow", ("robot/slow",)))


def test_lifecycle_hooks_and_reset():
    events = []

    class Hooked(Scale):
        def start(self):
            events.append(("start", self.name))

        def stop(self):
            events.append(("stop", self.name))

        def reset(self):
            events.append(("reset", self.name))

    root = Group("robot")
    root.add(Hooked("a"))
    root.add(Hooked("b"))
    plan = root.compile()
    plan.start()
    plan.buffer[:] = 3.0
    plan.reset()
    assert not plan.buffer.any()
    plan.stop()
    assert events == [("start", "a"), ("start", "b"), ("reset", "a"), ("reset", "b"),
                      ("stop", "b"), ("stop", "a")]


def test_cycle_timed_attributes_time_to_each_module():
    import numpy as np

    root = Group("robot")
    root.add(Constant("src", {"x": 1.0}))
    root.add(Scale("a", inputs=("y",)))
    partition = root.compile().partitions["main"]
    ns = np.zeros(len(partition.modules))
    partition.cycle_timed(ns)
    assert (ns > 0).all()
    assert partition.step_paths == ["robot/src", "robot/a"]


def test_target_resolution_errors_and_local_factories(tmp_path, monkeypatch):
    from mcaframe.errors import TargetError
    from mcaframe.targets import resolve_target

    with pytest.raises(TargetError, match="unknown TARGET 'nope'.*example"):
        resolve_target("nope")
    with pytest.raises(TargetError, match="has no attribute 'missing'"):
        resolve_target("mcaframe.groups.example:missing")
    (tmp_path / "my_robot.py").write_text(
        "from mcaframe import Group\n\ndef build():\n    return Group('mine')\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("sys.path", [p for p in __import__("sys").path if p not in ("", ".")])
    assert resolve_target("my_robot:build").name == "mine"
    with pytest.raises(TargetError, match="expected a Group"):
        (tmp_path / "bad_robot.py").write_text("def build():\n    return 3\n")
        resolve_target("bad_robot:build")


def test_describing_a_running_group_leaves_its_plan_alone_and_recompiling_is_refused():
    from mcaframe import StructureError

    root = Group("robot")
    src = root.add(Constant("src", {"x": 1.0}))
    scale = root.add(Scale("scale", gain=2.0))
    root.sensor_edge(src, scale)
    plan = root.compile()
    plan.cycle()
    structure = root.structure()
    assert [m.path for m in structure.modules] == ["robot", "robot/src", "robot/scale"]
    src._values = [5.0]
    plan.cycle()
    assert scale.so[0] == 10.0  # still wired through the running plan's buffer
    newer = root.compile()
    with pytest.raises(StructureError, match="no longer owns its modules"):
        plan.cycle()
    newer.cycle()
    assert scale.so[0] == 10.0


def test_a_group_whose_container_runs_no_leaf_still_shows_its_ports():
    root = Group("robot")
    arm = root.add(Group("arm"))  # container "main", but no leaf of its own runs there
    encoder = arm.add(Constant("encoder", {"q": 1.0}), container="fast")
    arm.export("so", encoder)
    plan = root.compile()
    assert list(plan.partitions) == ["fast"]
    plan.partitions["fast"].cycle()
    assert arm.so.tolist() == [1.0]


def test_a_group_port_shows_an_output_after_the_pass_that_writes_it():
    root = Group("robot")
    arm = root.add(Group("arm"))
    arm.export("so", arm.add(LateEstimate("estimate")))
    plan = root.compile(check_passes=True)
    for cycle in range(1, 4):
        plan.cycle()
        assert arm.so.tolist() == [float(cycle)]
