"""Vectors cannot be rebound by accident: `self.so = ...` raises where it is written, naming the
module and asking for an in-place write; in-place writes (also `+=`) and the kernel's own
binding to the plan buffer keep working."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mcaframe import Group, Module
from mcaframe.errors import ModuleError, VectorRebindError
from mcaframe.executor import Executor


class Source(Module):
    sensor_outputs = ("a", "b", "c")

    def __init__(self, name, mode="in_place"):
        super().__init__(name)
        self.mode = mode

    def sense(self):
        if self.mode == "rebind":
            self.so = np.zeros(3) + self.time.cycle  # the accident
        elif self.mode == "augmented":
            self.so += 1.0  # numpy adds in place: the same array comes back
        else:
            self.so[:] = self.time.cycle


class Sink(Module):
    sensor_inputs = ("a", "b", "c")
    sensor_outputs = ("seen",)

    def sense(self):
        self.so[0] = self.si.sum()


def robot(mode):
    root = Group("robot")
    arm = root.add(Group("arm"))
    source = arm.add(Source("source", mode))
    sink = arm.add(Sink("sink"))
    arm.sensor_edge(source, sink)
    return root, source, sink


@pytest.mark.parametrize("check_passes", [False, True])
def test_rebinding_an_output_inside_sense_fails_the_run_at_that_line(check_passes):
    root, source, sink = robot("rebind")
    plan = root.compile(check_passes=check_passes)
    result = Executor(plan, 100.0, log=lambda line: None).run(cycles=10)
    assert result.exit_code == 1
    [error] = result.errors
    assert isinstance(error, ModuleError) and isinstance(error.cause, VectorRebindError)
    assert (error.path, error.phase, error.cycle) == ("robot/arm/source", "sense", 0)
    line = next(n for n, text in enumerate(Path(__file__).read_text().splitlines(), 1)
                if "# the accident" in text)
    assert (error.location.file, error.location.line) == (__file__, line)
    message = str(error)
    assert "'robot/arm/source.so' cannot be assigned" in message
    assert "write in place, e.g. self.so[:] = values" in message
    # the vector is still the plan's: nothing was detached
    assert np.shares_memory(source.so, plan.buffer)


@pytest.mark.parametrize("vector", ["si", "so", "ci", "co"])
def test_every_vector_refuses_assignment_and_deletion(vector):
    module = Module("m", sensor_inputs=("x",), sensor_outputs=("x",),
                    controller_inputs=("x",), controller_outputs=("x",))
    group = Group("g")
    group.add(module)
    before = getattr(module, vector)
    with pytest.raises(VectorRebindError, match=rf"'g/m\.{vector}' cannot be assigned"):
        setattr(module, vector, np.ones(1))
    group.compile()
    bound = getattr(module, vector)
    assert bound is not before  # the kernel bound it to the plan buffer
    with pytest.raises(VectorRebindError, match=rf"self\.{vector}\[:\] = values"):
        setattr(module, vector, np.ones(1))
    with pytest.raises(VectorRebindError, match="cannot be deleted"):
        delattr(module, vector)
    assert getattr(module, vector) is bound


def test_a_groups_vectors_refuse_assignment_too():
    root, source, sink = robot("in_place")
    arm = root.child("arm")
    arm.export("so", sink)
    root.export("so", arm)
    root.compile()
    with pytest.raises(VectorRebindError, match="'robot.so' cannot be assigned"):
        root.so = np.zeros(1)


def test_in_place_and_augmented_writes_reach_the_consumer():
    for mode, expected in (("in_place", 3 * 9.0), ("augmented", 3 * 10.0)):
        root, source, sink = robot(mode)
        plan = root.compile()
        result = Executor(plan, 100.0, log=lambda line: None).run(cycles=10)
        assert result.exit_code == 0, result.errors
        assert sink.so[0] == expected and np.shares_memory(source.so, plan.buffer)


def test_other_attributes_are_assigned_as_usual():
    module = Source("s")
    module.mode = "augmented"
    module.anything = [1, 2]
    del module.anything
    assert module.mode == "augmented" and not hasattr(module, "anything")


def test_assigning_before_the_base_constructor_names_the_class():
    class Early(Module):
        def __init__(self, name):
            self.so = np.zeros(2)
            super().__init__(name)

    with pytest.raises(VectorRebindError, match="<Early under construction>.so"):
        Early("e")
