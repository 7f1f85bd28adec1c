"""What a container does when a cycle ends after its deadline (the next slot's start).

A policy is a small immutable description; `policy.scheduler(grid)` makes the per-container
state that decides, after each cycle, which grid slot runs next. Overruns are never silent:
every policy reports them (the executor prints a throttled warning and counts them).

- SkipToNextSlot (default, like ros2_control): drop the slots that are already past and wake
  on the next future one; the modules see missed > 0 and the true dt.
- CatchUp(max_late): run past slots immediately, back to back, but at most `max_late` of them;
  older ones are dropped (and counted as missed). For integrators that want every step.
- Escalate(overruns, window, action): skip-to-next scheduling, and when `overruns` cycles
  within the last `window` slots overran, either stop the whole run or call the safe_state()
  hooks of the container's groups (once per escalation; the count then starts over).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from mcaframe.executor.clock import Grid
from mcaframe.executor.errors import ExecutorError


@dataclass(frozen=True)
class Decision:
    """After a cycle at `slot`: the next slot, how many slots were dropped, what went wrong."""

    next_slot: int
    missed: int
    overrun: bool
    late_by_ns: int
    escalate: str | None = None  # None, "stop" or "safe_state"


class _Scheduler:
    def __init__(self, grid: Grid):
        self.grid = grid

    def after_cycle(self, slot: int, end_ns: int) -> Decision:
        raise NotImplementedError

    def _late_by(self, slot: int, end_ns: int) -> int:
        return end_ns - self.grid.time(slot + 1)


class _SkipScheduler(_Scheduler):
    def after_cycle(self, slot: int, end_ns: int) -> Decision:
        late = self._late_by(slot, end_ns)
        if late <= 0:
            return Decision(slot + 1, 0, False, 0)
        nxt = self.grid.first_slot_at_or_after(end_ns)
        return Decision(nxt, nxt - slot - 1, True, late)


class _CatchUpScheduler(_Scheduler):
    def __init__(self, grid: Grid, max_late: int):
        super().__init__(grid)
        self.max_late = max_late

    def after_cycle(self, slot: int, end_ns: int) -> Decision:
        late = self._late_by(slot, end_ns)
        first_future = self.grid.first_slot_at_or_after(end_ns)
        past = first_future - slot - 1  # slots whose start is already behind us
        if past <= self.max_late:
            return Decision(slot + 1, 0, late > 0, max(late, 0))
        nxt = first_future - self.max_late
        return Decision(nxt, nxt - slot - 1, late > 0, max(late, 0))


class _EscalateScheduler(_SkipScheduler):
    def __init__(self, grid: Grid, overruns: int, window: int, action: str):
        super().__init__(grid)
        self.limit = overruns
        self.window = window
        self.action = action
        self._recent: deque[int] = deque()

    def after_cycle(self, slot: int, end_ns: int) -> Decision:
        decision = super().after_cycle(slot, end_ns)
        if not decision.overrun:
            return decision
        self._recent.append(slot)
        while self._recent and self._recent[0] <= slot - self.window:
            self._recent.popleft()
        if len(self._recent) < self.limit:
            return decision
        self._recent.clear()
        return Decision(decision.next_slot, decision.missed, True, decision.late_by_ns,
                        escalate=self.action)


@dataclass(frozen=True)
class SkipToNextSlot:
    """Drop past slots, wake on the next future one (default)."""

    warn_interval_s: float = 1.0

    def scheduler(self, grid: Grid) -> _Scheduler:
        return _SkipScheduler(grid)

    def describe(self) -> str:
        return "skip to next slot"


@dataclass(frozen=True)
class CatchUp:
    """Run up to `max_late` past slots back to back, drop older ones."""

    max_late: int = 3
    warn_interval_s: float = 1.0

    def __post_init__(self):
        if self.max_late < 0:
            raise ExecutorError(f"CatchUp.max_late must be >= 0, got {self.max_late}")

    def scheduler(self, grid: Grid) -> _Scheduler:
        return _CatchUpScheduler(grid, self.max_late)

    def describe(self) -> str:
        return f"catch up (at most {self.max_late} late cycles)"


@dataclass(frozen=True)
class Escalate:
    """After `overruns` overruns within `window` slots: action 'stop' or 'safe_state'."""

    overruns: int = 5
    window: int = 100
    action: str = "stop"
    warn_interval_s: float = 1.0

    def __post_init__(self):
        if self.action not in ("stop", "safe_state"):
            raise ExecutorError(
                f"Escalate.action must be 'stop' or 'safe_state', got {self.action!r}")
        if self.overruns < 1 or self.window < 1:
            raise ExecutorError(
                f"Escalate needs overruns >= 1 and window >= 1, got {self.overruns}, "
                f"{self.window}")

    def scheduler(self, grid: Grid) -> _Scheduler:
        return _EscalateScheduler(grid, self.overruns, self.window, self.action)

    def describe(self) -> str:
        return f"escalate ({self.action} after {self.overruns} overruns in {self.window} slots)"


OverrunPolicy = SkipToNextSlot | CatchUp | Escalate
