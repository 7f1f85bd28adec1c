"""Prototype, measured as "mcaframe-zerocopy": inputs read through views of their source.

Profiling the chain shows about a fifth to a quarter of mcaframe's cycle going into the edge
copies (one 7-element copy per edge, ~0.5 µs each on these machines), work the hand-written
loop does not do because it passes the previous block's array directly. When an input vector
is driven, element by element and in order, by one contiguous run of one module's output in
the same pass, the module can read that run itself: its `si` becomes a read-only view of the
source's `so` (a module writing its own input then fails loudly instead of corrupting the
source). The plan buffer keeps its layout and its input slots stay correct for observers
(recorder, logs, structure offsets): one gather at the end of the cycle refreshes every
aliased slot at once, instead of one copy per edge during the passes.

Delay edges and cross edges that act next cycle cannot be aliased (they need last cycle's
value) and stay copies, as does anything partially or non-contiguously driven. The kernel is
not changed: this builds its own step list from the compiled plan's public data.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from mcaframe.bench.peer_mcaframe import chain_group, robot_group
from mcaframe.bench.peer_workloads import WIDTH, RobotSpec
from mcaframe.module import overrides

FRAMEWORK = "mcaframe-zerocopy"
REQUIRES: tuple[str, ...] = ()


class ZeroCopyPlan:
    """Runs a compiled plan in its pass order with aliasable edge copies removed."""

    def __init__(self, plan):
        if any(link.phase in ("end", "handover") for link in plan.links):
            raise ValueError("prototype handles sense and control links only")
        buffer = plan.buffer
        by_path = {leaf.path: leaf for leaf in plan.leaves}
        incoming = defaultdict(list)  # (leaf id, vector) -> [(src, dst)]
        owner = {}
        for leaf in plan.leaves:
            for vector in ("si", "ci"):
                start = plan.offsets[id(leaf)][vector]
                for k in range(len(leaf.element_names(vector))):
                    owner[start + k] = (leaf, vector)
        for link in plan.links:
            if link.dst in owner:
                leaf, vector = owner[link.dst]
                incoming[(id(leaf), vector)].append((link.src, link.dst))
        alias_src: list[int] = []
        alias_dst: list[int] = []
        copies: dict[tuple[int, str], list] = {}
        self.aliased = 0
        for leaf in plan.leaves:
            for vector, phase in (("si", "sense"), ("ci", "control")):
                pairs = sorted(incoming.get((id(leaf), vector), []), key=lambda p: p[1])
                if not pairs:
                    continue
                start = plan.offsets[id(leaf)][vector]
                width = len(leaf.element_names(vector))
                src0 = pairs[0][0]
                if pairs == [(src0 + k, start + k) for k in range(width)]:
                    view = buffer[src0:src0 + width].view()
                    view.flags.writeable = False
                    setattr(leaf, vector, view)
                    alias_src += [s for s, _ in pairs]
                    alias_dst += [d for _, d in pairs]
                    self.aliased += 1
                else:
                    src = np.array([s for s, _ in pairs], dtype=np.intp)
                    dst = np.array([d for _, d in pairs], dtype=np.intp)
                    copies[(id(leaf), phase)] = [_scatter(buffer, dst, src)]
        order = plan.structure()["order"]
        steps = []
        for phase in ("sense", "control"):
            for path in order[phase]:
                leaf = by_path[path]
                steps += copies.get((id(leaf), phase), [])
                if overrides(leaf, phase):
                    steps.append(getattr(leaf, phase))
        if alias_dst:
            steps.append(_scatter(buffer, np.array(alias_dst, dtype=np.intp),
                                  np.array(alias_src, dtype=np.intp)))
        self._steps = tuple(steps)

    def cycle(self) -> None:
        for step in self._steps:
            step()


def _scatter(buffer: np.ndarray, dst: np.ndarray, src: np.ndarray):
    def copy() -> None:
        buffer[dst] = buffer[src]

    return copy


class _ZeroCopyCase:
    def __init__(self, group, read):
        plan = group.compile(strict=True)
        plan.start()
        self.plan = plan
        self.zerocopy = ZeroCopyPlan(plan)
        self._read = read

    def run(self, steps: int) -> None:
        cycle = self.zerocopy.cycle
        for _ in range(steps):
            cycle()

    def result(self) -> np.ndarray:
        return self._read()


def build_chain(n: int) -> _ZeroCopyCase:
    group, sink = chain_group(n)
    return _ZeroCopyCase(group, lambda: np.array(sink.si))


def build_robot(spec: RobotSpec) -> _ZeroCopyCase:
    group, drivers = robot_group(spec)
    return _ZeroCopyCase(group, lambda: np.array([d.joints[:WIDTH] for d in drivers]))
