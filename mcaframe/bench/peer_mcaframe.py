"""mcaframe's side of `mcaframe bench peers`: the two workloads as modules and groups.

Written the way the framework is meant to be used: one Module class per block, the gain a
Parameter (tunable while running), element names on every vector, edges matched by name, one
Group per arm inside a robot group, `group.compile()` and `partition.cycle()` once per step.

The arm modules also offer batched forms (`Module.batch_method`): "mcaframe" compiles with
`batch=False`, so every block is one Python call as in the peers; "mcaframe-batched" compiles
the same classes as they are, and runs the five arms' same-class modules as one numpy call each.
"""

from __future__ import annotations

import numpy as np

from mcaframe import Group, Module, Parameter
from mcaframe.batch import Batch
from mcaframe.bench.peer_workloads import (
    ALPHA,
    DT,
    SOURCE_VALUE,
    WIDTH,
    RobotSpec,
    chain_gains,
)

FRAMEWORK = "mcaframe"
REQUIRES: tuple[str, ...] = ()

_X = tuple(f"x{k}" for k in range(WIDTH))
_Q = tuple(f"q{k}" for k in range(WIDTH))
_QD = tuple(f"qd{k}" for k in range(WIDTH))
_U = tuple(f"u{k}" for k in range(WIDTH))


class ChainSource(Module):
    """Constant 7-vector written every cycle, as a source reading fixed set-points would."""

    sensor_outputs = _X

    def __init__(self, name: str, value: np.ndarray):
        super().__init__(name)
        self._value = np.array(value, dtype=float)

    def sense(self) -> None:
        np.copyto(self.so, self._value)


class ChainGain(Module):
    """so = gain * si: the discrete gain every peer implements."""

    sensor_inputs = _X
    sensor_outputs = _X
    gain = Parameter(1.0, range=(-10.0, 10.0), doc="factor applied to the whole vector")

    def sense(self) -> None:
        np.multiply(self.si, self.gain, out=self.so)


class ChainSink(Module):
    """End of the chain: its sensor input is the chain's output (read by the benchmark)."""

    sensor_inputs = _X


class ArmDriver(Module):
    """Simulated joint board: reports [q, qd], integrates the commanded velocity."""

    sensor_outputs = _Q + _QD
    controller_inputs = _U

    def __init__(self, name: str, q0: np.ndarray):
        super().__init__(name)
        self.joints = np.concatenate([q0, np.zeros(WIDTH)])

    def sense(self) -> None:
        np.copyto(self.so, self.joints)

    def control(self) -> None:
        self.joints[WIDTH:] = self.ci
        self.joints[:WIDTH] += DT * self.ci

    @classmethod
    def batch_method(cls, phase: str, batch: Batch):
        joints = batch.stack("joints")  # rows stay each driver's own state
        if phase == "sense":
            so = batch.so
            return lambda: np.copyto(so, joints)
        ci, velocity, position = batch.ci, joints[:, WIDTH:], joints[:, :WIDTH]

        def control() -> None:
            np.copyto(velocity, ci)
            np.add(position, DT * ci, out=position)

        return control


class ArmFilter(Module):
    """First-order low-pass on positions and velocities; its output is its state."""

    sensor_inputs = _Q + _QD
    sensor_outputs = _Q + _QD

    def sense(self) -> None:
        self.so += ALPHA * (self.si - self.so)

    @classmethod
    def batch_method(cls, phase: str, batch: Batch):
        si, so = batch.si, batch.so

        def sense() -> None:
            np.add(so, ALPHA * (si - so), out=so)

        return sense


class ArmKinematics(Module):
    """x = A @ q: a linear stand-in for forward kinematics (same cost shape: one matvec)."""

    sensor_inputs = _Q
    sensor_outputs = _X

    def __init__(self, name: str, a: np.ndarray):
        super().__init__(name)
        self.a = a

    def sense(self) -> None:
        np.matmul(self.a, self.si, out=self.so)

    @classmethod
    def batch_method(cls, phase: str, batch: Batch):
        a = batch.constant("a")
        si, so = batch.si[:, :, None], batch.so[:, :, None]
        return lambda: np.matmul(a, si, out=so)


class ArmController(Module):
    """Task-space P controller: joint command u = Kc @ (target - x)."""

    sensor_inputs = _X
    controller_outputs = _U

    def __init__(self, name: str, kc: np.ndarray, target: np.ndarray):
        super().__init__(name)
        self.kc = kc
        self.target = target

    def control(self) -> None:
        np.matmul(self.kc, self.target - self.si, out=self.co)

    @classmethod
    def batch_method(cls, phase: str, batch: Batch):
        kc, target = batch.constant("kc"), batch.constant("target")
        si, co = batch.si, batch.co[:, :, None]
        return lambda: np.matmul(kc, (target - si)[:, :, None], out=co)


def chain_group(n: int) -> tuple[Group, ChainSink]:
    root = Group("chain")
    previous: Module = root.add(ChainSource("source", SOURCE_VALUE))
    for k, gain in enumerate(chain_gains(n)):
        module = root.add(ChainGain(f"gain{k}", gain=float(gain)))
        root.sensor_edge(previous, module)
        previous = module
    sink = root.add(ChainSink("sink"))
    root.sensor_edge(previous, sink)
    return root, sink


def robot_group(spec: RobotSpec) -> tuple[Group, list[ArmDriver]]:
    root = Group("robot")
    drivers = []
    for i, arm in enumerate(spec.arms):
        group = root.add(Group(f"arm{i}"))
        driver = group.add(ArmDriver("driver", arm.q0))
        filt = group.add(ArmFilter("filter"))
        kinematics = group.add(ArmKinematics("kinematics", arm.a))
        controller = group.add(ArmController("controller", arm.kc, arm.target))
        group.sensor_edge(driver, filt)
        group.sensor_edge(filt, kinematics)
        group.sensor_edge(kinematics, controller)
        group.control_edge(controller, driver)
        drivers.append(driver)
    return root, drivers


class _PlanCase:
    def __init__(self, group: Group, read, batch: bool = False):
        self.plan = group.compile(strict=True, batch=batch)
        self.plan.start()
        self._cycle = self.plan.partitions["main"].cycle
        self._read = read

    def run(self, steps: int) -> None:
        cycle = self._cycle
        for _ in range(steps):
            cycle()

    def result(self) -> np.ndarray:
        return self._read()


def build_chain(n: int) -> _PlanCase:
    group, sink = chain_group(n)
    return _PlanCase(group, lambda: sink.si.copy())


def build_robot(spec: RobotSpec) -> _PlanCase:
    group, drivers = robot_group(spec)
    return _PlanCase(group, lambda: np.array([d.joints[:WIDTH] for d in drivers]))
