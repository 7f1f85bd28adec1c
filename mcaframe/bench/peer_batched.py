"""Prototype, measured as "mcaframe-batched": many instances of one module class, one numpy call.

A robot repeats subsystems (five arm groups here; legs, fingers, wheels elsewhere). Compiling
such a group lays every copy out identically, so the k-th filter's vectors sit at
`first + k * stride` in the plan buffer. Then all filters' sensor inputs are one strided 2-D
view (instances x elements) of the buffer, no copy, and one numpy call can run all of them:

- modules are grouped by (pass, level in that pass, class); a group is batched when its class
  has a batched implementation and its members' vectors are equally spaced in the buffer;
- the edge copies into a batch are batched the same way when every member's links have the
  same relative offsets (one strided copy per batch instead of one copy per member);
- groups run in level order, which is a valid topological order of the pass (levels are
  longest paths), so batching never changes a result; per-instance state that a batch
  updates is restacked into one array whose rows stay the instances' own state.

Everything else (single instances, classes without a batched form, irregular layouts) runs
exactly as the plan does. The kernel is not changed: this builds its own step list from the
compiled plan's public data (buffer, offsets, links, structure levels) and is checked against
the plan's numbers before it is timed.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np
from numpy.lib.stride_tricks import as_strided

from mcaframe.bench.peer_mcaframe import (
    ArmController,
    ArmDriver,
    ArmFilter,
    ArmKinematics,
    robot_group,
)
from mcaframe.bench.peer_workloads import ALPHA, DT, WIDTH, RobotSpec
from mcaframe.module import overrides
from mcaframe.ports import VECTORS

FRAMEWORK = "mcaframe-batched"
REQUIRES: tuple[str, ...] = ()


def _driver_sense(modules, v):
    stack = _restack(modules, "joints")
    so = v["so"]
    return lambda: np.copyto(so, stack)


def _driver_control(modules, v):
    stack = _restack(modules, "joints")
    ci = v["ci"]
    velocity, position = stack[:, WIDTH:], stack[:, :WIDTH]

    def run() -> None:
        np.copyto(velocity, ci)
        np.add(position, DT * ci, out=position)

    return run


def _filter_sense(modules, v):
    si, so = v["si"], v["so"]
    add = np.add

    def run() -> None:
        add(so, ALPHA * (si - so), out=so)

    return run


def _kinematics_sense(modules, v):
    a = np.stack([m.a for m in modules])
    si, so = v["si"][:, :, None], v["so"][:, :, None]
    return lambda: np.matmul(a, si, out=so)


def _controller_control(modules, v):
    kc = np.stack([m.kc for m in modules])
    target = np.stack([m.target for m in modules])
    si, co = v["si"], v["co"][:, :, None]
    return lambda: np.matmul(kc, (target - si)[:, :, None], out=co)


BATCHED = {
    (ArmDriver, "sense"): _driver_sense,
    (ArmDriver, "control"): _driver_control,
    (ArmFilter, "sense"): _filter_sense,
    (ArmKinematics, "sense"): _kinematics_sense,
    (ArmController, "control"): _controller_control,
}
"""(class, pass) -> factory(modules, 2-D vector views) returning the batch's step."""


def _restack(modules, attribute: str) -> np.ndarray:
    """One (instances, n) array whose rows become each instance's own state array."""
    first = getattr(modules[0], attribute)
    if first.base is not None and all(getattr(m, attribute).base is first.base for m in modules):
        return first.base
    stack = np.stack([getattr(m, attribute) for m in modules])
    for k, module in enumerate(modules):
        setattr(module, attribute, stack[k])
    return stack


def _equal_stride(starts: list[int]) -> int | None:
    if len(starts) < 2:
        return None
    stride = starts[1] - starts[0]
    if stride <= 0 or any(b - a != stride for a, b in zip(starts, starts[1:], strict=False)):
        return None
    return stride


def _rows(buffer: np.ndarray, start: int, count: int, width: int, stride: int) -> np.ndarray:
    item = buffer.itemsize
    return as_strided(buffer[start:], shape=(count, width), strides=(stride * item, item),
                      writeable=True)


class BatchedPlan:
    """A step list for one compiled plan, batching equally spaced same-class modules."""

    def __init__(self, plan, implementations=BATCHED):
        self.plan = plan
        buffer = plan.buffer
        levels = {m["path"]: m["levels"] for m in plan.structure()["modules"]
                  if m["levels"] is not None}
        owner = {}
        for leaf in plan.leaves:
            for vector in ("si", "ci"):
                start = plan.offsets[id(leaf)][vector]
                for k in range(len(leaf.element_names(vector))):
                    owner[start + k] = leaf
        links = defaultdict(list)  # (leaf id, phase) -> [(src, dst)]
        for link in plan.links:
            if link.phase in ("sense", "control") and link.dst in owner:
                links[(id(owner[link.dst]), link.phase)].append((link.src, link.dst))
        if any(link.phase in ("end", "handover") for link in plan.links):
            raise ValueError("prototype handles sense and control links only")
        self.batched: list[str] = []
        steps = []
        for phase in ("sense", "control"):
            groups = defaultdict(list)
            for leaf in plan.leaves:
                groups[(levels[leaf.path][phase], type(leaf).__name__, type(leaf))].append(leaf)
            for (_, _, cls), members in sorted(groups.items(), key=lambda g: g[0][:2]):
                steps += self._group_steps(buffer, phase, cls, members, links, implementations)
        self._steps = tuple(steps)

    def _group_steps(self, buffer, phase, cls, members, links, implementations) -> list:
        plan = self.plan
        factory = implementations.get((cls, phase))
        runs = overrides(members[0], phase)
        stride = None
        if len(members) > 1 and (factory is not None or not runs):
            per_vector = {v: [plan.offsets[id(m)][v] for m in members] for v in VECTORS}
            strides = {_equal_stride(starts) for starts in per_vector.values()}
            if len(strides) == 1 and None not in strides:
                stride = strides.pop()
        copies = self._batched_copies(buffer, members, links, phase, stride) if stride else None
        if stride is None or copies is None:
            steps = []
            for member in members:  # exactly what the plan does for these modules
                steps += self._member_copies(buffer, member, links, phase)
                if runs:
                    steps.append(getattr(member, phase))
            return steps
        if runs:
            views = {v: _rows(buffer, plan.offsets[id(members[0])][v], len(members),
                              len(members[0].element_names(v)), stride) for v in VECTORS}
            copies.append(factory(members, views))
            self.batched.append(f"{phase}: {len(members)} x {cls.__name__}")
        return copies

    @staticmethod
    def _member_copies(buffer, member, links, phase) -> list:
        pairs = links.get((id(member), phase), [])
        if not pairs:
            return []
        src = np.array([s for s, _ in pairs], dtype=np.intp)
        dst = np.array([d for _, d in pairs], dtype=np.intp)

        def scatter() -> None:
            buffer[dst] = buffer[src]

        return [scatter]

    @staticmethod
    def _batched_copies(buffer, members, links, phase, stride) -> list | None:
        """One strided copy for the whole batch when its links line up, else None."""
        pairs = [sorted(links.get((id(m), phase), []), key=lambda p: p[1]) for m in members]
        first = pairs[0]
        for k, member_pairs in enumerate(pairs):
            if [(s - k * stride, d - k * stride) for s, d in member_pairs] != first:
                return None
        if not first:
            return []
        count = len(first)
        src0, dst0 = first[0]
        if first != [(src0 + j, dst0 + j) for j in range(count)]:
            return None  # prototype: contiguous runs only
        src = _rows(buffer, src0, len(members), count, stride)
        dst = _rows(buffer, dst0, len(members), count, stride)
        return [lambda: np.copyto(dst, src)]

    def cycle(self) -> None:
        for step in self._steps:
            step()


class _BatchedRobot:
    def __init__(self, spec: RobotSpec):
        group, self.drivers = robot_group(spec)
        plan = group.compile(strict=True)
        plan.start()
        self.batched = BatchedPlan(plan)

    def run(self, steps: int) -> None:
        cycle = self.batched.cycle
        for _ in range(steps):
            cycle()

    def result(self) -> np.ndarray:
        return np.array([d.joints[:WIDTH] for d in self.drivers])


def build_robot(spec: RobotSpec) -> _BatchedRobot:
    return _BatchedRobot(spec)
