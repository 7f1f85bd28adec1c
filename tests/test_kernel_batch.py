"""Batched execution: same-class modules as one call, with exactly the per-module results."""

import numpy as np
import pytest
from kernel_blocks import Constant, Relay

from mcaframe import Group, Module, ModuleError, Parameter, PassError
from mcaframe.batch import Batch, MemberError


class Axis(Module):
    """Integrates its sensor input (scaled by `gain`) and commands target - position."""

    sensor_inputs = ("u",)
    sensor_outputs = ("x",)
    controller_inputs = ("target",)
    controller_outputs = ("cmd",)
    gain = Parameter(1.0, range=(-10.0, 10.0))

    def __init__(self, name, **params):
        super().__init__(name, **params)
        self.state = np.zeros(1)
        self.alone = 0  # per-module calls, to see which way a cycle ran

    def sense(self):
        self.alone += 1
        self.state += self.gain * self.si
        self.so[:] = self.state

    def control(self):
        self.alone += 1
        self.co[:] = self.ci - self.so

    @classmethod
    def batch_method(cls, phase: str, batch: Batch):
        if phase == "sense":
            state, gain, si, so = batch.stack("state"), batch.parameter("gain"), batch.si, batch.so

            def sense():
                np.add(state, gain * si, out=state)
                np.copyto(so, state)

            return sense
        ci, so, co = batch.ci, batch.so, batch.co
        return lambda: np.subtract(ci, so, out=co)


class LoudAxis(Axis):
    """Its batched sense also writes the controller output: a pass violation."""

    @classmethod
    def batch_method(cls, phase: str, batch: Batch):
        co = batch.co
        return (lambda: co.fill(7.0)) if phase == "sense" else None


class FailingAxis(Axis):
    @classmethod
    def batch_method(cls, phase: str, batch: Batch):
        def explode():
            raise RuntimeError("vector unit on fire")

        return explode if phase == "sense" else None


def robot(count=3, cls=Axis, gains=None):
    root = Group("robot")
    axes = []
    for k in range(count):
        group = root.add(Group(f"arm{k}"))
        source = group.add(Constant("source", {"u": 1.0 + k}))
        axis = group.add(cls("axis", gain=(gains or [1.0] * count)[k]))
        group.sensor_edge(source, axis)
        group.export("ci", axis, ["target"])
        group.export("so", axis, ["x"])
        axes.append(axis)
    return root, axes


def drive(root, plan, cycles):
    for cycle in range(cycles):
        for k, group in enumerate(g for g in root.children if g.is_group):
            group.ci[0] = 10.0 * (k + 1) + cycle
        plan.cycle()


def test_batched_and_unbatched_plans_compute_the_same_buffer():
    batched_root, batched = robot(gains=[1.0, 0.5, -2.0])
    alone_root, alone = robot(gains=[1.0, 0.5, -2.0])
    batched_plan = batched_root.compile()
    alone_plan = alone_root.compile(batch=False)
    found = batched_plan.partitions["main"].describe_batches()
    assert {(b["phase"], len(b["modules"])) for b in found} == {("sense", 3), ("control", 3)}
    assert alone_plan.partitions["main"].describe_batches() == []
    for _ in range(4):
        drive(batched_root, batched_plan, 1)
        drive(alone_root, alone_plan, 1)
        np.testing.assert_array_equal(batched_plan.buffer.view(np.int64),
                                      alone_plan.buffer.view(np.int64))
    assert [a.alone for a in batched] == [0, 0, 0]
    assert [a.alone for a in alone] == [8, 8, 8]
    assert batched[2].state[0] == -2.0 * 3.0 * 4  # rows of the stack are each axis's state
    assert np.shares_memory(batched[0].state, batched[1].state) is False


def test_a_parameter_change_reaches_the_batch_at_the_next_cycle():
    root, axes = robot()
    plan = root.compile()
    drive(root, plan, 1)
    axes[1].gain = 3.0
    drive(root, plan, 1)
    assert [a.so[0] for a in axes] == [2.0, 2.0 + 3.0 * 2.0, 6.0]


def test_a_gated_off_member_makes_that_control_pass_run_alone():
    root, axes = robot()
    plan = root.compile()
    drive(root, plan, 1)
    plan.set_active("robot/arm1", False)
    drive(root, plan, 1)
    assert [a.alone for a in axes] == [1, 0, 1]  # arm1's control did not run
    held = axes[1].co[0]
    drive(root, plan, 1)
    assert axes[1].co[0] == held
    plan.set_active("robot/arm1", True)
    drive(root, plan, 2)
    assert [a.alone for a in axes] == [2, 0, 2]  # batched again
    assert axes[1].co[0] == 10.0 * 2 + 1 - axes[1].so[0]  # computed again, batched


def test_same_class_at_different_levels_or_alone_is_not_batched():
    root = Group("robot")
    first = root.add(Axis("first"))
    second = root.add(Axis("second"))
    root.sensor_edge(first, second, {"x": "u"})
    plan = root.compile()
    assert [b["phase"] for b in plan.partitions["main"].describe_batches()] == ["control"]
    lonely_root, _ = robot(count=1)
    assert lonely_root.compile().partitions["main"].describe_batches() == []


def test_unequally_spaced_or_silenced_members_are_not_batched():
    root, _ = robot()
    root.children[0].add(Constant("spacer", {"s": 0.0}))  # arm0's subtree is one slot longer
    assert root.compile().partitions["main"].describe_batches() == []
    silenced_root, silenced = robot()
    silenced[0].sense = lambda: None
    plan = silenced_root.compile()
    sense_batches = [b for b in plan.partitions["main"].describe_batches()
                     if b["phase"] == "sense"]
    assert sense_batches == [{"phase": "sense", "class": "Axis",
                              "modules": ["robot/arm1/axis", "robot/arm2/axis"]}]


def test_a_failing_batch_fails_every_member_and_the_cycle_finishes():
    root, axes = robot(cls=FailingAxis)
    bystander = root.add(Group("head"))
    counter = bystander.add(Axis("axis"))
    bystander.export("ci", counter, ["target"])
    plan = root.compile()
    with pytest.raises(ModuleError) as error:
        plan.cycle()
    assert error.value.path == "robot/arm0/axis" and error.value.phase == "sense"
    assert "vector unit on fire" in str(error.value)
    assert [e.path for e in plan.errors] == [f"robot/arm{k}/axis" for k in range(3)]
    assert counter.alone == 2  # the head still sensed and controlled
    plan.cycle()
    assert counter.alone == 4 and all(a.lifecycle == "error" for a in axes)


def test_check_passes_covers_batched_calls():
    root, _ = robot(cls=LoudAxis)
    plan = root.compile(check_passes=True)
    with pytest.raises(ModuleError) as error:
        plan.cycle()
    assert isinstance(error.value.cause, PassError)
    assert "robot/arm0/axis: the batched sense() of LoudAxis wrote co element cmd" in str(
        error.value)
    assert [e.path for e in plan.errors] == ["robot/arm0/axis"]  # the row it names only


def test_timed_cycles_split_a_batch_between_its_members():
    root, axes = robot()
    plan = root.compile()
    partition = plan.partitions["main"]
    totals = np.zeros(len(partition.modules), dtype=np.int64)
    for _ in range(3):
        partition.cycle_timed(totals)
    by_path = dict(zip(partition.step_paths, totals.tolist(), strict=True))
    assert all(by_path[a.path] > 0 for a in axes)


def test_reset_restacks_state_that_reset_replaced():
    class Resetting(Axis):
        def reset(self):
            self.state = np.zeros(1)  # a new array: the old stack row is gone

    root, axes = robot(cls=Resetting)
    plan = root.compile()
    drive(root, plan, 2)
    plan.reset()
    drive(root, plan, 1)
    assert [a.so[0] for a in axes] == [1.0, 2.0, 3.0]
    assert [a.state[0] for a in axes] == [1.0, 2.0, 3.0]


def test_a_subclass_that_changes_the_method_is_not_run_by_the_parents_batch():
    class ClampedAxis(Axis):
        def control(self):
            self.alone += 1
            self.co[:] = np.clip(self.ci - self.so, -1.0, 1.0)

    root, axes = robot(cls=ClampedAxis)
    plan = root.compile()
    assert [b["phase"] for b in plan.partitions["main"].describe_batches()] == ["sense"]
    drive(root, plan, 1)
    assert [a.co[0] for a in axes] == [1.0, 1.0, 1.0]


def test_state_stacked_by_one_batch_is_never_re_pointed_by_another():
    class Tracking(Axis):
        """Its control reads the state the sense batch integrates."""

        def control(self):
            self.alone += 1
            self.co[:] = self.ci - self.state

        @classmethod
        def batch_method(cls, phase, batch):
            state = batch.stack("state")
            if phase == "sense":
                si, so = batch.si, batch.so
                return lambda: (np.add(state, si, out=state), np.copyto(so, state))
            ci, co = batch.ci, batch.co
            return lambda: np.subtract(ci, state, out=co)

    def build():
        root = Group("robot")
        axes = []
        for k in range(3):
            group = root.add(Group(f"arm{k}"))
            source = group.add(Constant("source", {"u": 1.0}))
            relay = group.add(Relay("relay", inputs=("target",)))
            axis = group.add(Tracking("axis"))
            group.sensor_edge(source, axis)
            group.export("ci", relay, ["target"])  # the same layout for every arm
            if k < 2:
                group.control_edge(relay, axis)  # two axes at control level 1, one at 0
            axes.append(axis)
        return root, axes

    batched_root, batched = build()
    alone_root, alone = build()
    batched_plan, alone_plan = batched_root.compile(), alone_root.compile(batch=False)
    phases = [b["phase"] for b in batched_plan.partitions["main"].describe_batches()]
    assert phases == ["sense"]  # the control pair would have re-pointed stacked rows
    for _ in range(3):
        batched_plan.cycle()
        alone_plan.cycle()
    assert [a.co[0] for a in batched] == [a.co[0] for a in alone] == [-3.0, -3.0, -3.0]


def test_members_must_agree_on_every_vector_width_even_empty_ones():
    class Pair(Module):
        def sense(self):
            self.so[:] = float(self.so.size)

        @classmethod
        def batch_method(cls, phase, batch):
            so = batch.so
            return lambda: so.fill(float(so.shape[1]))

    root = Group("robot")
    root.add(Pair("narrow", sensor_inputs=(), sensor_outputs=()))
    wide = root.add(Pair("wide", sensor_inputs=("a",), sensor_outputs=("b", "c", "d")))
    plan = root.compile()
    assert plan.partitions["main"].describe_batches() == []
    plan.cycle()
    assert wide.so.tolist() == [3.0, 3.0, 3.0]


def test_a_batch_naming_its_failing_row_fails_that_module_only():
    class Picky(Axis):
        @classmethod
        def batch_method(cls, phase, batch):
            if phase != "sense":
                return None
            inner = Axis.batch_method(phase, batch)
            si = batch.si

            def sense():
                bad = np.flatnonzero(si[:, 0] > 2.5)
                if bad.size:
                    raise MemberError(int(bad[0]), f"input {si[bad[0], 0]} out of range")
                inner()

            return sense

    root, axes = robot(cls=Picky)  # sources 1, 2, 3: the third is out of range
    plan = root.compile()
    with pytest.raises(ModuleError) as error:
        plan.cycle()
    assert error.value.path == "robot/arm2/axis" and "out of range" in str(error.value)
    assert [e.path for e in plan.errors] == ["robot/arm2/axis"]
    assert [a.so[0] for a in axes] == [1.0, 2.0, 0.0]  # the others ran alone, this cycle
    plan.cycle()
    assert [a.so[0] for a in axes] == [2.0, 4.0, 0.0]


def test_a_failing_cycle_still_adds_the_time_of_the_steps_before_the_failure():
    root, axes = robot(cls=FailingAxis)
    head = root.add(Group("head"))
    head.add(Constant("source", {"u": 1.0}))
    partition = root.compile().partitions["main"]
    totals = np.zeros(len(partition.modules), dtype=np.int64)
    with pytest.raises(ModuleError):
        partition.cycle_timed(totals)
    by_path = dict(zip(partition.step_paths, totals.tolist(), strict=True))
    assert by_path["robot/arm0/source"] > 0 and by_path["robot/head/source"] > 0


def test_the_servo_blocks_batch_per_joint_groups_with_identical_numbers():
    from mcaframe.executor import Executor
    from mcaframe.groups.example import build_axis
    from mcaframe.modules.servo import SetpointGenerator

    def arm():
        root = Group("arm")
        setpoints = root.add(SetpointGenerator("setpoints", high=0.8, period_s=0.5))
        for k in range(6):
            axis = root.add(build_axis(f"joint{k}", inertia=0.05 * (k + 1)))
            axis.child("filter").cutoff_hz = 10.0 + 7.0 * k
            axis.child("pd").kp = 3.0 + k
            root.control_edge(setpoints, axis)
        return root

    batched_root, alone_root = arm(), arm()
    batched_plan, alone_plan = batched_root.compile(), alone_root.compile(batch=False)
    found = {(b["phase"], b["class"], len(b["modules"]))
             for b in batched_plan.partitions["main"].describe_batches()}
    assert found == {("sense", "LowPassFilter", 6), ("sense", "PDController", 6),
                     ("control", "PDController", 6)}
    for plan in (batched_plan, alone_plan):
        Executor(plan, rates=200.0, clock="sim", print_table=False).run(duration=1.2)
    # bit for bit, signed zeros included
    np.testing.assert_array_equal(batched_plan.buffer.view(np.int64),
                                  alone_plan.buffer.view(np.int64))
    heavy = batched_root.find("joint5/plant").so[0]
    assert 0.05 < heavy < 1.0  # it moved toward the 0.8 rad target, not a trivial zero


def test_a_class_can_ask_for_more_members_before_it_batches():
    class Picky(Axis):
        batch_min_members = 4

    three, _ = robot(cls=Picky)
    assert three.compile().partitions["main"].describe_batches() == []
    four, _ = robot(count=4, cls=Picky)
    assert len(four.compile().partitions["main"].describe_batches()) == 2


def test_the_pd_batch_clamps_like_python_even_on_ties():
    from mcaframe.modules.servo import PDController

    def pds(batch):
        root = Group("arm")
        gains = []
        for k in range(5):
            group = root.add(Group(f"joint{k}"))
            pd = group.add(PDController("pd", tau_max=0.0 if k % 2 else 1.0))
            group.export("si", pd)
            group.export("ci", pd)
            gains.append((group, pd))
        return root.compile(batch=batch), gains

    results = []
    for batch in (True, False):
        plan, gains = pds(batch)
        for k, (group, _) in enumerate(gains):
            group.si[:] = (0.5 * k, 0.1)
            group.ci[0] = -1.0 if k % 2 else 2.0
        plan.cycle()
        results.append([pd.co[0] for _, pd in gains])
    batched, alone = results
    assert np.array(batched).view(np.int64).tolist() == np.array(alone).view(np.int64).tolist()
    assert str(alone[1]) == "-0.0"  # tau < 0 clamped to the tie max(tau, -0.0)


def test_a_batched_form_that_fails_to_build_later_lets_the_members_run_alone(caplog):
    class Fussy(Axis):
        @classmethod
        def batch_method(cls, phase, batch):
            if (batch.parameter("gain") == 0.0).any():
                raise ValueError("gain 0 not supported by the batched form")
            return Axis.batch_method(phase, batch)

    root, axes = robot(cls=Fussy)
    plan = root.compile()
    drive(root, plan, 1)
    axes[0].gain = 0.0
    drive(root, plan, 2)
    assert plan.errors == []
    assert [a.so[0] for a in axes] == [1.0, 6.0, 9.0]
    assert [a.alone for a in axes] == [4, 4, 4]  # two cycles of sense and control, alone
    assert "failed to build" in caplog.text
