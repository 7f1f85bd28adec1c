"""The execution level of the Table 2 world: each subsystem's task interface, which works on a
task of random length while its group is active, and a monitor that checks the gating.

The planning level is the task file (``nets/tasks/table2.toml``) and the coordination level
the net the planner compiles from it; the task runner activates a subsystem's group when one
of its subtasks starts and writes the ``work`` request into its `WorkInterface`, which says
when the task is done.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mcaframe import Module, Parameter
from mcaframe.groups.moved_modules import removed_names
from mcaframe.task.catalogue import Catalogue
from mcaframe.task.interface import TaskInterface

__removed__ = removed_names(__name__)  # old logs name the stand-in planner and executor

FAIL_INVERTED_RANGE = 1
"""Failure code: the request's ``longest`` is below its ``shortest``."""


class WorkInterface(TaskInterface):
    """A subsystem's task interface for ``work``: a task of random length, worked on only while
    the group is active (its control pass runs only then), reported done when finished.

    Every control pass counts a tick (``ticks``, what the monitor checks). Built without a
    catalogue (as `mcaframe replay` rebuilds it from a log) it uses the Table 2 catalogue; A, B
    and C have the same ports, so ``subsystem`` only names it."""

    seed = Parameter(1, range=(0, 2**31 - 1), doc="task length generator seed")

    def __init__(self, name: str, catalogue: Catalogue | None = None, subsystem: str = "a",
                 **parameters):
        if catalogue is None:
            from mcaframe.groups.scenarios.table2.catalogue import catalogue as table2
            catalogue = table2()
        super().__init__(name, catalogue, subsystem,
                         controller_outputs=("ticks", "progress", "tasks_done", "task_length"),
                         **parameters)

    def reset(self) -> None:
        super().reset()
        self.rng = np.random.default_rng(self.seed)
        self.length = 0.0
        self.elapsed = 0.0
        self.ticks = 0
        self.completed = 0
        self.lengths: list[float] = []

    def begin(self, action: str, parameters: dict[str, object]) -> None:
        shortest = float(parameters["shortest"])  # type: ignore[arg-type]
        longest = float(parameters["longest"])  # type: ignore[arg-type]
        self.elapsed = 0.0
        if longest < shortest:
            self.length = 0.0
            self.fail(FAIL_INVERTED_RANGE)
            return
        self.length = float(self.rng.uniform(shortest, longest))
        self.lengths.append(self.length)

    def control(self) -> None:
        self.ticks += 1
        super().control()
        if self.running:
            self.elapsed += self.time.dt
            if self.elapsed >= self.length:
                self.completed += 1
                self.succeed()
        progress = min(self.elapsed / self.length, 1.0) if self.length > 0 else 1.0
        self.co[:] = (self.ticks, progress if self.running else 0.0, self.completed,
                      self.length)


class ActivityMonitor(Module):
    """Checks, cycle by cycle, that a group's control pass ran exactly when it was active.

    Inputs per group: its tick counter and its gate flag (the runner's ``<X>_active``, the
    net's ``X.active`` place), both over co -> si edges, which act a cycle later: this
    module's sense in cycle n sees the ticks as they were at the end of cycle n-1 and the flag
    the runner set in cycle n-1's sense (after its firings). The gates of cycle n-1 were set
    from the flag of cycle n-2, the one this module saw in cycle n-1, so that is what a tick
    of cycle n-1 is judged against: a group that ticked while not active is a violation; a
    group that did not tick while active means the activation came later than the next cycle
    boundary.
    """

    def __init__(self, name: str, groups: Sequence[str], **parameters):
        self.group_names = tuple(groups)
        inputs = tuple(f"ticks_{g}" for g in self.group_names)
        inputs += tuple(f"active_{g}" for g in self.group_names)
        outputs = ("violations", "late_activations", "judged_cycles")
        super().__init__(name, sensor_inputs=inputs, sensor_outputs=outputs, **parameters)
        self.reset()

    def reset(self) -> None:
        n = len(self.group_names)
        self.governing: np.ndarray | None = None  # the flags seen in the previous cycle
        self.last_ticks = np.zeros(n)
        self.violations = 0
        self.late = 0
        self.judged = 0
        self.events: list[tuple[int, str, str]] = []

    def sense(self) -> None:
        n = len(self.group_names)
        si = self.si
        ticks = si[:n].copy()
        flags = si[n:2 * n].copy()
        if self.governing is not None:
            active = self.governing > 0.5
            ran = ticks > self.last_ticks
            for k, group in enumerate(self.group_names):
                if ran[k] and not active[k]:
                    self.violations += 1
                    self.events.append((self.time.cycle - 1, group, "ran while not active"))
                if active[k] and not ran[k]:
                    self.late += 1
                    self.events.append((self.time.cycle - 1, group, "active but idle"))
            self.judged += 1
        self.governing = flags
        self.last_ticks = ticks
        self.so[:] = (self.violations, self.late, self.judged)
