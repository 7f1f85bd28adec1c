"""The compiled plan: one buffer, resolved element links, an execution order, no loops.

Compiling flattens the hierarchy. Every element of every vector gets a slot in one contiguous
float64 buffer (each module as [si, so, ci, co], each group's subtree contiguous, depth first),
so a recorder can write a whole subsystem as one memory range. Edges through group boundaries
are resolved to the leaf that really produces the value, and each cycle is a flat tuple of
calls: module methods and vectorised copies, with no per-element Python work.

One cycle of a partition, in this order, and why:
  1. gates and activation changes are applied (cycle boundary: a group never switches mid-pass);
  2. hand-over inputs from other containers are fetched (latest complete value, under a lock);
  3. the sense pass runs bottom-up along sensor edges, so every module sees this cycle's data;
  4. the control pass runs top-down along control edges, after sensing, so commands are computed
     from fresh measurements (MCA2 ran Sense then Control for the same reason);
  5. delay edges and co -> si cross edges are copied: their destinations see the value next cycle;
  6. outputs read by other containers are published.
"""

from __future__ import annotations

import heapq
import logging
import threading
from collections import defaultdict
from functools import partial
from time import perf_counter_ns
from typing import Any

import numpy as np

from mcaframe.errors import AlgebraicLoopError, ModuleError, StructureError
from mcaframe.module import CycleTime, Module, overrides
from mcaframe.ports import VECTORS

log = logging.getLogger("mcaframe.plan")

DEFAULT_CONTAINER = "main"
_WARN_LISTED = 6  # unconnected inputs named in the warning; Plan.unconnected has all


class Link:
    """A resolved element connection from the producing slot to a leaf or group input slot."""

    __slots__ = ("src", "dst", "phase", "through")

    def __init__(self, src: int, dst: int, phase: str, through: list):
        self.src = src
        self.dst = dst
        self.phase = phase  # "sense", "control", "end", "handover"
        self.through = through  # the declared edges on the way, outermost last


class Plan:
    """Immutable description of how a group runs, plus the buffer it runs in."""

    def __init__(self, root: Module, *, strict: bool = False, bind: bool = True):
        """`bind=False` derives everything but leaves the modules' vectors where they are:
        a description (for drawing, logging) that cannot disturb a plan already running."""
        if not root.is_group:
            raise StructureError(f"'{root.path}' is a module; compile a Group")
        self.root = root
        self.bound = bind
        self._superseded_by: str | None = None
        self.nodes: list[Module] = list(root.walk())
        self.leaves: list[Module] = [n for n in self.nodes if not n.is_group]
        self._index_of = {id(n): i for i, n in enumerate(self.nodes)}
        self._assign_containers()
        self._layout()
        self._resolve_links()
        self._check_unconnected(strict)
        self._order = {"sense": self._topological("sense"), "control": self._topological("control")}
        self.errors: list[ModuleError] = []
        self._version = 0
        self._requested_active: dict[int, bool] = {}
        self._failed_units: set[int] = set()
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
                setattr(node, vector, view)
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
        """Leaf -> links that must be produced before it runs in this pass."""
        wanted = ("so", "si") if phase == "sense" else ("co", "ci")
        deps: dict[int, list[Link]] = defaultdict(list)
        for link in self.links:
            if link.phase != phase:
                continue
            src_node = self._node_of_slot(link.src)
            if src_node.is_group:
                continue
            if (self._slot_owner[link.src][1], self._slot_owner[link.dst][1]) == wanted:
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

    def start(self) -> None:
        for leaf in self.leaves:
            leaf.start()
            leaf.lifecycle = "running"

    def stop(self) -> None:
        for leaf in reversed(self.leaves):
            if leaf.lifecycle == "running":
                _stop_quietly(leaf)
                leaf.lifecycle = "stopped"

    def reset(self) -> None:
        """Zero all vectors, clear failures and activation overrides, call reset hooks."""
        self.buffer[:] = 0.0
        self.errors.clear()
        self._failed_units.clear()
        self._requested_active.clear()
        self._version += 1
        for leaf in self.leaves:
            leaf.error = None
            leaf._changed_snapshots = {}
            leaf.reset()
        for partition in self.partitions.values():
            partition.cycle_count = 0
            partition.rebuild()

    def cycle(self) -> None:
        """One cycle of every partition, in declaration order (single-rate convenience)."""
        for partition in self.partitions.values():
            partition.cycle()

    def structure(self) -> dict:
        """Plain JSON-able description: what the renderer, the recorder and the CLI use."""
        sense_level = getattr(self, "_sense_level", {})
        control_level = getattr(self, "_control_level", {})
        modules = []
        for index, node in enumerate(self.nodes):
            doc = (node.doc if node.is_group else type(node).__doc__) or ""
            modules.append({
                "path": node.path,
                "name": node.name,
                "class": f"{type(node).__module__}.{type(node).__qualname__}",
                "kind": "group" if node.is_group else "module",
                "parent": node.parent.path if node.parent is not None and node is not self.root
                else None,
                "container": self.container_of[id(node)],
                "doc": doc.strip().splitlines()[0] if doc.strip() else "",
                "vectors": {v: list(node.element_names(v)) for v in VECTORS},
                "offsets": dict(self.offsets[id(node)]),
                "parameters": node.parameters(),
                "levels": None if node.is_group else {
                    "sense": sense_level.get(index, 0), "control": control_level.get(index, 0)},
            })
        edges = [edge.to_dict() for node in self.nodes if node.is_group for edge in node.edges]
        gates = [gate.to_dict() for node in self.nodes if node.is_group for gate in node.gates]
        root_prefix = self.root.path
        return {
            "format": "mcaframe.structure/1",
            "root": root_prefix,
            "buffer_size": int(self.buffer.size),
            "modules": modules,
            "edges": edges,
            "gates": gates,
            "order": {phase: [self.nodes[i].path for i in self._order[phase]]
                      for phase in ("sense", "control")},
            "containers": {name: [m.path for m in part.modules]
                           for name, part in self.partitions.items()},
            "unconnected": list(self.unconnected),
        }


class Handover:
    """Latest complete value from one container to another; never a torn vector.

    The producer copies its outputs into a staging array at the end of its cycle and the
    consumer copies them out at the start of its cycle, both under one lock, so a consumer
    sees either the whole previous publication or the whole new one.
    """

    def __init__(self, buffer: np.ndarray, src_part: str, dst_part: str, links: list[Link]):
        self.src_part = src_part
        self.dst_part = dst_part
        self._buffer = buffer
        self._src = np.array([lk.src for lk in links], dtype=np.intp)
        self._dst = np.array([lk.dst for lk in links], dtype=np.intp)
        self._staging = np.zeros(len(links))
        self._lock = threading.Lock()
        self.publications = 0

    def publish(self) -> None:
        with self._lock:
            self._staging[:] = self._buffer[self._src]
            self.publications += 1

    def fetch(self) -> None:
        with self._lock:
            self._buffer[self._dst] = self._staging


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
        self.buffer_ranges = _ranges(
            (start, start + _width(m)) for start, m in zip(starts, self.modules, strict=True))
        self._ancestors = {i: [id(g) for g in _ancestors(plan.nodes[i])] for i in leaf_indices}
        self._unit = {i: id(plan.unit_of(plan.nodes[i])) for i in leaf_indices}
        self._built_version = -1
        self._inactive: set[int] = set()
        self._steps: tuple = ()
        self._owners: tuple = ()
        self._blocks: list | None = None

    @property
    def step_paths(self) -> list[str]:
        return [m.path for m in self.modules]

    def _build_blocks(self) -> None:
        """The copies and calls of every leaf, computed once; rebuilds only select among them."""
        plan = self.plan
        by_dst: dict[tuple[int, str], list[Link]] = defaultdict(list)
        views: dict[str, list[Link]] = defaultdict(list)
        ends: dict[int, list[Link]] = defaultdict(list)
        for link in plan.links:
            dst_node = plan._node_of_slot(link.dst)
            if plan.container_of[id(dst_node)] != self.name:
                continue
            if link.phase == "view":
                vector = plan._slot_owner[link.dst][1]
                views["sense" if vector in ("si", "so") else "control"].append(link)
            elif link.phase == "end":
                ends[plan._index_of[id(dst_node)]].append(link)
            elif link.phase in ("sense", "control"):
                by_dst[(plan._index_of[id(dst_node)], link.phase)].append(link)
        blocks = []  # (phase, leaf index or -1, copy ops, method or None)
        for phase, order in (("sense", self._sense_order), ("control", self._control_order)):
            for index in order:
                leaf = plan.nodes[index]
                method = getattr(leaf, phase) if overrides(leaf, phase) else None
                blocks.append((phase, index, _copy_ops(plan.buffer, by_dst.get((index, phase), [])),
                               method))
            blocks.append((phase, -1, _copy_ops(plan.buffer, views[phase]), None))
        self._end_links = ends
        self._blocks = blocks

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
        for phase, index, copies, method in self._blocks:
            if index in failed:
                continue
            position = self._position.get(index, -1)
            steps.extend((position, op) for op in copies)
            if method is not None and not (phase == "control" and index in inactive):
                steps.append((position, method))
        live_ends = [lk for index, links in self._end_links.items() if index not in failed
                     for lk in links]
        steps.extend((-1, op) for op in _copy_ops(plan.buffer, live_ends))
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
        """Run one cycle: see the module docstring for the order of its steps."""
        if self._gates:
            self._apply_gates()
        if self._built_version != self.plan._version:
            self.rebuild()
        try:
            for step in self._steps:
                step()
        except Exception as exc:  # noqa: BLE001 - re-raised as ModuleError below
            self._recover(exc, self._steps, self._owners)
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
            self._recover(exc, self._steps, self._owners)
        if k:
            times = np.array(stamps[:k], dtype=np.int64)
            durations = np.diff(times, prepend=start)
            totals = np.zeros(len(self.modules) + 1, dtype=ns_out.dtype)
            np.add.at(totals, self._timing_owners[:k], durations)
            ns_out += totals[:-1]
        self.cycle_count += 1

    def _recover(self, exc: Exception, steps: tuple, owners: tuple) -> None:
        """Stop the failing module's unit, finish the rest of this cycle, raise ModuleError."""
        plan = self.plan
        errors: list[ModuleError] = []
        while True:
            module, phase = _failing_module(exc, self.modules)
            if module is None:
                raise exc
            errors.append(self._fail(module, phase, exc))
            position = self._position[plan._index_of[id(module)]]
            failed_index = _step_index(steps, owners, module, phase, position)
            skip = {self._position[i] for i in self._leaf_indices
                    if self._unit[i] in plan._failed_units}
            exc = None
            for step, owner in zip(steps[failed_index + 1:], owners[failed_index + 1:],
                                   strict=True):
                if owner in skip:
                    continue
                try:
                    step()
                except Exception as again:  # noqa: BLE001
                    steps, owners = steps[steps.index(step):], owners[steps.index(step):]
                    exc = again
                    break
            if exc is None:
                break
        self.cycle_count += 1  # the cycle did complete, minus the failed unit
        first = errors[0]
        raise first from first.cause

    def _fail(self, module: Module, phase: str, exc: BaseException) -> ModuleError:
        plan = self.plan
        error = ModuleError(module.path, phase, self.cycle_count, exc)
        module.error = exc
        unit = plan.unit_of(module)
        plan._failed_units.add(id(unit))
        plan._version += 1
        plan.errors.append(error)
        log.error("%s; stopping '%s'", error, unit.path)
        for leaf in _leaves(unit) if unit.is_group else [unit]:
            if leaf.lifecycle == "running":
                _stop_quietly(leaf)
                leaf.lifecycle = "stopped"
        module.lifecycle = "error"
        return error


def _step_index(steps: tuple, owners: tuple, module: Module, phase: str, position: int) -> int:
    for k, (step, owner) in enumerate(zip(steps, owners, strict=True)):
        if owner == position and getattr(step, "__self__", None) is module and getattr(
                step, "__name__", "") == phase:
            return k
    return len(steps) - 1


def _ancestors(module: Module) -> list[Module]:
    chain = []
    node = module.parent
    while node is not None:
        chain.append(node)
        node = node.parent
    return chain


def _failing_module(exc: BaseException, modules: list[Module]) -> tuple[Module | None, str]:
    tb = exc.__traceback__
    members = {id(m) for m in modules}
    while tb is not None:
        frame = tb.tb_frame
        candidate = frame.f_locals.get("self")
        if isinstance(candidate, Module) and id(candidate) in members:
            return candidate, frame.f_code.co_name
        tb = tb.tb_next
    return None, ""


def _stop_quietly(module: Module) -> None:
    try:
        module.stop()
    except Exception:  # noqa: BLE001 - a failing stop hook must not hide the first error
        log.exception("stop() of '%s' failed", module.path)


def _leaves(group: Module):
    return [n for n in group.walk() if not n.is_group] if group.is_group else [group]


def _width(module: Module) -> int:
    return sum(len(module.element_names(v)) for v in VECTORS)


def _ranges(spans) -> list[tuple[int, int]]:
    merged: list[list[int]] = []
    for start, stop in sorted(spans):
        if stop == start:
            continue
        if merged and merged[-1][1] == start:
            merged[-1][1] = stop
        else:
            merged.append([start, stop])
    return [(a, b) for a, b in merged]


def _scatter(buffer: np.ndarray, dst: np.ndarray, src: np.ndarray) -> None:
    buffer[dst] = buffer[src]


def _copy_ops(buffer: np.ndarray, links: list[Link]) -> list:
    """Vectorised copies for a set of links: one slice assignment for one contiguous run, else
    one fancy-index scatter (measured: a slice assignment ~0.5 µs, a scatter ~0.7 µs, np.take
    with out= ~2.6 µs, so two runs already favour the scatter)."""
    if not links:
        return []
    pairs = sorted((lk.dst, lk.src) for lk in links)
    runs: list[list[int]] = []  # [dst_start, src_start, length]
    for dst, src in pairs:
        if runs and runs[-1][0] + runs[-1][2] == dst and runs[-1][1] + runs[-1][2] == src:
            runs[-1][2] += 1
        else:
            runs.append([dst, src, 1])
    if len(runs) == 1:
        d, s, n = runs[0]
        return [partial(buffer[d:d + n].__setitem__, slice(None), buffer[s:s + n])]
    dst = np.array([d for d, _ in pairs], dtype=np.intp)
    src = np.array([s for _, s in pairs], dtype=np.intp)
    return [partial(_scatter, buffer, dst, src)]
