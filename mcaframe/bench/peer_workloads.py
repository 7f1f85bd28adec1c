"""The two workloads of `mcaframe bench peers`, defined once so every framework runs the same.

"chain": a constant 7-vector source, N discrete gains, a sink; one step evaluates every block
once. The gains differ from block to block so a framework that skips or repeats a block gives
a different number.

"robot": five copies of one ARMAR arm group's cycle, driver -> filter -> kinematics ->
controller -> driver, on vectors of 7 joints. Per arm and step k, with the arm's own matrices:

    driver      y_d = [q, qd]                    (output from its state: no feedthrough)
    filter      f   = f + ALPHA * (y_d - f)      (first-order low-pass, state = last output)
    kinematics  x   = A @ f[:7]                  (stand-in for forward kinematics)
    controller  u   = Kc @ (target - x)          (task-space P controller, joint command)
    driver      q  += DT * u ; qd = u            (simulated joint, takes effect next step)

The state lives in the driver and the filter, so the loop is not algebraic in any framework.
`reference_*` compute the expected numbers in plain numpy, independently of every framework,
so a peer that is built wrong fails the check before it is timed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

WIDTH = 7
DT = 0.001
ALPHA = 0.2
ARMS = 5
SOURCE_VALUE = np.arange(1.0, WIDTH + 1.0)


def chain_gains(n: int) -> np.ndarray:
    """N gains near 1, all different in a 5-periodic pattern, so 1000 of them stay finite."""
    return 1.0 + 1e-3 * ((np.arange(n) % 5) - 2.0) + 1e-4


@dataclass
class ArmSpec:
    """One arm's constants: kinematics matrix, controller gain, target and initial joints."""

    a: np.ndarray
    kc: np.ndarray
    target: np.ndarray
    q0: np.ndarray


@dataclass
class RobotSpec:
    arms: list[ArmSpec] = field(default_factory=list)


def robot_spec(arms: int = ARMS) -> RobotSpec:
    """Deterministic, well-conditioned matrices: A near the identity, Kc a stable gain."""
    rng = np.random.default_rng(20261214)
    spec = RobotSpec()
    for _ in range(arms):
        a = np.eye(WIDTH) + 0.1 * rng.uniform(-1.0, 1.0, (WIDTH, WIDTH))
        kc = 5.0 * np.linalg.inv(a)
        target = rng.uniform(-1.0, 1.0, WIDTH)
        q0 = rng.uniform(-0.5, 0.5, WIDTH)
        spec.arms.append(ArmSpec(a=a, kc=kc, target=target, q0=q0))
    return spec


def blocks(workload: str, n: int) -> int:
    """Block evaluations per step: source + N gains + sink, or four modules per arm."""
    return n + 2 if workload == "chain" else 4 * n


def reference_chain(n: int) -> np.ndarray:
    """What the sink holds after any number (>= 1) of steps."""
    value = SOURCE_VALUE.copy()
    for gain in chain_gains(n):
        value = value * gain
    return value


def reference_robot(spec: RobotSpec, steps: int) -> np.ndarray:
    """Joint positions of every arm after `steps` steps, shape (arms, 7)."""
    result = []
    for arm in spec.arms:
        q = arm.q0.copy()
        qd = np.zeros(WIDTH)
        f = np.zeros(2 * WIDTH)
        for _ in range(steps):
            y = np.concatenate([q, qd])
            f = f + ALPHA * (y - f)
            x = arm.a @ f[:WIDTH]
            u = arm.kc @ (arm.target - x)
            q = q + DT * u
            qd = u
        result.append(q)
    return np.array(result)


class Case(Protocol):
    """One framework running one workload: `run(k)` takes k steps, `result()` the numbers.

    `result()` is the sink's 7-vector for the chain and the (arms, 7) joint positions for the
    robot; peers compare it with mcaframe's after the same number of steps.
    """

    def run(self, steps: int) -> None: ...

    def result(self) -> np.ndarray: ...
