"""Inputs read in place: which edges share memory, and that sharing never changes a result."""

import numpy as np
import pytest
from kernel_blocks import Constant, LateEstimate, Relay, Scale

from mcaframe import Group, Module, ModuleError, PassError, StructureError


class Counter(Module):
    """so = cycle count; a producer whose output changes every cycle."""

    sensor_outputs = ("x",)
    controller_outputs = ("u",)

    def __init__(self, name):
        super().__init__(name)
        self.count = 0.0

    def sense(self):
        self.count += 1.0
        self.so[0] = self.count

    def control(self):
        self.co[0] = 10.0 * self.count


class Watcher(Module):
    """Reads its sensor input in both passes: what MCA2 controllers commonly do."""

    sensor_inputs = ("x",)
    sensor_outputs = ("x",)
    controller_outputs = ("seen",)

    def sense(self):
        self.so[:] = self.si

    def control(self):
        self.co[0] = self.si[0]


class WritesItsInput(Module):
    sensor_inputs = ("x",)

    def sense(self):
        self.si[0] = 0.0


def test_same_pass_edge_shares_the_producers_output_read_only():
    root = Group("robot")
    src = root.add(Constant("src", {"x": 2.0}))
    scale = root.add(Scale("scale"))
    root.sensor_edge(src, scale)
    plan = root.compile()
    assert np.shares_memory(scale.si, src.so)
    assert not scale.si.flags.writeable
    plan.cycle()
    assert scale.so[0] == 4.0
    slot = plan.slot(scale, "si", "x")
    assert plan.buffer[slot] == 2.0  # the input's own slot is complete at the cycle boundary


def test_delay_and_co_to_si_edges_keep_last_cycles_value():
    root = Group("robot")
    counter = root.add(Counter("counter"))
    delayed = root.add(Watcher("delayed"))
    from_control = root.add(Watcher("from_control"))
    root.delay_edge(counter, "so", delayed, "si")
    root.cross_edge(counter, "co", from_control, "si", {"u": "x"})
    plan = root.compile()
    assert not np.shares_memory(delayed.si, counter.so)
    assert not np.shares_memory(from_control.si, counter.co)
    seen = []
    for _ in range(3):
        plan.cycle()
        seen.append((delayed.so[0], from_control.so[0]))
    assert seen == [(0.0, 0.0), (1.0, 10.0), (2.0, 20.0)]


def test_partly_driven_and_fan_in_vectors_are_copied():
    root = Group("robot")
    a = root.add(Constant("a", {"x": 1.0}))
    b = root.add(Constant("b", {"y": 5.0}))
    adjacent = root.add(Scale("adjacent", inputs=("x", "y"), gain=1.0))
    crossed = root.add(Scale("crossed", inputs=("y", "x"), gain=1.0))
    partial = root.add(Scale("partial", inputs=("x", "z"), gain=1.0))
    for consumer in (adjacent, crossed):
        root.sensor_edge(a, consumer)
        root.sensor_edge(b, consumer)
    root.sensor_edge(a, partial)
    plan = root.compile()
    # a.so and b.so lie side by side in the buffer, in the order 'adjacent' reads them
    assert np.shares_memory(adjacent.si, a.so) and np.shares_memory(adjacent.si, b.so)
    assert not np.shares_memory(crossed.si, a.so) and not np.shares_memory(crossed.si, b.so)
    assert not crossed.si.flags.writeable  # fully driven: read-only even though copied
    assert partial.si.flags.writeable  # 'z' is not driven by any edge: the module's own
    partial.si[1] = 3.0
    plan.cycle()
    assert adjacent.so.tolist() == [1.0, 5.0]
    assert crossed.so.tolist() == [5.0, 1.0]
    assert partial.so.tolist() == [1.0, 3.0]


def test_input_read_in_the_control_pass_matches_the_sense_pass_value():
    root = Group("robot")
    counter = root.add(Counter("counter"))
    watcher = root.add(Watcher("watcher"))
    root.sensor_edge(counter, watcher)
    plan = root.compile()
    assert np.shares_memory(watcher.si, counter.so)
    for cycle in range(1, 4):
        plan.cycle()
        assert watcher.so[0] == watcher.co[0] == float(cycle)


def test_control_edges_are_copied_so_commands_changed_at_the_boundary_wait_a_cycle():
    class Commander(Module):
        controller_outputs = ("u",)
        safe_controller_outputs = {"u": -1.0}

        def __init__(self, name):
            super().__init__(name)
            self.count = 0.0

        def control(self):
            self.count += 1.0
            self.co[0] = self.count

    root = Group("robot")
    arm = root.add(Group("arm"))
    commander = arm.add(Commander("commander"))
    arm.export("co", commander)
    reader = root.add(ReadsCommandWhileSensing("reader"))
    root.control_edge(arm, reader)
    plan = root.compile()
    assert not np.shares_memory(reader.ci, commander.co)
    assert not reader.ci.flags.writeable
    seen = []
    for cycle in range(5):
        if cycle == 3:
            plan.set_active("robot/arm", False)  # safe value written at this boundary
        plan.cycle()
        seen.append(reader.so[0])
    assert seen == [0.0, 1.0, 2.0, 3.0, -1.0]  # last cycle's command, as a copy delivers it


def test_writing_an_input_fails_with_the_module_path_and_a_hint():
    root = Group("robot")
    src = root.add(Constant("src", {"x": 2.0}))
    bad = root.add(WritesItsInput("bad"))
    root.sensor_edge(src, bad)
    plan = root.compile()
    with pytest.raises(ModuleError) as error:
        plan.cycle()
    assert error.value.path == "robot/bad"
    assert "read-only" in str(error.value) and "producer's output" in str(error.value)
    assert src.so[0] == 2.0  # the producer's output is untouched


def test_sharing_gives_the_numbers_of_explicit_copies():
    """The same graph, once with shared inputs and once with compile(share_inputs=False)."""

    def build():
        root = Group("robot")
        counter = root.add(Counter("counter"))
        first = root.add(Watcher("first"))
        second = root.add(Scale("second", gain=3.0))
        relay = root.add(Relay("relay", inputs=("seen",)))
        root.sensor_edge(counter, first)
        root.sensor_edge(first, second)
        root.control_edge(first, relay)
        return root, [first, second, relay]

    shared_root, shared = build()
    copied_root, copied = build()
    shared_plan = shared_root.compile()
    copied_plan = copied_root.compile(share_inputs=False)
    assert not copied_plan.shared_links and copied[0].si.flags.writeable
    assert len(shared_plan.shared_links) == 2  # the two sensor edges; the control edge copies
    assert not np.shares_memory(copied[0].si, copied_root.child("counter").so)
    for _ in range(5):
        shared_plan.cycle()
        copied_plan.cycle()
        np.testing.assert_array_equal(shared_plan.buffer, copied_plan.buffer)
    assert shared[2].co[0] == 5.0


class EarlyCommand(Module):
    """Writes its controller output in sense() and says so, as CoordinationModule does."""

    output_passes = {"so": "sense", "co": "sense"}
    controller_outputs = ("u",)

    def __init__(self, name):
        super().__init__(name)
        self.count = 0.0

    def sense(self):
        self.count += 1.0
        self.co[0] = self.count


class ReadsCommandWhileSensing(Module):
    controller_inputs = ("u",)
    sensor_outputs = ("u",)

    def sense(self):
        self.so[:] = self.ci


class Undeclared(EarlyCommand):
    output_passes = Module.output_passes  # but still writes co in sense()


def test_an_output_written_in_the_other_pass_is_copied_not_shared():
    root = Group("robot")
    early = root.add(EarlyCommand("early"))
    reader = root.add(ReadsCommandWhileSensing("reader"))
    root.control_edge(early, reader)
    plan = root.compile(check_passes=True)
    assert not np.shares_memory(reader.ci, early.co)
    sensed = []
    for _ in range(3):
        plan.cycle()
        sensed.append(reader.so[0])
    assert sensed == [0.0, 1.0, 2.0]  # the command delivered by last cycle's control pass


def test_check_passes_names_the_module_the_method_and_the_elements():
    root = Group("robot")
    root.add(Undeclared("liar"))
    plan = root.compile(check_passes=True)
    with pytest.raises(ModuleError) as error:
        plan.cycle()
    assert error.value.path == "robot/liar" and error.value.phase == "sense"
    assert isinstance(error.value.cause, PassError)
    assert "sense() wrote co element(s) u" in str(error.value)
    assert "declares co for control()" in str(error.value)
    quiet = Group("robot")
    quiet.add(Undeclared("liar"))
    quiet.compile(check_passes=False).cycle()  # unchecked plans do not pay for the check


def test_a_bad_output_passes_declaration_is_refused_at_compile():
    class Confused(EarlyCommand):
        output_passes = {"co": "later"}

    root = Group("robot")
    root.add(Confused("confused"))
    with pytest.raises(StructureError, match=r"robot/confused: Confused.output_passes has 'co'"):
        root.compile()


class ControlReader(Module):
    controller_inputs = ("x",)
    controller_outputs = ("seen",)

    def control(self):
        self.co[0] = self.ci[0]


def test_the_control_pass_orders_by_the_pass_that_writes_each_output():
    root = Group("robot")
    reader = root.add(ControlReader("reader"))  # added first: the heap would run it first
    late = root.add(LateEstimate("late"))
    root.cross_edge(late, "so", reader, "ci")
    plan = root.compile(check_passes=True)
    assert plan.structure().order.control == ("robot/late", "robot/reader")
    plan.cycle()
    assert reader.co[0] == 1.0  # this cycle's estimate


def test_an_output_written_in_sense_is_no_control_pass_dependency():
    class Supervisor(Module):
        output_passes = {"so": "sense", "co": "sense"}  # like CoordinationModule
        controller_inputs = ("done",)
        controller_outputs = ("u",)

        def sense(self):
            self.co[0] = 1.0 - self.ci[0]

    root = Group("robot")
    supervisor = root.add(Supervisor("supervisor"))
    relay = root.add(Relay("relay", inputs=("u",), outputs=("done",)))
    root.control_edge(supervisor, relay)
    root.control_edge(relay, supervisor)  # a ring, but not within one pass
    plan = root.compile(check_passes=True)
    values = []
    for _ in range(4):
        plan.cycle()
        values.append((supervisor.co[0], relay.co[0]))
    assert values == [(1.0, 1.0), (0.0, 0.0), (1.0, 1.0), (0.0, 0.0)]


def test_a_failed_modules_input_slots_freeze_as_copies_would():
    class BreaksAtThree(Watcher):
        def sense(self):
            if self.si[0] >= 3.0:
                raise RuntimeError("overheated")
            super().sense()

    root = Group("robot")
    counter = root.add(Counter("counter"))
    unit = root.add(Group("unit"))
    fragile = unit.add(BreaksAtThree("fragile"))
    unit.export("si", fragile)
    root.sensor_edge(counter, unit)
    plan = root.compile()
    slot = plan.slot(fragile, "si", "x")
    plan.cycle()
    plan.cycle()
    with pytest.raises(ModuleError):
        plan.cycle()
    assert plan.buffer[slot] == 3.0  # refreshed in the failing cycle, as a copy was made
    plan.cycle()
    plan.cycle()
    assert counter.so[0] == 5.0 and plan.buffer[slot] == 3.0


def test_a_failed_units_stop_hooks_run_after_the_rest_of_the_cycle():
    class Driver(Module):
        sensor_outputs = ("q",)
        controller_inputs = ("go",)

        def __init__(self, name):
            super().__init__(name)
            self.calls = 0

        def sense(self):
            self.so[0] = 1.0

        def control(self):
            self.calls += 1
            if self.calls == 2:
                raise RuntimeError("bus off")

        def stop(self):
            self.so[:] = np.nan  # marks its measurements invalid

    class Consumer(Module):
        sensor_inputs = ("q",)
        controller_outputs = ("cmd",)

        def control(self):
            self.co[0] = 2.0 * self.si[0]

    root = Group("robot")
    arm = root.add(Group("arm"))
    driver = arm.add(Driver("driver"))
    arm.export("so", driver)
    controller = root.add(Group("controller"))
    consumer = controller.add(Consumer("pd"))
    controller.export("si", consumer)
    root.sensor_edge(arm, controller)
    plan = root.compile()
    plan.start()
    assert np.shares_memory(consumer.si, driver.so)
    assert plan.structure().order.control == ("robot/arm/driver", "robot/controller/pd")
    plan.cycle()
    with pytest.raises(ModuleError, match="bus off"):
        plan.cycle()
    assert consumer.co[0] == 2.0  # computed from what was sensed in the failing cycle
    assert np.isnan(driver.so[0]) and driver.lifecycle == "error"  # then the unit stopped
