"""The finite-value guard: no NaN or inf reaches a module that hands its inputs to hardware.

A module class whose controller inputs go to actuators declares
`finite_controller_inputs = True` (the CAN JointDriver does). The plan then checks those inputs
in every control pass, after the copies that fill them (and after hand-over fetches, delay
edges and writes from outside, which happen earlier) and right before the module's control()
runs. An element that is NaN or inf is replaced by its last finite value (0 before there was
one), so control() and everything after it (the recorder included) see the held value, and the
guard records a `HeldValue` that names the guarded input, the bad value and where it came from:
the producing module's output element (resolved through groups and containers) or the plan
input written from outside.

Reports: `plan.finite_guard.events` (the latest `HISTORY`), `plan.finite_guard.summary()` (per
element: count, first cycle, producer; what `RunResult.held` carries), listeners
(`add_listener`, called in the container's thread), one log warning per element on its first
held value, and `FiniteGuardMonitor`, a module whose sensor outputs a coordination net reads
as an event.

Cost: one step per guarded module per cycle, ~0.35 µs for 8 elements on an idle machine, a
quarter of `np.isfinite(ci).all()` (a builtin `sum` over a memoryview is finite exactly when
every element is, save an overflow, which the slow path then clears; plus one memoryview copy
of the last good values). Plans without guarded modules get no step at all: their cycle is the
same tuple of calls as without the guard. To switch the guard off for one module, set
`module.finite_controller_inputs = False` on the instance before compiling.
"""

from __future__ import annotations

import logging
import math
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from mcaframe.module import Module

if TYPE_CHECKING:
    from mcaframe.plan import Plan

log = logging.getLogger("mcaframe.plan")
HISTORY = 1000  # events kept in FiniteGuard.events


@dataclass(frozen=True)
class HeldValue:
    """One non-finite value the guard kept from a guarded module's controller input."""

    module: str  # the guarded module's path
    element: str  # its controller input element
    value: float  # what arrived (nan, inf or -inf)
    held: float  # what the module got instead: the element's last finite value
    producer: str  # "path.vector.element" of the producing output, or where it was written
    producer_module: str | None  # the producing module's path; None: written from outside
    cycle: int  # the partition's cycle count
    time: float  # the partition's time.now
    count: int  # values held for this element so far, this one included

    def __str__(self) -> str:
        return (f"'{self.module}.ci.{self.element}' received {self.value} from {self.producer} "
                f"at cycle {self.cycle}: holding its last finite value {self.held:g}")


class _InputGuard:
    """The guard of one module's controller inputs: the per-cycle step and its slow path."""

    def __init__(self, owner: FiniteGuard, plan: Plan, module: Module,
                 producers: list[tuple[str, str | None]]):
        start = plan.offsets[id(module)]["ci"]
        width = len(module.element_names("ci"))
        self.owner = owner
        self.module = module
        self.path = module.path
        self.elements = module.element_names("ci")
        self.producers = producers
        self.values = plan.buffer[start:start + width]  # writable, unlike a driven input
        self.last = memoryview(bytearray(8 * width)).cast("d")  # last finite values
        self.counts = [0] * width
        self.first: list[HeldValue | None] = [None] * width
        self.step = self._make_step()

    def _make_step(self) -> Callable[[], None]:
        view = self.values.data  # a memoryview of the buffer slice
        last_view = self.last
        hold = self._hold

        def guard_step() -> None:
            total = sum(view)
            if total - total == 0.0:  # every element finite (nan and inf never pass this)
                last_view[:] = view
                return
            hold()

        return guard_step

    def _hold(self) -> None:
        values, last = self.values, self.last
        time = self.module.time
        for k in range(len(values)):
            value = float(values[k])
            if math.isfinite(value):
                last[k] = value
                continue
            values[k] = last[k]
            self.counts[k] += 1
            producer, producer_module = self.producers[k]
            event = HeldValue(self.path, self.elements[k], value, last[k], producer,
                              producer_module, int(time.cycle), float(time.now), self.counts[k])
            if self.first[k] is None:
                self.first[k] = event
                log.warning("finite guard: %s (further values of this element are counted, "
                            "not logged)", event)
            self.owner._record(event)

    def reset(self) -> None:
        for k in range(len(self.last)):
            self.last[k] = 0.0
        self.counts = [0] * len(self.values)
        self.first = [None] * len(self.values)


class FiniteGuard:
    """The plan's guard over every module that declares `finite_controller_inputs`."""

    def __init__(self, plan: Plan):
        self.events: deque[HeldValue] = deque(maxlen=HISTORY)
        self.total = 0
        self._listeners: list[Callable[[HeldValue], None]] = []
        self._lock = threading.Lock()  # containers run on their own threads
        self._guards: dict[int, _InputGuard] = {}
        if not plan.bound:
            return
        guarded = [(index, node) for index, node in enumerate(plan.nodes)
                   if not node.is_group and getattr(node, "finite_controller_inputs", False)
                   and node.element_names("ci")]
        if guarded:
            writers = _Writers(plan)
            for index, node in guarded:
                self._guards[index] = _InputGuard(self, plan, node, writers.of_inputs(node))
        for leaf in plan.leaves:
            if isinstance(leaf, FiniteGuardMonitor):
                leaf.bind(self)

    @property
    def guarded(self) -> list[str]:
        """Paths of the modules whose controller inputs are checked."""
        return [guard.path for guard in self._guards.values()]

    def step_for(self, node_index: int) -> Callable[[], None] | None:
        """The per-cycle step of the plan node at `node_index`, None if it is not guarded."""
        guard = self._guards.get(node_index)
        return guard.step if guard is not None else None

    def add_listener(self, listener: Callable[[HeldValue], None]) -> None:
        """Call `listener(event)` for every held value (in the guarded module's container)."""
        self._listeners.append(listener)

    def remove_listener(self, listener: Callable[[HeldValue], None]) -> None:
        if listener in self._listeners:
            self._listeners.remove(listener)

    def summary(self) -> list[dict]:
        """Per guarded element that held a value: module, element, count, first cycle, first
        value and producer (JSON-able)."""
        rows = []
        for guard in self._guards.values():
            for k, first in enumerate(guard.first):
                if first is None:
                    continue
                rows.append({"module": guard.path, "element": guard.elements[k],
                             "count": guard.counts[k], "first_cycle": first.cycle,
                             "first_time": first.time, "value": repr(first.value),
                             "producer": first.producer})
        return rows

    def reset(self) -> None:
        with self._lock:
            self.events.clear()
            self.total = 0
        for guard in self._guards.values():
            guard.reset()

    def _record(self, event: HeldValue) -> None:
        with self._lock:
            self.total += 1
            self.events.append(event)
        for listener in list(self._listeners):
            try:
                listener(event)
            except Exception:  # noqa: BLE001 - a listener must not take the control pass down
                log.exception("finite guard listener %r failed", listener)


class FiniteGuardMonitor(Module):
    """The guard as sensor outputs, for a coordination net or a supervisor: `held` is the number
    of values held since this module's previous cycle (a rising edge is an event), `held_total`
    the count since start (or reset)."""

    sensor_outputs = ("held", "held_total")

    def __init__(self, name: str = "finite_guard"):
        super().__init__(name)
        self._guard: FiniteGuard | None = None
        self._seen = 0

    def bind(self, guard: FiniteGuard) -> None:
        """Called by the plan with its guard."""
        self._guard = guard

    def reset(self) -> None:
        self._seen = 0

    def sense(self) -> None:
        if self._guard is None:
            return
        total = self._guard.total
        self.so[0] = total - self._seen
        self.so[1] = total
        self._seen = total


class _Writers:
    """Who writes each slot of the plan buffer, in words (computed once, at compile time)."""

    def __init__(self, plan: Plan):
        self.plan = plan
        self.source = {link.dst: link.src for link in plan.links}
        self.group_slots = {slot for node in plan.nodes if node.is_group
                            for vector, offset in plan.offsets[id(node)].items()
                            for slot in range(offset, offset + len(node.element_names(vector)))}

    def of_inputs(self, module: Module) -> list[tuple[str, str | None]]:
        """Per controller input element of `module`: its writer described, and the producing
        module's path (None for an input written from outside the plan)."""
        plan = self.plan
        start = plan.offsets[id(module)]["ci"]
        result: list[tuple[str, str | None]] = []
        for k in range(len(module.element_names("ci"))):
            src = self.source.get(start + k)
            if src is None:
                result.append(("outside the plan (an input no edge drives)", None))
            elif src in self.group_slots:
                result.append((f"outside the plan (plan input {plan.describe_slot(src)})",
                               None))
            else:
                description = plan.describe_slot(src)
                result.append((description, description.rsplit(".", 2)[0]))
        return result
