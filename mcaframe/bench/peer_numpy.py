"""Lower bound: every block's output of a step computed by a handful of whole-array numpy calls.

Chain: all N gain outputs at once, outputs[k] = value * prod(gains[:k+1]), as a cumulative
product and one broadcast multiply (two calls per step, whatever N). Robot: the five arms as
(5, 7) arrays and (5, 7, 7) stacked matrices, one call per operation for all arms. No Python
runs per block: this is the floor Python reaches only by restating the graph as array algebra.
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

FRAMEWORK = "numpy"
REQUIRES: tuple[str, ...] = ()


class NumpyChain:
    def __init__(self, n: int):
        self.value = SOURCE_VALUE.copy()
        self.gains = chain_gains(n)
        self._cumulative = np.empty(n)
        self.outputs = np.zeros((n, WIDTH))

    def run(self, steps: int) -> None:
        cumprod, multiply = np.cumprod, np.multiply
        gains, cumulative, outputs = self.gains, self._cumulative[:, None], self.outputs
        value = self.value
        for _ in range(steps):
            cumprod(gains, out=self._cumulative)
            multiply(cumulative, value, out=outputs)

    def result(self) -> np.ndarray:
        return self.outputs[-1].copy()


class NumpyRobot:
    def __init__(self, spec: RobotSpec):
        self.a = np.stack([arm.a for arm in spec.arms])
        self.kc = np.stack([arm.kc for arm in spec.arms])
        self.target = np.stack([arm.target for arm in spec.arms])[:, :, None]
        arms = len(spec.arms)
        self.state = np.zeros((arms, 2 * WIDTH))
        self.state[:, :WIDTH] = [arm.q0 for arm in spec.arms]
        self.filtered = np.zeros((arms, 2 * WIDTH))
        self.x = np.zeros((arms, WIDTH, 1))
        self.u = np.zeros((arms, WIDTH, 1))

    def run(self, steps: int) -> None:
        matmul = np.matmul
        state, filtered, x, u = self.state, self.filtered, self.x, self.u
        positions = filtered[:, :WIDTH, None]
        a, kc, target = self.a, self.kc, self.target
        for _ in range(steps):
            filtered += ALPHA * (state - filtered)
            matmul(a, positions, out=x)
            matmul(kc, target - x, out=u)
            state[:, WIDTH:] = u[:, :, 0]
            state[:, :WIDTH] += DT * u[:, :, 0]

    def result(self) -> np.ndarray:
        return self.state[:, :WIDTH].copy()


def build_chain(n: int) -> NumpyChain:
    return NumpyChain(n)


def build_robot(spec: RobotSpec) -> NumpyRobot:
    return NumpyRobot(spec)
