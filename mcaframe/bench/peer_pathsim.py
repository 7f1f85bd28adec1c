"""PathSim: the two workloads as PathSim blocks, stepped with `Simulation.timestep`.

How a PathSim user writes them: signals are per-port scalars, so a 7-vector is 7 ports and a
connection is `Connection(a[list(range(7))], b[list(range(7))])`.
- chain: a 7-output constant source (a `Block` subclass: PathSim's `Constant` is scalar-only),
  N library `Amplifier(gain)` blocks (they act on all their ports) and a `Scope` as the sink.
- robot: per arm four `Block` subclasses. Stateful ones follow PathSim's conventions: `__len__`
  returns 0 for the driver (no algebraic passthrough, so the loop is not algebraic), `update(t)`
  computes outputs from inputs and state (idempotent, PathSim may call it more than once), and
  `sample(t, dt)`, which PathSim calls once after each accepted timestep, commits the state.
- stepping: `Simulation(blocks, connections, dt=DT, log=False)` with no dynamic blocks (no ODE
  solver stages), advanced by `timestep(DT, adaptive=False)` once per step: one DAG evaluation
  of every block plus the sampling pass. (`run(duration)` adds an initial evaluation and
  sampling pass per call, which would commit the state one extra time.)
"""

from __future__ import annotations

import numpy as np

from mcaframe.bench.peer_workloads import (
    ALPHA,
    DT,
    SOURCE_VALUE,
    WIDTH,
    RobotSpec,
    chain_gains,
)

FRAMEWORK = "pathsim"
REQUIRES = ("pathsim",)


def _ports(block, count: int, start: int = 0):
    return block[list(range(start, start + count))]


def _classes():
    """Define the Block subclasses on first use, so importing this file never imports PathSim."""
    from pathsim.blocks._block import Block
    from pathsim.utils.register import Register

    class VectorConstant(Block):
        """A constant vector on output ports 0..n-1."""

        def __init__(self, value: np.ndarray):
            super().__init__()
            self.value = np.array(value, dtype=float)
            self.outputs = Register(len(self.value))

        def __len__(self):
            return 0

        def update(self, t):
            self.outputs.update_from_array(self.value)

    class Driver(Block):
        def __init__(self, q0: np.ndarray):
            super().__init__()
            self.inputs = Register(WIDTH)
            self.outputs = Register(2 * WIDTH)
            self.x = np.concatenate([q0, np.zeros(WIDTH)])

        def __len__(self):
            return 0

        def update(self, t):
            self.outputs.update_from_array(self.x)

        def sample(self, t, dt):
            u = self.inputs.to_array()
            self.x[:WIDTH] += DT * u
            self.x[WIDTH:] = u

    class Filter(Block):
        def __init__(self):
            super().__init__()
            self.inputs = Register(2 * WIDTH)
            self.outputs = Register(2 * WIDTH)
            self.s = np.zeros(2 * WIDTH)

        def update(self, t):
            self.outputs.update_from_array(self.s + ALPHA * (self.inputs.to_array() - self.s))

        def sample(self, t, dt):
            self.s = self.outputs.to_array()

    class Kinematics(Block):
        def __init__(self, a: np.ndarray):
            super().__init__()
            self.inputs = Register(WIDTH)
            self.outputs = Register(WIDTH)
            self.a = a

        def update(self, t):
            self.outputs.update_from_array(self.a @ self.inputs.to_array())

    class Controller(Block):
        def __init__(self, kc: np.ndarray, target: np.ndarray):
            super().__init__()
            self.inputs = Register(WIDTH)
            self.outputs = Register(WIDTH)
            self.kc, self.target = kc, target

        def update(self, t):
            self.outputs.update_from_array(self.kc @ (self.target - self.inputs.to_array()))

    return VectorConstant, Driver, Filter, Kinematics, Controller


class PathSimCase:
    def __init__(self, blocks, connections, read):
        from pathsim import Simulation

        self.simulation = Simulation(blocks, connections, dt=DT, log=False)
        self._read = read

    def run(self, steps: int) -> None:
        timestep = self.simulation.timestep
        for _ in range(steps):
            timestep(DT, adaptive=False)

    def result(self) -> np.ndarray:
        return self._read()


def build_chain(n: int) -> PathSimCase:
    from pathsim import Connection
    from pathsim.blocks import Amplifier, Scope

    source = _classes()[0](SOURCE_VALUE)
    blocks, connections = [source], []
    previous = source
    for gain in chain_gains(n):
        block = Amplifier(float(gain))
        connections.append(Connection(_ports(previous, WIDTH), _ports(block, WIDTH)))
        blocks.append(block)
        previous = block
    scope = Scope()
    connections.append(Connection(_ports(previous, WIDTH), _ports(scope, WIDTH)))
    blocks.append(scope)
    return PathSimCase(blocks, connections, lambda: np.array(scope.recording_data[-1]))


def build_robot(spec: RobotSpec) -> PathSimCase:
    from pathsim import Connection

    _, driver_class, filter_class, kinematics_class, controller_class = _classes()
    blocks, connections, drivers = [], [], []
    for arm in spec.arms:
        driver = driver_class(arm.q0)
        filt = filter_class()
        kinematics = kinematics_class(arm.a)
        controller = controller_class(arm.kc, arm.target)
        connections += [
            Connection(_ports(driver, 2 * WIDTH), _ports(filt, 2 * WIDTH)),
            Connection(_ports(filt, WIDTH), _ports(kinematics, WIDTH)),
            Connection(_ports(kinematics, WIDTH), _ports(controller, WIDTH)),
            Connection(_ports(controller, WIDTH), _ports(driver, WIDTH)),
        ]
        blocks += [driver, filt, kinematics, controller]
        drivers.append(driver)
    return PathSimCase(blocks, connections,
                       lambda: np.array([d.x[:WIDTH] for d in drivers]))
