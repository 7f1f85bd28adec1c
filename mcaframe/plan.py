"""The compiled plan: one buffer, resolved element links, an execution order, no loops.

Compiling flattens the hierarchy. Every element of every vector gets a slot in one contiguous
float64 buffer (each module as [si, so, ci, co], each group's subtree contiguous, depth first),
so a recorder can write a whole subsystem as one memory range. Edges through group boundaries
are resolved to the leaf that really produces the value, and each cycle is a flat tuple of
calls: module methods (or one batched call for many same-class modules, mcaframe.batch) and
vectorised copies, with no per-element Python work. Sensor inputs read their producers' slots
in place where a copy would be redundant (mcaframe.sharing).

One cycle of a partition, in this order, and why:
  1. gates and activation changes are applied (cycle boundary: a group never switches mid-pass);
  2. hand-over inputs from other containers are fetched (latest complete value, under a lock);
  3. the sense pass runs bottom-up along sensor edges, so every module sees this cycle's data;
  4. the control pass runs top-down along control edges, after sensing, so commands are computed
     from fresh measurements (MCA2 ran Sense then Control for the same reason);
  5. delay edges and co -> si cross edges are copied: their destinations see the value next cycle,
     and the slots of inputs read in place are refreshed, so the buffer is complete;
  6. outputs read by other containers are published.
Within a pass the order follows each output's writing pass (`Module.output_passes`); with
batches the pass runs level by level.
"""

from __future__ import annotations

import heapq
import logging
import os
from collections import defaultdict
from typing import Any

import numpy as np

from mcaframe.copies import Link
from mcaframe.describe import declared_edges, module_info
from mcaframe.errors import (
    AlgebraicLoopError,
    LifecycleError,
    ModuleError,
    StructureError,
    TransitionError,
)
from mcaframe.finite_guard import FiniteGuard
from mcaframe.handover import Handover
from mcaframe.lifecycle import (
    TRANSITIONS,
    Lifecycle,
    allowed,
    stop_after_failure,
    transition,
)
from mcaframe.module import Module
from mcaframe.partition import Partition
from mcaframe.pass_check import check_declaration, output_pass
from mcaframe.ports import VECTORS
from mcaframe.sharing import share_inputs as share_inputs_of
from mcaframe.structure import ContainerInfo, ElementRef, ExecutionOrder, Levels, Structure

log = logging.getLogger("mcaframe.plan")

DEFAULT_CONTAINER = "main"
CHECK_PASSES_VARIABLE = "MCAFRAME_CHECK_PASSES"  # "1": every compile() checks output passes
_WARN_LISTED = 6  # unconnected inputs named in the warning; Plan.unconnected has all


class Plan:
    """Immutable description of how a group runs, plus the buffer it runs in."""

    def __init__(self, root: Module, *, strict: bool = False, bind: bool = True,
                 share_inputs: bool = True, check_passes: bool | None = None,
                 batch: bool = True):
        """`bind=False` derives everything but leaves the modules' vectors where they are:
        a description (for drawing, logging) that cannot disturb a plan already running."""
        if not root.is_group:
            raise StructureError(f"'{root.path}' is a module; compile a Group")
        self.root = root
        self.bound = bind
        if check_passes is None:
            check_passes = os.environ.get(CHECK_PASSES_VARIABLE, "") not in ("", "0")
        self.check_passes = check_passes
        self.batching = batch
        self._batched: set[int] = set()  # node indices of batch members (see mcaframe.batch)
        self._superseded_by: str | None = None
        self.nodes: list[Module] = list(root.walk())
        self.leaves: list[Module] = [n for n in self.nodes if not n.is_group]
        for leaf in self.leaves:
            check_declaration(leaf)
        self._index_of = {id(n): i for i, n in enumerate(self.nodes)}
        self._assign_containers()
        self._layout()
        self._resolve_links()
        self._check_unconnected(strict)
        self._order = {"sense": self._topological("sense"), "control": self._topological("control")}
        self.shared_links = share_inputs_of(self, share_inputs)  # see mcaframe.sharing
        self._shared_ids = {id(lk) for lk in self.shared_links}
        self.errors: list[ModuleError] = []
        self._version = 0
        self._requested_active: dict[int, bool] = {}
        self._failed_units: set[int] = set()
        self.finite_guard = FiniteGuard(self)  # see mcaframe.finite_guard
        self.partitions: dict[str, Partition] = {}
        for name in self.container_names:
            self.partitions[name] = Partition(self, name)
        self._wire_handover()
        if self.bound:
            for partition in self.partitions.values():
                partition.rebuild()

    # -- construction ------------------------------------------------------------------------
    def _assign_containers(self) -> None:
        self.container_of: dict[int, str] = {}
        names: list[str] = []
        for node in self.nodes:
            if node.container is not None:
                name = node.container
            elif node.parent is not None and node is not self.root:
                name = self.container_of[id(node.parent)]
            else:
                name = DEFAULT_CONTAINER
            self.container_of[id(node)] = name
            if not node.is_group and name not in names:
                names.append(name)
        self.container_names = names or [DEFAULT_CONTAINER]

    def _layout(self) -> None:
        self.offsets: dict[int, dict[str, int]] = {}
        slot_owner: list[tuple[int, str, int]] = []
        offset = 0
        for node_index, node in enumerate(self.nodes):
            starts = {}
            for vector in VECTORS:
                starts[vector] = offset
                count = len(node.element_names(vector))
                slot_owner.extend((node_index, vector, k) for k in range(count))
                offset += count
            self.offsets[id(node)] = starts
        self.buffer = np.zeros(offset)
        self._slot_owner = slot_owner
        if not self.bound:
            return
        for previous in {id(p): p for n in self.nodes
                         if (p := getattr(n, "_bound_plan", None)) is not None}.values():
            previous._superseded_by = self.root.path
            previous._version += 1  # its partitions notice at their next cycle boundary
        for node in self.nodes:
            node._bound_plan = self
            for vector in VECTORS:
                start = self.offsets[id(node)][vector]
                view = self.buffer[start:start + len(node.element_names(vector))]
                node._bind_vector(vector, view)
            node._changed_snapshots = {}

    def slot(self, module: Module, vector: str, element: int | str) -> int:
        """Buffer index of one element."""
        if isinstance(element, str):
            element = getattr(module, vector.upper())[element]
        return self.offsets[id(module)][vector] + element

    def describe_slot(self, index: int) -> str:
        node_index, vector, element = self._slot_owner[index]
        node = self.nodes[node_index]
        return f"{node.path}.{vector}.{node.element_names(vector)[element]}"

    def _node_of_slot(self, index: int) -> Module:
        return self.nodes[self._slot_owner[index][0]]

    def _resolve_links(self) -> None:
        driver: dict[int, tuple[int, Any]] = {}
        for node in self.nodes:
            if not node.is_group:
                continue
            for edge in node.edges:
                for s, d in edge.pairs:
                    driver[self.slot(edge.dst, edge.dst_vector, d)] = (
                        self.slot(edge.src, edge.src_vector, s), edge)
        self.links: list[Link] = []
        self.unconnected: list[str] = []
        self._open_group_inputs: set[int] = set()
        for node in self.nodes:
            for vector in VECTORS:
                for k in range(len(node.element_names(vector))):
                    dst = self.slot(node, vector, k)
                    is_leaf_input = not node.is_group and vector in ("si", "ci")
                    is_group_view = node.is_group and not (node is self.root
                                                           and vector in ("si", "ci"))
                    if not (is_leaf_input or is_group_view):
                        continue
                    resolved = self._follow(dst, driver)
                    if resolved is None:
                        if is_leaf_input:
                            self.unconnected.append(self.describe_slot(dst))
                        continue
                    src, through = resolved
                    self.links.append(Link(src, dst, self._phase(src, dst, through), through))
        self.unconnected.extend(self.describe_slot(s) for s in sorted(self._open_group_inputs))

    def _follow(self, dst: int, driver) -> tuple[int, list] | None:
        through = []
        current = dst
        for _ in range(len(self._slot_owner) + 1):
            if current not in driver:
                node = self._node_of_slot(current)
                vector = self._slot_owner[current][1]
                if current != dst and node.is_group and vector in ("si", "ci"):
                    if node is not self.root:
                        self._open_group_inputs.add(current)
                    return current, through  # an input of the plan, written from outside
                return None
            current, edge = driver[current]
            through.append(edge)
            node = self._node_of_slot(current)
            if not node.is_group:
                return current, through
        raise StructureError(f"edge chain into {self.describe_slot(dst)} does not end")

    def _phase(self, src: int, dst: int, through: list) -> str:
        src_node = self._node_of_slot(src)
        dst_node = self._node_of_slot(dst)
        src_vector = self._slot_owner[src][1]
        dst_vector = self._slot_owner[dst][1]
        if dst_node.is_group:
            return "view"
        if not src_node.is_group and (
            self.container_of[id(src_node)] != self.container_of[id(dst_node)]
        ):
            return "handover"
        if any(edge.kind == "delay" for edge in through):
            return "end"
        if src_vector == "co" and dst_vector == "si":
            return "end"
        return "sense" if dst_vector == "si" else "control"

    def _check_unconnected(self, strict: bool) -> None:
        if not self.unconnected:
            return
        if strict:
            listing = ", ".join(self.unconnected)
            raise StructureError(f"{self.root.path}: unconnected inputs: {listing}")
        shown = ", ".join(self.unconnected[:_WARN_LISTED])
        hidden = len(self.unconnected) - _WARN_LISTED
        more = f" (+{hidden} more)" if hidden > 0 else ""
        log.warning("%s: %d inputs not driven by any edge, read as 0 unless written from "
                    "outside: %s%s; Plan.unconnected lists them, compile(strict=True) refuses "
                    "them", self.root.path, len(self.unconnected), shown, more)

    def _dependencies(self, phase: str) -> dict[int, list[Link]]:
        """Leaf -> links that must be produced before it runs in this pass: links copied in
        this pass from an output its producer writes in this pass (`Module.output_passes`;
        by default sensor outputs in the sense pass, controller outputs in the control pass)."""
        deps: dict[int, list[Link]] = defaultdict(list)
        for link in self.links:
            if link.phase != phase:
                continue
            src_node = self._node_of_slot(link.src)
            if src_node.is_group:
                continue
            if output_pass(src_node, self._slot_owner[link.src][1]) == phase:
                deps[self._index_of[id(self._node_of_slot(link.dst))]].append(link)
        return deps

    def _topological(self, phase: str) -> list[int]:
        deps = self._dependencies(phase)
        successors: dict[int, set[int]] = defaultdict(set)
        indegree = {self._index_of[id(leaf)]: 0 for leaf in self.leaves}
        for dst, links in deps.items():
            for source in {self._index_of[id(self._node_of_slot(lk.src))] for lk in links}:
                if dst not in successors[source]:
                    successors[source].add(dst)
                    indegree[dst] += 1
        ready = [i for i, d in indegree.items() if d == 0]
        heapq.heapify(ready)
        order: list[int] = []
        level = dict.fromkeys(indegree, 0)
        while ready:
            current = heapq.heappop(ready)
            order.append(current)
            for nxt in successors[current]:
                level[nxt] = max(level[nxt], level[current] + 1)
                indegree[nxt] -= 1
                if indegree[nxt] == 0:
                    heapq.heappush(ready, nxt)
        if len(order) != len(indegree):
            stuck = [i for i in indegree if i not in set(order)]
            raise AlgebraicLoopError(self._describe_loop(phase, stuck, deps))
        setattr(self, f"_{phase}_level", level)
        return order

    def _describe_loop(self, phase: str, stuck: list[int], deps) -> str:
        """Find one concrete loop among the stuck leaves and print it element by element."""
        stuck_set = set(stuck)
        incoming: dict[int, list[Link]] = {
            dst: [lk for lk in links
                  if self._index_of[id(self._node_of_slot(lk.src))] in stuck_set]
            for dst, links in deps.items() if dst in stuck_set
        }
        # Walk backwards from any stuck node until a node repeats: that is a loop.
        start = min(i for i in stuck if incoming.get(i))
        seen: dict[int, int] = {}
        trail: list[Link] = []
        current = start
        while current not in seen:
            seen[current] = len(trail)
            link = incoming[current][0]
            trail.append(link)
            current = self._index_of[id(self._node_of_slot(link.src))]
        loop = list(reversed(trail[seen[current]:]))
        hops = []
        for link in loop:
            hops.append(f"{self.describe_slot(link.src)} -> {self.describe_slot(link.dst)}")
        return (
            f"algebraic loop in the {phase} pass of '{self.root.path}': "
            + "; then ".join(hops)
            + ". Each module's outputs depend on its inputs within one pass, so this cannot be "
            "ordered; break it with Group.delay_edge(...) where a one-cycle delay is acceptable"
        )

    def _wire_handover(self) -> None:
        by_pair: dict[tuple[str, str], list[Link]] = defaultdict(list)
        for link in self.links:
            if link.phase == "handover":
                src_part = self.container_of[id(self._node_of_slot(link.src))]
                dst_part = self.container_of[id(self._node_of_slot(link.dst))]
                by_pair[(src_part, dst_part)].append(link)
        self.handovers: list[Handover] = []
        for (src_part, dst_part), links in by_pair.items():
            handover = Handover(self.buffer, src_part, dst_part, links)
            self.handovers.append(handover)
            self.partitions[src_part].publishers.append(handover.publish)
            self.partitions[dst_part].fetchers.append(handover.fetch)

    # -- public ------------------------------------------------------------------------------
    def unit_of(self, module: Module) -> Module:
        """The top-level child of the root containing `module`: what a failure stops."""
        node = module
        while node.parent is not None and node.parent is not self.root:
            node = node.parent
        return node

    def find(self, path: str) -> Module:
        return self.root.find(path)

    def parameter_changed(self, module: Module) -> None:
        """A batch member's parameter changed: rebuild its batch at the next cycle boundary."""
        if self._index_of.get(id(module)) in self._batched:
            self._version += 1

    def set_active(self, path: str, active: bool) -> None:
        """Gate a group's control pass on or off, from the next cycle boundary on."""
        group = self.find(path)
        if not group.is_group:
            raise StructureError(f"set_active: '{path}' is a module, not a group")
        self._requested_active[id(group)] = bool(active)
        self._version += 1

    def is_active(self, path: str) -> bool:
        group = self.find(path)
        return self._requested_active.get(id(group), True)

    # -- lifecycle (mcaframe.lifecycle has the state diagram) -----------------------------
    def configure(self) -> None:
        """Configure every module not configured yet (`start()` does it too). A failing hook
        fails its top-level group as a failing cycle does; the first error is raised."""
        self._run_hooks("configure", [leaf for leaf in self.leaves
                                      if leaf.lifecycle == Lifecycle.UNCONFIGURED])

    def start(self) -> None:
        """Configure what is not yet, then start every module in declaration order.

        Refused (TransitionError) while a module runs or has failed (reset() first). A failing
        hook leaves its top-level group out (its modules already started are stopped; a start()
        that raises closes what it opened itself) and the other groups start; the first
        LifecycleError is raised, every one is in `errors`."""
        for leaf in self.leaves:
            failed = id(self.unit_of(leaf)) in self._failed_units
            if leaf.lifecycle in (Lifecycle.RUNNING, Lifecycle.ERROR) or failed:
                raise TransitionError(leaf.path, "start",
                                      Lifecycle.ERROR if failed else leaf.lifecycle,
                                      tuple(TRANSITIONS["start"]))
        self._start_the_rest()

    def _start_the_rest(self, first: LifecycleError | None = None) -> None:
        """Configure and start every module not running (and not in a failed group)."""
        first = self._run_hooks("configure", [leaf for leaf in self.leaves
                                              if leaf.lifecycle == Lifecycle.UNCONFIGURED],
                                raise_first=False, first=first)
        self._run_hooks("start", [leaf for leaf in self.leaves if leaf.lifecycle in (
            Lifecycle.CONFIGURED, Lifecycle.STOPPED)], first=first)

    def stop(self) -> None:
        """Stop every running module, in reverse declaration order (nothing running: nothing
        to do). A failing stop hook fails its group; the others still stop; the first
        LifecycleError is raised."""
        self._run_hooks("stop", [leaf for leaf in reversed(self.leaves)
                                 if leaf.lifecycle == Lifecycle.RUNNING], skip_failed=False)

    def reset(self) -> None:
        """Zero all vectors, clear failures and activation overrides, call every reset hook.

        Failed modules go to `stopped`; while the plan runs (a module is running) every
        module not running is started, so the failed groups run again from their initial
        state."""
        self.buffer[:] = 0.0
        self.errors.clear()
        self._failed_units.clear()
        self._requested_active.clear()
        self.finite_guard.reset()
        self._version += 1
        running = any(leaf.lifecycle == Lifecycle.RUNNING for leaf in self.leaves)
        for leaf in self.leaves:
            leaf.error = None
            leaf._changed_snapshots = {}
        try:
            first = self._run_hooks("reset", self.leaves, raise_first=False)
            if running:
                self._start_the_rest(first)
            elif first is not None:
                raise first
        finally:
            for partition in self.partitions.values():
                partition.cycle_count = 0
                partition.rebuild()

    def _run_hooks(self, hook: str, leaves: list[Module], *, skip_failed: bool = True,
                   raise_first: bool = True,
                   first: LifecycleError | None = None) -> LifecycleError | None:
        """Run `hook` on `leaves` (those of failed groups skipped unless `skip_failed` is
        False). A failing hook fails its top-level group like a failing cycle: the error is in
        `errors`, the group is left out of the cycles, and its running modules are stopped.
        Raises the first error (`first`, from an earlier call, wins) once all have run."""
        for leaf in leaves:
            unit = self.unit_of(leaf)
            if skip_failed and id(unit) in self._failed_units or not allowed(leaf, hook):
                continue  # a failure earlier in this loop stopped its group already
            partition = self.partitions[self.container_of[id(leaf)]]
            try:
                transition(leaf, hook, cycle=partition.cycle_count, time=partition.time.now,
                           unit=unit.path, container=partition.name)
            except LifecycleError as error:
                first = first or error
                self.errors.append(error)
                self._failed_units.add(id(unit))
                self._version += 1
                log.error("%s; stopping '%s'", error, unit.path)
                for other in reversed(self.leaves):
                    if other is not leaf and other.lifecycle == Lifecycle.RUNNING \
                            and self.unit_of(other) is unit:
                        stop_after_failure(other)
        if first is not None and raise_first:
            raise first
        return first

    def cycle(self) -> None:
        """One cycle of every partition, in declaration order (single-rate convenience)."""
        for partition in self.partitions.values():
            partition.cycle()

    def structure(self) -> Structure:
        """The typed description the renderer, the recorder and the CLI use (mcaframe.structure)."""
        sense_level = getattr(self, "_sense_level", {})
        control_level = getattr(self, "_control_level", {})
        modules = tuple(
            module_info(
                node,
                parent=node.parent.path if node.parent is not None and node is not self.root
                else None,
                container=self.container_of[id(node)],
                offsets=self.offsets[id(node)],
                levels=None if node.is_group else Levels(
                    sense=sense_level.get(index, 0), control=control_level.get(index, 0)),
            )
            for index, node in enumerate(self.nodes))
        edges, gates = declared_edges(self.nodes)
        return Structure(
            root=self.root.path,
            modules=modules,
            edges=edges,
            gates=gates,
            buffer_size=int(self.buffer.size),
            order=ExecutionOrder(**{phase: tuple(self.nodes[i].path for i in self._order[phase])
                                    for phase in ("sense", "control")}),
            containers=tuple(ContainerInfo(name, tuple(m.path for m in part.modules))
                             for name, part in self.partitions.items()),
            unconnected=tuple(ElementRef(*text.rsplit(".", 2)) for text in self.unconnected),
        )
