"""Partition: the part of a plan that one thread container runs, as a flat tuple of calls."""

from __future__ import annotations

import logging
from collections import defaultdict
from time import perf_counter_ns
from typing import TYPE_CHECKING

import numpy as np

from mcaframe.batch import BatchGroup, BatchStep, MemberError, batch_groups
from mcaframe.copies import Link, copy_ops, merge_ranges
from mcaframe.errors import ModuleError, StructureError
from mcaframe.failure_site import user_location
from mcaframe.lifecycle import Lifecycle, stop_after_failure
from mcaframe.module import CycleTime, Module, overrides
from mcaframe.pass_check import checked_method, output_pass
from mcaframe.ports import VECTORS

if TYPE_CHECKING:
    from mcaframe.plan import Plan

log = logging.getLogger("mcaframe.plan")


class Partition:
    """The part of a plan one thread container runs: its leaves, in pass order."""

    def __init__(self, plan: Plan, name: str):
        self.plan = plan
        self.name = name
        self.time = CycleTime()
        self.cycle_count = 0
        self.publishers: list = []
        self.fetchers: list = []
        leaf_indices = [plan._index_of[id(leaf)] for leaf in plan.leaves
                        if plan.container_of[id(leaf)] == name]
        self._leaf_indices = leaf_indices
        self.modules: list[Module] = [plan.nodes[i] for i in leaf_indices]
        self._position = {i: k for k, i in enumerate(leaf_indices)}
        member = set(leaf_indices)
        self._sense_order = [i for i in plan._order["sense"] if i in member]
        self._control_order = [i for i in plan._order["control"] if i in member]
        if plan.bound:
            for node in plan.nodes:
                if plan.container_of[id(node)] == name:
                    node.time = self.time
        self._gates = [
            (gate.group, plan.slot(gate.source, "co", gate.element))
            for node in plan.nodes if node.is_group for gate in node.gates
            if any(plan.container_of[id(leaf)] == name for leaf in _leaves(gate.group))
        ]
        starts = [plan.offsets[id(m)]["si"] for m in self.modules]
        self.buffer_ranges = merge_ranges(
            (start, start + _width(m)) for start, m in zip(starts, self.modules, strict=True))
        self._ancestors = {i: [id(g) for g in _ancestors(plan.nodes[i])] for i in leaf_indices}
        self._unit = {i: id(plan.unit_of(plan.nodes[i])) for i in leaf_indices}
        # leaves whose controller inputs the finite-value guard checks (mcaframe.finite_guard)
        self._guard_steps = {i: step for i in leaf_indices
                             if (step := plan.finite_guard.step_for(i)) is not None}
        self._built_version = -1
        self._inactive: set[int] = set()
        self._steps: tuple = ()
        self._owners: tuple = ()
        self._blocks: list | None = None
        self.batches: list[BatchGroup] = []
        self._batch_timing: list[tuple[int, list[int]]] = []

    @property
    def step_paths(self) -> list[str]:
        return [m.path for m in self.modules]

    def describe_batches(self) -> list[dict]:
        """The batches this partition runs as one call each: phase, class, member paths."""
        return [b.describe() for b in self.batches]

    def _build_blocks(self) -> None:
        """The copies and calls of every leaf, computed once; rebuilds only select among them."""
        plan = self.plan
        by_dst: dict[tuple[int, str], list[Link]] = defaultdict(list)
        views: dict[str, list[Link]] = defaultdict(list)
        ends: dict[int, list[Link]] = defaultdict(list)
        shared: dict[int, list[Link]] = defaultdict(list)  # consumer index -> its shared links
        for link in plan.links:
            dst_node = plan._node_of_slot(link.dst)
            if _runner(plan, link, dst_node) != self.name:
                continue
            if id(link) in plan._shared_ids:
                shared[plan._index_of[id(dst_node)]].append(link)
                continue
            if link.phase == "view":
                vector = plan._slot_owner[link.dst][1]
                views[_view_pass(plan, link, vector)].append(link)
            elif link.phase == "end":
                ends[plan._index_of[id(dst_node)]].append(link)
            elif link.phase in ("sense", "control"):
                by_dst[(plan._index_of[id(dst_node)], link.phase)].append(link)
        blocks: list = []  # (phase, leaf index or -1, copy ops, method or None), or batches
        for phase, order in (("sense", self._sense_order), ("control", self._control_order)):
            level = getattr(plan, f"_{phase}_level")
            groups = batch_groups(plan, phase, order, level) if plan.batching else []
            if groups:
                order = sorted(order, key=lambda i: level[i])  # stable: pass order per level
            batched = {index: group for group in groups for index in group.indices}
            for index in order:
                leaf = plan.nodes[index]
                method = getattr(leaf, phase) if overrides(leaf, phase) else None
                if method is not None and plan.check_passes:
                    method = checked_method(leaf, phase, method)
                block = (phase, index, copy_ops(plan.buffer, by_dst.get((index, phase), [])),
                         method)
                group = batched.get(index)
                if group is None:
                    blocks.append(block)
                    continue
                if not group.blocks:
                    blocks.append(group)  # the batch runs where its first member would
                group.blocks.append(block)
            blocks.append((phase, -1, copy_ops(plan.buffer, views[phase]), None))
        self._end_links = ends
        self._shared_by_leaf = shared
        self._blocks = blocks
        self.batches = [b for b in blocks if isinstance(b, BatchGroup)]
        plan._batched.update(index for b in self.batches for index in b.indices)

    def rebuild(self) -> None:
        """Select this cycle's calls after an activation change or a failure (cheap: no copies
        are recomputed, so a gate switching on a real-time thread costs little)."""
        plan = self.plan
        if not plan.bound:
            raise StructureError(
                f"the plan of '{plan.root.path}' was compiled with bind=False (a description); "
                "compile() it to run it")
        if plan._superseded_by is not None:
            raise StructureError(
                f"this plan of '{plan.root.path}' no longer owns its modules: a later compile() "
                f"of '{plan._superseded_by}' rebound their vectors; run the newest plan")
        if self._blocks is None:
            self._build_blocks()
        requested = plan._requested_active
        failed_units = plan._failed_units
        inactive = {i for i in self._leaf_indices
                    if any(requested.get(g, True) is False for g in self._ancestors[i])}
        failed = {i for i in self._leaf_indices if self._unit[i] in failed_units}
        for index in sorted(inactive - self._inactive - failed):
            leaf = plan.nodes[index]
            for element, value in leaf.safe_controller_outputs.items():
                leaf.co[leaf.CO[element]] = value
            leaf.on_deactivate()
        self._inactive = inactive
        steps: list = [(-1, f) for f in self.fetchers]
        batch_timing: list[tuple[int, list[int]]] = []
        for block in self._blocks:
            if isinstance(block, BatchGroup):
                members = [b for b in block.blocks if b[1] not in failed]
                run = None
                if len(members) == len(block.blocks) and not (
                        block.phase == "control" and any(b[1] in inactive for b in members)):
                    run = block.step(plan.check_passes)
                if run is not None:
                    for phase, index, copies, _ in members:
                        steps.extend((self._position[index], op) for op in copies)
                        if phase == "control" and index in self._guard_steps:
                            steps.append((self._position[index], self._guard_steps[index]))
                    batch_timing.append((len(steps), [self._position[i] for i in block.indices]))
                    steps.append((-1, run))
                    continue
            else:
                members = [block]
            for phase, index, copies, method in members:
                if index in failed:
                    continue
                position = self._position.get(index, -1)
                steps.extend((position, op) for op in copies)
                if phase == "control" and index in self._guard_steps:
                    steps.append((position, self._guard_steps[index]))
                if method is not None and not (phase == "control" and index in inactive):
                    steps.append((position, method))
        self._batch_timing = batch_timing
        live_ends = [lk for index, links in self._end_links.items() if index not in failed
                     for lk in links]
        steps.extend((-1, op) for op in copy_ops(plan.buffer, live_ends))
        # a failed module's input slots stop following its producers, as copies would
        steps.extend((-1, op) for op in copy_ops(plan.buffer, [
            lk for index, links in self._shared_by_leaf.items() if index not in failed
            for lk in links]))
        steps.extend((-1, f) for f in self.publishers)
        self._owners = tuple(position for position, _ in steps)
        self._steps = tuple(op for _, op in steps)
        self._timing_owners = np.array([len(self.modules) if p < 0 else p for p in self._owners],
                                       dtype=np.intp)
        self._stamps = [0] * len(self._steps)
        self._built_version = plan._version

    def _apply_gates(self) -> None:
        plan = self.plan
        buffer = plan.buffer
        for group, slot in self._gates:
            wanted = bool(buffer[slot] > 0.5)
            if plan._requested_active.get(id(group), True) is not wanted:
                plan._requested_active[id(group)] = wanted
                plan._version += 1

    def cycle(self) -> None:
        """Run one cycle: `mcaframe.plan` documents the order of its steps and why."""
        if self._gates:
            self._apply_gates()
        if self._built_version != self.plan._version:
            self.rebuild()
        try:
            for step in self._steps:
                step()
        except Exception as exc:  # noqa: BLE001 - re-raised as ModuleError below
            self._recover(exc, self._steps, self._owners, step)
        self.cycle_count += 1

    def cycle_timed(self, ns_out: np.ndarray) -> None:
        """Same as cycle(), adding each module's nanoseconds (its copies included) to ns_out.

        One clock read per step into a preallocated list, summed per module at the end, so
        sampling costs little more than the cycle itself.
        """
        if self._gates:
            self._apply_gates()
        if self._built_version != self.plan._version:
            self.rebuild()
        stamps = self._stamps
        clock = perf_counter_ns
        k = 0
        start = clock()
        try:
            for step in self._steps:
                step()
                stamps[k] = clock()
                k += 1
        except Exception as exc:  # noqa: BLE001
            self._recover(exc, self._steps, self._owners, step)
        finally:  # also for a failing cycle: the steps up to the failure count
            if k:
                self._add_times(ns_out, start, k)
        self.cycle_count += 1

    def _add_times(self, ns_out: np.ndarray, start: int, k: int) -> None:
        durations = np.diff(np.array(self._stamps[:k], dtype=np.int64), prepend=start)
        totals = np.zeros(len(self.modules) + 1, dtype=ns_out.dtype)
        np.add.at(totals, self._timing_owners[:k], durations)
        for step_index, positions in self._batch_timing:  # a batch's time, split evenly
            if step_index < k:
                totals[positions] += durations[step_index] // len(positions)
        ns_out += totals[:-1]

    def _recover(self, exc: Exception, steps: tuple, owners: tuple, failed_step) -> None:
        """Mark the failing module's unit failed, finish the rest of this cycle, stop the unit,
        raise ModuleError."""
        plan = self.plan
        errors: list[ModuleError] = []
        stopping: list[Module] = []
        index = next(k for k, step in enumerate(steps) if step is failed_step)
        try:
            while True:
                failing, phase = _failing_modules(exc, self.modules, steps[index])
                if not failing:
                    raise exc
                errors.extend(self._fail(module, phase, exc, stopping) for module in failing)
                skip = {self._position[i] for i in self._leaf_indices
                        if self._unit[i] in plan._failed_units}
                # a batch that named its failing row changed nothing: run the others alone now
                again_from = index if isinstance(exc, MemberError) and isinstance(
                    steps[index], BatchStep) else index + 1
                exc = None
                for k in range(again_from, len(steps)):
                    if owners[k] in skip:
                        continue
                    try:
                        self._run_around(steps[k], skip)
                    except Exception as again:  # noqa: BLE001
                        exc, index = again, k
                        break
                if exc is None:
                    break
            self.cycle_count += 1  # the cycle did complete, minus the failed unit
        finally:
            for leaf in stopping:
                stop_after_failure(leaf)
        first = errors[0]
        raise first from first.cause

    def _run_around(self, step, skip: set[int]) -> None:
        """Run one step for the rest of a failing cycle: a batch with a failed member runs
        its other members one by one."""
        if not isinstance(step, BatchStep):
            step()
            return
        positions = [self._position[self.plan._index_of[id(m)]] for m in step.members]
        if not skip.intersection(positions):
            step()
            return
        for method, position in zip(step.alone, positions, strict=True):
            if position not in skip and method is not None:
                method()

    def _fail(self, module: Module, phase: str, exc: BaseException,
              stopping: list[Module]) -> ModuleError:
        """Record the failure and mark the unit failed; its leaves join `stopping`, stopped
        when the rest of the cycle has run (so a stop hook never changes what the other
        units read in this cycle, whether they copy their inputs or read them in place)."""
        plan = self.plan
        unit = plan.unit_of(module)
        error = ModuleError(module.path, phase, self.cycle_count, exc, time=self.time.now,
                            unit=unit.path, location=user_location(exc, module),
                            container=self.name)
        module.error = exc
        plan._failed_units.add(id(unit))
        plan._version += 1
        plan.errors.append(error)
        log.error("%s; stopping '%s'", error, unit.path)
        for leaf in _leaves(unit) if unit.is_group else [unit]:
            if leaf.lifecycle == "running" and all(leaf is not m for m in stopping):
                stopping.append(leaf)
        module.lifecycle = Lifecycle.ERROR
        return error


def _runner(plan: Plan, link: Link, dst_node: Module) -> str:
    """The container that copies a link: its destination's; for a group's port view whose
    group has no container of its own running (none of its leaves runs there), the first,
    which is also where the recorder records that group."""
    name = plan.container_of[id(dst_node)]
    if link.phase != "view" or name in plan.partitions:
        return name
    return next(iter(plan.partitions))


def _view_pass(plan: Plan, link: Link, vector: str) -> str:
    """The pass after which a group port view is copied: the one its leaf writes it in."""
    src_node = plan._node_of_slot(link.src)
    src_vector = plan._slot_owner[link.src][1]
    if not src_node.is_group and src_vector in ("so", "co"):
        return output_pass(src_node, src_vector)
    return "sense" if vector in ("si", "so") else "control"


def _ancestors(module: Module) -> list[Module]:
    chain = []
    node = module.parent
    while node is not None:
        chain.append(node)
        node = node.parent
    return chain


def _failing_modules(exc: BaseException, modules: list[Module], step) -> tuple[list[Module], str]:
    """The module whose frame raised (outermost partition member on the traceback), else all
    members of a failing batch, else nobody (the error is not a module's)."""
    tb = exc.__traceback__
    members = {id(m) for m in modules}
    while tb is not None:
        frame = tb.tb_frame
        candidate = frame.f_locals.get("self")
        if isinstance(candidate, Module) and id(candidate) in members:
            return [candidate], frame.f_code.co_name
        tb = tb.tb_next
    if isinstance(step, BatchStep):
        row = exc.row if isinstance(exc, MemberError) else getattr(exc, "batch_row", None)
        if row is not None and 0 <= row < len(step.members):
            return [step.members[row]], step.batch.phase
        return list(step.members), step.batch.phase
    return [], ""


def _leaves(group: Module):
    return [n for n in group.walk() if not n.is_group] if group.is_group else [group]


def _width(module: Module) -> int:
    return sum(len(module.element_names(v)) for v in VECTORS)
