"""Budgets of one net analysis: states, memory and wall time, so a big net cannot take the machine.

The memory budget is checked against an estimate the explorers keep as they go (bytes of every
stored marking, its index entry and bookkeeping, and of every edge, plus what the analysis after
exploration needs per state and per edge), so checking it costs an addition, not a measurement.
Meeting a budget ends exploration with a partial graph that names the budget
(`ReachabilityGraph.stopped_by`); nothing is raised.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass

from mcaframe.petri.errors import BudgetError

DEFAULT_MAX_STATES = 10_000_000
DEFAULT_MAX_MEMORY = 2 << 30
"""2 GiB, or half the memory available when the analysis starts if that is less."""
DEFAULT_TIMEOUT = 300.0

STATES, MEMORY, TIME = "states", "memory", "time"

STATE_OVERHEAD = 240
"""Bytes per stored marking besides the marking object itself: its dict entry, the state, parent
and label list slots, their int objects, the BFS queue slot, and the per-state arrays of the
analysis (out-degree, strongly connected components)."""

EDGE_BYTES = 48
"""Bytes per edge: source, label and destination as int64, and as much again for the sorted
copies the analysis makes."""

STRUCTURE_CELL_BYTES = 9
"""Bytes per (place, transition) pair the analysis needs besides the graph: dense role masks
of the conflict search and the integer copy of the incidence matrix for the invariants."""


def available_memory() -> int | None:
    """Bytes the kernel says can be allocated without swapping (Linux MemAvailable)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def default_max_memory() -> int:
    available = available_memory()
    return DEFAULT_MAX_MEMORY if available is None else min(DEFAULT_MAX_MEMORY, available // 2)


def format_bytes(n: int) -> str:
    for unit, size in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= size:
            return f"{n / size:.1f} {unit}"
    return f"{n} B"


@dataclass(frozen=True)
class Budget:
    """Limits of one analysis; None means no limit. ``max_memory`` is in bytes, ``timeout`` in
    seconds of wall time."""

    max_states: int | None = DEFAULT_MAX_STATES
    max_memory: int | None = DEFAULT_MAX_MEMORY
    timeout: float | None = DEFAULT_TIMEOUT

    def __post_init__(self):
        for name in ("max_states", "max_memory"):
            value = getattr(self, name)
            if value is not None and (not isinstance(value, int) or isinstance(value, bool)
                                      or value < 1):
                raise BudgetError(f"{name} must be a positive int or None, got {value!r}")
        t = self.timeout
        if t is not None and (isinstance(t, bool) or not isinstance(t, (int, float))
                              or not math.isfinite(t) or t <= 0):
            raise BudgetError(f"timeout must be a positive finite number of seconds or None, "
                              f"got {t!r}")

    @classmethod
    def make(cls, *, max_states: int | None = DEFAULT_MAX_STATES,
             max_memory: int | str | None = "auto",
             timeout: float | None = DEFAULT_TIMEOUT) -> Budget:
        """A budget; ``max_memory="auto"`` is 2 GiB, or half the available memory if less."""
        if isinstance(max_memory, str):
            if max_memory != "auto":
                raise BudgetError(f"max_memory must be a positive int, 'auto' or None, "
                                  f"got {max_memory!r}")
            max_memory = default_max_memory()
        return cls(max_states, max_memory, timeout)

    def describe(self, which: str) -> str:
        """"memory budget (2.0 GiB)" and the like, for reports."""
        if which == STATES:
            return f"state budget ({self.max_states:,} markings)"
        if which == MEMORY:
            limit = "none" if self.max_memory is None else format_bytes(self.max_memory)
            return f"memory budget ({limit})"
        return f"time budget ({self.timeout:g} s)"

    def as_dict(self) -> dict:
        return {"max_states": self.max_states, "max_memory": self.max_memory,
                "timeout": self.timeout}


class BudgetStop(Exception):
    """Raised inside an explorer when a budget is met; the explorer turns it into a partial
    graph (never seen by users)."""

    def __init__(self, which: str):
        self.which = which


class Meter:
    """The running totals an explorer checks against its budget.

    Explorers keep ``states``/``edges`` counts themselves and call `check` at each new state
    and after each expanded state; `check` is a few comparisons."""

    __slots__ = ("budget", "max_states", "max_memory", "clock", "deadline", "bytes",
                 "edge_bytes")

    def __init__(self, budget: Budget, began: float | None = None, *, structure_cells: int = 0,
                 clock: Callable[[], float] = time.perf_counter):
        self.budget = budget
        self.max_states = budget.max_states or math.inf
        self.max_memory = budget.max_memory or math.inf
        self.clock = clock
        start = clock() if began is None else began
        self.deadline = start + budget.timeout if budget.timeout else math.inf
        self.bytes = structure_cells * STRUCTURE_CELL_BYTES
        self.edge_bytes = EDGE_BYTES

    def check(self, n_states: int, n_edges: int, transient: int = 0) -> None:
        """Raise BudgetStop when ``n_states`` markings, ``n_edges`` edges and ``transient``
        bytes of working arrays about to be made would exceed a budget, or time is up."""
        if n_states > self.max_states:
            raise BudgetStop(STATES)
        if self.bytes + n_edges * self.edge_bytes + transient > self.max_memory:
            raise BudgetStop(MEMORY)
        if self.clock() > self.deadline:
            raise BudgetStop(TIME)

    def used(self, n_edges: int) -> int:
        """Estimated bytes of the stored graph and its analysis."""
        return self.bytes + n_edges * self.edge_bytes
