"""Drake (pydrake) with its C++ primitives: the floor a block framework reaches in compiled code.

How a Drake user writes these, and how they are stepped:
- chain: `ConstantVectorSource` -> N `Gain(k, 7)` -> `ZeroOrderHold(DT, 7)` in a Diagram. The
  hold is the discrete sink: its periodic discrete update samples the chain every DT, which
  evaluates every Gain through Drake's cache (time advances each step, so the Gains' cached
  outputs are invalid and really recomputed; the time per step grows linearly with N).
- robot: per arm, a discrete `LinearSystem` driver (state [q, qd], x+ = [q + DT u, u], y = x),
  a discrete `LinearSystem` low-pass filter with feedthrough (state = last output), a
  `MatrixGain` for the kinematics ([A 0] on the filtered [q, qd]) and a stateless
  `AffineSystem` controller (u = Kc target - Kc x); the loop closes through the driver's state.
- stepping: one `Simulator(diagram)`, `Initialize()`, then `AdvanceTo(t + k * DT)` per batch of
  k steps: the simulator's event loop runs in C++ and does one discrete update per DT.
"""

from __future__ import annotations

import sys

import numpy as np

from mcaframe.bench.peer_workloads import (
    ALPHA,
    DT,
    SOURCE_VALUE,
    WIDTH,
    RobotSpec,
    chain_gains,
)

FRAMEWORK = "drake-cpp"
REQUIRES = ("pydrake",)


class DrakeCase:
    """A built Diagram in a Simulator; `run(k)` advances k fixed discrete periods."""

    def __init__(self, diagram, read, recursion_limit: int = 0):
        from pydrake.systems.analysis import Simulator

        self.diagram = diagram
        self.simulator = Simulator(diagram)
        self._steps = 0
        self._read = read
        self._recursion_limit = recursion_limit
        self.initialize()

    def _deep(self, call, *args) -> None:
        previous = sys.getrecursionlimit()
        if self._recursion_limit > previous:
            sys.setrecursionlimit(self._recursion_limit)
        try:
            call(*args)
        finally:
            sys.setrecursionlimit(previous)

    def initialize(self) -> None:
        self._deep(self.simulator.Initialize)

    def run(self, steps: int) -> None:
        self._steps += steps
        # Discrete updates fire at 0, DT, 2 DT, ...; the one at t is done by AdvanceTo(t + eps),
        # so "after k steps" means just past (k - 1) DT: exactly k updates.
        self._deep(self.simulator.AdvanceTo, (self._steps - 0.5) * DT)

    def result(self) -> np.ndarray:
        return self._read(self.simulator.get_context())


def build_chain(n: int) -> DrakeCase:
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, Gain, ZeroOrderHold

    builder = DiagramBuilder()
    previous = builder.AddSystem(ConstantVectorSource(SOURCE_VALUE)).get_output_port()
    for gain in chain_gains(n):
        block = builder.AddSystem(Gain(float(gain), WIDTH))
        builder.Connect(previous, block.get_input_port())
        previous = block.get_output_port()
    hold = builder.AddSystem(ZeroOrderHold(DT, WIDTH))
    builder.Connect(previous, hold.get_input_port())
    diagram = builder.Build()

    def read(context):
        sub = diagram.GetSubsystemContext(hold, context)
        return sub.get_discrete_state_vector().CopyToVector()

    return DrakeCase(diagram, read)


def build_robot(spec: RobotSpec) -> DrakeCase:
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import AffineSystem, LinearSystem, MatrixGain

    eye, zero = np.eye(WIDTH), np.zeros((WIDTH, WIDTH))
    eye2 = np.eye(2 * WIDTH)
    builder = DiagramBuilder()
    drivers = []
    for arm in spec.arms:
        driver = builder.AddSystem(LinearSystem(
            A=np.block([[eye, zero], [zero, zero]]), B=np.vstack([DT * eye, eye]),
            C=eye2, D=np.zeros((2 * WIDTH, WIDTH)), time_period=DT))
        filt = builder.AddSystem(LinearSystem(
            A=(1 - ALPHA) * eye2, B=ALPHA * eye2, C=(1 - ALPHA) * eye2, D=ALPHA * eye2,
            time_period=DT))
        kinematics = builder.AddSystem(MatrixGain(np.hstack([arm.a, zero])))
        controller = builder.AddSystem(AffineSystem(
            A=np.zeros((0, 0)), B=np.zeros((0, WIDTH)), f0=np.zeros(0), C=np.zeros((WIDTH, 0)),
            D=-arm.kc, y0=arm.kc @ arm.target))
        builder.Connect(driver.get_output_port(), filt.get_input_port())
        builder.Connect(filt.get_output_port(), kinematics.get_input_port())
        builder.Connect(kinematics.get_output_port(), controller.get_input_port())
        builder.Connect(controller.get_output_port(), driver.get_input_port())
        drivers.append((driver, np.concatenate([arm.q0, np.zeros(WIDTH)])))
    diagram = builder.Build()

    def read(context):
        return np.array([
            diagram.GetSubsystemContext(d, context).get_discrete_state_vector().CopyToVector()
            [:WIDTH] for d, _ in drivers])

    case = DrakeCase(diagram, read)
    context = case.simulator.get_mutable_context()
    for driver, x0 in drivers:
        driver.GetMyMutableContextFromRoot(context).SetDiscreteState(x0)
    case.initialize()
    return case
