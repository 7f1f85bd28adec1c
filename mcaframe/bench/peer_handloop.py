"""Baseline: what an experienced Python programmer writes with no framework at all.

Each block is a preallocated numpy array and the same numpy call mcaframe's module makes;
blocks read the previous block's array directly (no copies, no method dispatch, no
parameters, no names). The gap between this and mcaframe is what the framework costs.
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

FRAMEWORK = "hand-loop"
REQUIRES: tuple[str, ...] = ()


class HandChain:
    def __init__(self, n: int):
        self.value = SOURCE_VALUE.copy()
        self.source = np.zeros(WIDTH)
        self.gains = [float(g) for g in chain_gains(n)]
        self.outputs = [np.zeros(WIDTH) for _ in self.gains]
        self.sink = np.zeros(WIDTH)
        self._blocks = list(zip(self.gains, self.outputs, strict=True))

    def run(self, steps: int) -> None:
        multiply, copyto = np.multiply, np.copyto
        source, value, blocks, sink = self.source, self.value, self._blocks, self.sink
        for _ in range(steps):
            copyto(source, value)
            x = source
            for gain, out in blocks:
                multiply(x, gain, out=out)
                x = out
            copyto(sink, x)

    def result(self) -> np.ndarray:
        return self.sink.copy()


class HandRobot:
    def __init__(self, spec: RobotSpec):
        self.arms = []
        for arm in spec.arms:
            state = np.concatenate([arm.q0, np.zeros(WIDTH)])
            self.arms.append((state, np.zeros(2 * WIDTH), np.zeros(2 * WIDTH), np.zeros(WIDTH),
                              np.zeros(WIDTH), arm.a, arm.kc, arm.target))

    def run(self, steps: int) -> None:
        copyto, matmul = np.copyto, np.matmul
        arms = self.arms
        for _ in range(steps):
            for state, measured, filtered, x, u, a, kc, target in arms:
                copyto(measured, state)
                filtered += ALPHA * (measured - filtered)
                matmul(a, filtered[:WIDTH], out=x)
                matmul(kc, target - x, out=u)
                state[WIDTH:] = u
                state[:WIDTH] += DT * u

    def result(self) -> np.ndarray:
        return np.array([arm[0][:WIDTH] for arm in self.arms])


def build_chain(n: int) -> HandChain:
    return HandChain(n)


def build_robot(spec: RobotSpec) -> HandRobot:
    return HandRobot(spec)
