"""Drake (pydrake) with the blocks written as Python LeafSystems, as a Drake user writes own code.

How they are written and stepped:
- chain: the C++ `ConstantVectorSource` and `ZeroOrderHold(DT, 7)` (library blocks a user keeps)
  around N Python `LeafSystem`s, each with one 7-vector input port and one output port whose
  calc reads the input with `Eval` and writes `k * u` (a feedthrough output, cached by Drake;
  invalidated each step because time advances, so every gain really runs each step).
- robot: per arm four LeafSystems. Driver: discrete state [q, qd] with
  `DeclarePeriodicDiscreteUpdateEvent(DT, 0, ...)` and `DeclareStateOutputPort` (no
  feedthrough, so the loop is not algebraic). Filter: discrete state = last output, an output
  port computing the filtered value from state and input, and a periodic update storing it.
  Kinematics and controller: stateless output ports.
- stepping: `Simulator(diagram)`, `Initialize()`, `AdvanceTo(t + k * DT)` per batch of k steps.
- Drake pulls values: each `Eval` of a Python output evaluates its input first, recursively,
  a few Python frames per block, so a chain of 1000 Python gains exceeds Python's default
  recursion limit (1000); as a user would, the case raises the limit around its runs.
"""

from __future__ import annotations

import numpy as np

from mcaframe.bench.peer_drake_cpp import DrakeCase
from mcaframe.bench.peer_workloads import (
    ALPHA,
    DT,
    SOURCE_VALUE,
    WIDTH,
    RobotSpec,
    chain_gains,
)

FRAMEWORK = "drake-python"
REQUIRES = ("pydrake",)


def _classes():
    """Define the LeafSystems on first use, so importing this file never imports pydrake."""
    from pydrake.systems.framework import LeafSystem

    class PyGain(LeafSystem):
        """y = k * u on a 7-vector."""

        def __init__(self, k: float):
            super().__init__()
            self._k = k
            self._u = self.DeclareVectorInputPort("u", WIDTH)
            self.DeclareVectorOutputPort("y", WIDTH, self._calc)

        def _calc(self, context, output):
            output.SetFromVector(self._k * self._u.Eval(context))

    class PyDriver(LeafSystem):
        """Discrete [q, qd]; the update integrates the command input."""

        def __init__(self, q0: np.ndarray):
            super().__init__()
            self._u = self.DeclareVectorInputPort("u", WIDTH)
            state = self.DeclareDiscreteState(np.concatenate([q0, np.zeros(WIDTH)]))
            self.DeclarePeriodicDiscreteUpdateEvent(DT, 0.0, self._update)
            self.DeclareStateOutputPort("y", state)

        def _update(self, context, discrete_state):
            x = context.get_discrete_state_vector().get_value()
            u = self._u.Eval(context)
            discrete_state.get_mutable_vector().SetFromVector(
                np.concatenate([x[:WIDTH] + DT * u, u]))

    class PyFilter(LeafSystem):
        """f = s + ALPHA (u - s) as output (feedthrough); the update stores it in s."""

        def __init__(self):
            super().__init__()
            self._u = self.DeclareVectorInputPort("u", 2 * WIDTH)
            self.DeclareDiscreteState(2 * WIDTH)
            self.DeclarePeriodicDiscreteUpdateEvent(DT, 0.0, self._update)
            self._y = self.DeclareVectorOutputPort("y", 2 * WIDTH, self._calc)

        def _filtered(self, context) -> np.ndarray:
            s = context.get_discrete_state_vector().get_value()
            return s + ALPHA * (self._u.Eval(context) - s)

        def _calc(self, context, output):
            output.SetFromVector(self._filtered(context))

        def _update(self, context, discrete_state):
            discrete_state.get_mutable_vector().SetFromVector(self._y.Eval(context))

    class PyKinematics(LeafSystem):
        def __init__(self, a: np.ndarray):
            super().__init__()
            self._a = a
            self._u = self.DeclareVectorInputPort("q", 2 * WIDTH)
            self.DeclareVectorOutputPort("x", WIDTH, self._calc)

        def _calc(self, context, output):
            output.SetFromVector(self._a @ self._u.Eval(context)[:WIDTH])

    class PyController(LeafSystem):
        def __init__(self, kc: np.ndarray, target: np.ndarray):
            super().__init__()
            self._kc, self._target = kc, target
            self._x = self.DeclareVectorInputPort("x", WIDTH)
            self.DeclareVectorOutputPort("u", WIDTH, self._calc)

        def _calc(self, context, output):
            output.SetFromVector(self._kc @ (self._target - self._x.Eval(context)))

    return PyGain, PyDriver, PyFilter, PyKinematics, PyController


def build_chain(n: int) -> DrakeCase:
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, ZeroOrderHold

    py_gain = _classes()[0]
    builder = DiagramBuilder()
    previous = builder.AddSystem(ConstantVectorSource(SOURCE_VALUE)).get_output_port()
    for gain in chain_gains(n):
        block = builder.AddSystem(py_gain(float(gain)))
        builder.Connect(previous, block.get_input_port())
        previous = block.get_output_port()
    hold = builder.AddSystem(ZeroOrderHold(DT, WIDTH))
    builder.Connect(previous, hold.get_input_port())
    diagram = builder.Build()

    def read(context):
        return diagram.GetSubsystemContext(hold, context).get_discrete_state_vector() \
            .CopyToVector()

    return DrakeCase(diagram, read, recursion_limit=20 * n + 1000)


def build_robot(spec: RobotSpec) -> DrakeCase:
    from pydrake.systems.framework import DiagramBuilder

    _, py_driver, py_filter, py_kinematics, py_controller = _classes()
    builder = DiagramBuilder()
    drivers = []
    for arm in spec.arms:
        driver = builder.AddSystem(py_driver(arm.q0))
        filt = builder.AddSystem(py_filter())
        kinematics = builder.AddSystem(py_kinematics(arm.a))
        controller = builder.AddSystem(py_controller(arm.kc, arm.target))
        builder.Connect(driver.get_output_port(), filt.get_input_port())
        builder.Connect(filt.get_output_port(), kinematics.get_input_port())
        builder.Connect(kinematics.get_output_port(), controller.get_input_port())
        builder.Connect(controller.get_output_port(), driver.get_input_port())
        drivers.append(driver)
    diagram = builder.Build()

    def read(context):
        return np.array([
            diagram.GetSubsystemContext(d, context).get_discrete_state_vector().CopyToVector()
            [:WIDTH] for d in drivers])

    return DrakeCase(diagram, read)
