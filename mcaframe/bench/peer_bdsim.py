"""bdsim: the two workloads as a clocked (discrete-time) bdsim block diagram.

How a bdsim user writes and steps them:
- `BDSim(banner=False, sysargs=False, graphics=False, progress=False, animation=False,
  quiet=True)`, `bd = sim.blockdiagram()`, `clock = bd.clock(DT, "s")`, blocks created with
  `bd.NAME(...)` or as `Block` subclasses with `bd=bd`, wired with `bd.connect`, then
  `bd.compile()`. bdsim evaluates the whole diagram at every clock tick and then calls `next()`
  on the clocked blocks, so one tick is one step.
- chain: `CONSTANT(value)` -> N `GAIN(k)` (bdsim multiplies the 7-vector signal) -> `ZOH(clock)`,
  the sampled sink whose state is the chain's output.
- robot: per arm a `SampledBlock` driver (state [q, qd], output = state, `next` integrates the
  command), a `SampledBlock` filter with `feedthrough=True` (output from state and input,
  `next` stores it), and `FunctionBlock`s for kinematics and controller.
- stepping: `sim.run(bd, T=k * DT)` per batch of k steps. bdsim always runs from t = 0 and the
  initial state, so the check compares one fresh run of k steps with mcaframe's k steps, and
  each run has a fixed set-up cost (options, clocks, result structures: ~3 ms here, several
  steps' worth at N = 10). The case says `restarts = True`, and the benchmark then reports the
  slope between runs of k and 2k steps: the cost of a step, not of starting a simulation.
"""

from __future__ import annotations

import contextlib
import io

import numpy as np

from mcaframe.bench.peer_workloads import (
    ALPHA,
    DT,
    SOURCE_VALUE,
    WIDTH,
    RobotSpec,
    chain_gains,
)

FRAMEWORK = "bdsim"
REQUIRES = ("bdsim",)


def _quiet():
    """bdsim prints package-loading and wiring notes to stdout; keep JSON output clean."""
    return contextlib.redirect_stdout(io.StringIO())


def _simulator():
    with _quiet():
        import bdsim

        return bdsim.BDSim(banner=False, sysargs=False, graphics=False, progress=False,
                           animation=False, quiet=True)


def _classes():
    """Define the block classes on first use, so importing this file never imports bdsim."""
    from bdsim.block import FunctionBlock, SampledBlock

    class Driver(SampledBlock):
        nin, nout = 1, 1

        def __init__(self, clock, q0: np.ndarray, **blockargs):
            super().__init__(clock, x0=np.concatenate([q0, np.zeros(WIDTH)]), **blockargs)

        def output(self, t, inports, x):
            return [x]

        def next(self, t, inports, x):
            u = inports[0]
            return np.concatenate([x[:WIDTH] + DT * u, u])

    class Filter(SampledBlock):
        nin, nout = 1, 1

        def __init__(self, clock, **blockargs):
            super().__init__(clock, x0=np.zeros(2 * WIDTH), feedthrough=True, **blockargs)

        def output(self, t, inports, x):
            return [x + ALPHA * (inports[0] - x)]

        def next(self, t, inports, x):
            return x + ALPHA * (inports[0] - x)

    class Kinematics(FunctionBlock):
        nin, nout = 1, 1

        def __init__(self, a: np.ndarray, **blockargs):
            super().__init__(**blockargs)
            self.a = a

        def output(self, t, inports, x):
            return [self.a @ inports[0][:WIDTH]]

    class Controller(FunctionBlock):
        nin, nout = 1, 1

        def __init__(self, kc: np.ndarray, target: np.ndarray, **blockargs):
            super().__init__(**blockargs)
            self.kc, self.target = kc, target

        def output(self, t, inports, x):
            return [self.kc @ (self.target - inports[0])]

    return Driver, Filter, Kinematics, Controller


class BdsimCase:
    restarts = True

    def __init__(self, sim, bd, read):
        self.sim, self.bd, self._read = sim, bd, read
        with _quiet():
            bd.compile(verbose=False)
        self._out = None

    def run(self, steps: int) -> None:
        self._out = self.sim.run(self.bd, T=steps * DT)

    def result(self) -> np.ndarray:
        return self._read(self._out)


def build_chain(n: int) -> BdsimCase:
    sim = _simulator()
    bd = sim.blockdiagram()
    clock = bd.clock(DT, "s")
    previous = bd.CONSTANT(SOURCE_VALUE.copy())
    for gain in chain_gains(n):
        block = bd.GAIN(float(gain))
        bd.connect(previous, block)
        previous = block
    hold = bd.ZOH(clock, x0=np.zeros(WIDTH))
    bd.connect(previous, hold)
    return BdsimCase(sim, bd, lambda out: _final_state(out, clock, hold))


def _final_state(out, clock, block) -> np.ndarray:
    """The block's discrete state after the last tick, from the clock's log in the results."""
    log = out[str(clock.name).replace(".", "")]
    names = list(log.Xnames)
    first = names.index(f"{block.name}:X_0")
    return np.array(log.X[-1][first:first + WIDTH])


def build_robot(spec: RobotSpec) -> BdsimCase:
    driver_class, filter_class, kinematics_class, controller_class = _classes()
    sim = _simulator()
    bd = sim.blockdiagram()
    clock = bd.clock(DT, "s")
    drivers = []
    for arm in spec.arms:
        driver = driver_class(clock, arm.q0, bd=bd)
        filt = filter_class(clock, bd=bd)
        kinematics = kinematics_class(arm.a, bd=bd)
        controller = controller_class(arm.kc, arm.target, bd=bd)
        bd.connect(driver, filt)
        bd.connect(filt, kinematics)
        bd.connect(kinematics, controller)
        bd.connect(controller, driver)
        drivers.append(driver)
    return BdsimCase(sim, bd,
                     lambda out: np.array([_final_state(out, clock, d) for d in drivers]))
