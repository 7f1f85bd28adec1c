"""Generic task-level modules of the Table 2 scenario: subsystems that execute tasks of random
length, a planner that hands out new tasks, and a monitor that checks the gating.

They stand for the paper's three levels in their simplest form: the planner (planning level)
asks for new tasks through the net's start events, the coordination net (coordination level)
activates the subsystems, and each subsystem's `TaskExecutor` (execution level) works only
while its group is active and says when it is done.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mcaframe import Module, Parameter


class TaskExecutor(Module):
    """Works on one task of random length while its group is active, then reports done.

    `control()` runs only while the coordination net has the group active; every call counts a
    tick (what the monitor checks). Being gated off ends the task and lowers `done`, so the next
    task's `done` is a fresh rising edge (the event the net waits for).
    """

    controller_outputs = ("done", "ticks", "progress", "tasks_done", "task_length")

    min_length = Parameter(0.2, range=(0.0, 60.0), doc="shortest task (s)")
    max_length = Parameter(1.5, range=(0.0, 60.0), doc="longest task (s)")
    seed = Parameter(1, range=(0, 2**31 - 1), doc="task length generator seed")

    def __init__(self, name: str, **parameters):
        super().__init__(name, **parameters)
        self.lengths: list[float] = []
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        self.length = 0.0
        self.elapsed = 0.0
        self.working = False
        self.finished = False
        self.ticks = 0
        self.completed = 0
        self.lengths = []

    def control(self) -> None:
        self.ticks += 1
        if not self.working and not self.finished:
            self.length = float(self.rng.uniform(self.min_length, self.max_length))
            self.lengths.append(self.length)
            self.elapsed = 0.0
            self.working = True
        if self.working:
            self.elapsed += self.time.dt
            if self.elapsed >= self.length:
                self.working = False
                self.finished = True
                self.completed += 1
        progress = min(self.elapsed / self.length, 1.0) if self.length > 0 else 1.0
        self.co[:] = (1.0 if self.finished else 0.0, self.ticks, progress, self.completed,
                      self.length)

    def on_deactivate(self) -> None:
        self.working = False
        self.finished = False
        self.co[self.CO.done] = 0.0
        self.co[self.CO.progress] = 0.0


class TaskPlanner(Module):
    """Planning level: when every subsystem is ready, asks for one of the start events.

    The choice is random but fair: the start events are drawn from a shuffled bag that is
    refilled when empty, so every start transition is requested within one round of draws.
    Each request is a one-cycle pulse (the rising edge the net reacts to), sent after an idle
    time drawn from [0, max_idle] s.
    """

    max_idle = Parameter(0.3, range=(0.0, 10.0), doc="longest pause before a new request (s)")
    seed = Parameter(1, range=(0, 2**31 - 1), doc="choice and idle time generator seed")

    def __init__(self, name: str, events: Sequence[str], ready: Sequence[str], **parameters):
        self.events = tuple(events)
        super().__init__(name, controller_inputs=tuple(ready), controller_outputs=self.events,
                         **parameters)
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        self.bag: list[int] = []
        self.idle = None
        self.requests: list[str] = []

    def control(self) -> None:
        self.co[:] = 0.0
        if not bool(np.all(self.ci > 0.5)):
            self.idle = None
            return
        if self.idle is None:
            self.idle = float(self.rng.uniform(0.0, self.max_idle))
        self.idle -= self.time.dt
        if self.idle > 0.0:
            return
        if not self.bag:
            self.bag = [int(k) for k in self.rng.permutation(len(self.events))]
        choice = self.bag.pop()
        self.co[choice] = 1.0
        self.requests.append(self.events[choice])
        self.idle = None


class ActivityMonitor(Module):
    """Checks, cycle by cycle, that a group's control pass ran exactly when its net said so.

    Alignment (one container): this module's sense in cycle n sees the marking after cycle n's
    firings (sensor edge from the net) and the tick counters as they were at the end of cycle
    n-1 (a co -> si edge acts a cycle later). The gates of cycle n-1 were set from the marking
    after cycle n-2, so that is the marking a tick of cycle n-1 is judged against: a group that
    ticked while its ready place was marked is a violation; a group that did not tick while its
    active place was marked means the activation came later than the next cycle boundary.
    """

    def __init__(self, name: str, groups: Sequence[str], **parameters):
        self.group_names = tuple(groups)
        inputs = tuple(f"ticks_{g}" for g in self.group_names)
        inputs += tuple(f"active_{g}" for g in self.group_names)
        inputs += tuple(f"ready_{g}" for g in self.group_names)
        outputs = ("violations", "late_activations", "judged_cycles")
        super().__init__(name, sensor_inputs=inputs, sensor_outputs=outputs, **parameters)
        self.reset()

    def reset(self) -> None:
        n = len(self.group_names)
        self.history: list[np.ndarray] = []  # markings after cycles n-1 and n-2
        self.last_ticks = np.zeros(n)
        self.violations = 0
        self.late = 0
        self.judged = 0
        self.events: list[tuple[int, str, str]] = []

    def sense(self) -> None:
        n = len(self.group_names)
        si = self.si
        ticks = si[:n].copy()
        marking = si[n:3 * n].copy()
        if len(self.history) == 2:
            governing = self.history[0]
            ran = ticks > self.last_ticks
            active, ready = governing[:n] > 0.5, governing[n:] > 0.5
            for k, group in enumerate(self.group_names):
                if ran[k] and ready[k]:
                    self.violations += 1
                    self.events.append((self.time.cycle - 1, group, "ran while ready"))
                if active[k] and not ran[k]:
                    self.late += 1
                    self.events.append((self.time.cycle - 1, group, "active but idle"))
            self.judged += 1
        self.history = [*self.history[-1:], marking]
        self.last_ticks = ticks
        self.so[:] = (self.violations, self.late, self.judged)
