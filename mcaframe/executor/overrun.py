"""What a container does when a cycle ends after its deadline (the next slot's start).

A policy is a small immutable description; `policy.scheduler(grid)` makes the per-container
state that decides, after each cycle, which grid slot runs next. Overruns are never silent:
every policy reports them (the executor prints a throttled warning and counts them).

- SkipToNextSlot (default, like ros2_control): drop the slots that are already past and wake
  on the next future one; the modules see missed > 0 and the true dt.
- CatchUp(max_late): run past slots immediately, back to back, but at most `max_late` of them;
  older ones are dropped (and counted as missed). For integrators that want every step.
- Escalate(overruns, window, action): skip-to-next scheduling, and when `overruns` of the
  container's last `window` cycles overran, call the safe_state() hooks of the container's
  modules and groups (a CAN driver sends DISABLE) and either stop the whole run ("stop": the
  other containers' hooks follow once they have stopped) or go on ("safe_state": once per
  escalation; the count then starts over). Either way the run ends as failed (exit code 1).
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
        self._cycles = 0
        self._recent: deque[int] = deque()  # cycle numbers of the recent overruns

    def after_cycle(self, slot: int, end_ns: int) -> Decision:
        decision = super().after_cycle(slot, end_ns)
        cycle = self._cycles
        self._cycles += 1
        if not decision.overrun:
            return decision
        # the window counts executed cycles, not grid slots: a loop so slow that each cycle
        # spans many slots must escalate too (in slots, 5 overruns of 50 ms at 1 kHz never
        # fall within 100 of them)
        self._recent.append(cycle)
        while self._recent and self._recent[0] <= cycle - self.window:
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

    def __post_init__(self) -> None:
        if self.max_late < 0:
            raise ExecutorError(f"CatchUp.max_late must be >= 0, got {self.max_late}")

    def scheduler(self, grid: Grid) -> _Scheduler:
        return _CatchUpScheduler(grid, self.max_late)

    def describe(self) -> str:
        return f"catch up (at most {self.max_late} late cycles)"


@dataclass(frozen=True)
class Escalate:
    """After `overruns` overruns within the last `window` cycles: safe_state(), then action
    'stop' (end the run) or 'safe_state' (go on); the run fails either way."""

    overruns: int = 5
    window: int = 100
    action: str = "stop"
    warn_interval_s: float = 1.0

    def __post_init__(self) -> None:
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
        return (f"escalate ({self.action} after {self.overruns} overruns in {self.window} "
                "cycles)")


OverrunPolicy = SkipToNextSlot | CatchUp | Escalate


POLICY_SYNTAX = ("skip | catch-up[:MAX_LATE] | escalate[:OVERRUNS/WINDOW][:stop|:safe-state], "
                 "for every container or NAME=POLICY,NAME=POLICY per container")


def parse_policy(text: str) -> OverrunPolicy:
    """One policy from its command-line form: `skip`, `catch-up` (3 late cycles) or
    `catch-up:N`, `escalate` (stop after 5 overruns in 100 slots), `escalate:5/100`,
    `escalate:5/100:safe-state` (safe_state() and go on, the run still fails)."""
    kind, _, rest = text.strip().partition(":")
    where = f"overrun policy {text!r}"
    if kind == "skip" and not rest:
        return SkipToNextSlot()
    if kind == "catch-up":
        if not rest:
            return CatchUp()
        return CatchUp(max_late=_count(rest, "MAX_LATE", where, minimum=0))
    if kind == "escalate":
        counts, _, action = rest.partition(":")
        overruns, window = Escalate.overruns, Escalate.window
        if counts:
            first, slash, second = counts.partition("/")
            if not slash:
                raise ExecutorError(f"{where}: give OVERRUNS/WINDOW, e.g. escalate:5/100")
            overruns = _count(first, "OVERRUNS", where, minimum=1)
            window = _count(second, "WINDOW", where, minimum=1)
        actions = {"": "stop", "stop": "stop", "safe-state": "safe_state"}
        if action not in actions:
            raise ExecutorError(f"{where}: the action after the counts is 'stop' or "
                                f"'safe-state', not {action!r}")
        return Escalate(overruns=overruns, window=window, action=actions[action])
    raise ExecutorError(f"{where} is not one of: {POLICY_SYNTAX}")


def parse_policies(text: str) -> OverrunPolicy | dict[str, OverrunPolicy]:
    """`POLICY` for every container, or `NAME=POLICY,NAME=POLICY` (the others skip)."""
    if "=" not in text:
        return parse_policy(text)
    policies = {}
    for item in text.split(","):
        name, equals, policy = item.partition("=")
        if not equals or not name.strip():
            raise ExecutorError(f"overrun policy {item!r}: give NAME=POLICY per container")
        policies[name.strip()] = parse_policy(policy)
    return policies


def _count(text: str, what: str, where: str, minimum: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise ExecutorError(f"{where}: {what} {text!r} is not a whole number") from None
    if value < minimum:
        raise ExecutorError(f"{where}: {what} must be >= {minimum}, got {value}")
    return value
