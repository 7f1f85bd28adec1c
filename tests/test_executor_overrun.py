"""Each overrun policy, provoked by a module that sleeps.

The module sleeps through the executor's clock: under the simulated clock `clock.sleep(s)`
advances the container's virtual time by exactly s, so "this cycle took 2.5 ms" is a fact of
the test, not a measurement, and every expected number below is worked out by hand.
"""

import pytest

from mcaframe import Group, Module
from mcaframe.executor import (
    CatchUp,
    Escalate,
    Executor,
    ExecutorError,
    SimClock,
    SkipToNextSlot,
)


class Sleeper(Module):
    """Sleeps `work[cycle]` seconds in the given cycles; records what it was told."""

    sensor_outputs = ("busy",)

    def __init__(self, name, clock, work):
        super().__init__(name)
        self.clock = clock
        self.work = work
        self.seen = []
        self.safe_calls = 0

    def sense(self):
        t = self.time
        self.seen.append((round(t.now * 1e3, 6), round(t.dt * 1e3, 6), t.missed))
        seconds = self.work(t.cycle) if callable(self.work) else self.work.get(t.cycle, 0.0)
        self.clock.sleep(seconds)

    def safe_state(self):
        self.safe_calls += 1


def run(work, policy, cycles=10, rate=1000.0):
    clock = SimClock()
    root = Group("robot")
    sleeper = root.add(Sleeper("sleeper", clock, work))
    lines = []
    executor = Executor(root.compile(), rate, clock=clock, overrun=policy, log=lines.append)
    result = executor.run(cycles=cycles)
    return sleeper, executor.stats()["containers"]["main"], lines, result


def test_skip_to_next_slot_drops_past_slots():
    # cycle 3 starts at 3 ms, ends at 5.5 ms: deadline 4 ms missed by 1.5 ms; slots 4 and 5
    # are past, so the next wake is slot 6 (6 ms) with missed=2 and dt=3 ms.
    sleeper, stats, lines, _ = run({3: 0.0025}, SkipToNextSlot())
    assert sleeper.seen == [(0, 1, 0), (1, 1, 0), (2, 1, 0), (3, 1, 0), (6, 3, 2), (7, 1, 0),
                            (8, 1, 0), (9, 1, 0)]
    assert stats["overruns"] == 1 and stats["missed"] == 2 and stats["cycles"] == 8
    warnings = [line for line in lines if "overran" in line]
    assert len(warnings) == 1
    assert "cycle 3 ended 1500.0 us after its deadline" in warnings[0]


def test_skip_warning_is_throttled():
    # every cycle takes 1.5 ms at 1 kHz for 3 s of simulated time: cycles at even slots only,
    # 1500 overruns, one warning per second of clock time (ends at 1.5, 1001.5, 2001.5 ms).
    sleeper, stats, lines, _ = run(lambda k: 0.0015, SkipToNextSlot(warn_interval_s=1.0),
                                   cycles=3000)
    assert stats["cycles"] == 1500 and stats["overruns"] == 1500 and stats["missed"] == 1500
    warnings = [line for line in lines if "overran" in line]
    assert len(warnings) == 3
    assert warnings[0].startswith("warning: container 'main' overran: cycle 0 ended 500.0 us")
    assert "1001 overrun(s) in total" in warnings[2]
    assert "500 overrun(s), 500 missed slot(s) since the last warning" in warnings[1]


def test_catch_up_runs_past_slots_back_to_back():
    # cycle 3 ends at 5.5 ms: slots 4 and 5 run at once (late), slot 6 on time.
    sleeper, stats, _, _ = run({3: 0.0025}, CatchUp(max_late=3))
    assert sleeper.seen[3:7] == [(3, 1, 0), (5.5, 2.5, 0), (5.5, 0, 0), (6, 0.5, 0)]
    # slot 4 ended at 5.5 ms after its 5 ms deadline: the late cycle overran too
    assert stats["overruns"] == 2 and stats["missed"] == 0 and stats["cycles"] == 10
    assert stats["latency"]["max_us"] == 1500.0


def test_catch_up_is_bounded():
    # max_late=1: of the past slots 4 and 5 only slot 5 runs (late); slot 4 is dropped.
    sleeper, stats, _, _ = run({3: 0.0025}, CatchUp(max_late=1))
    assert sleeper.seen[3:6] == [(3, 1, 0), (5.5, 2.5, 1), (6, 0.5, 0)]
    assert stats["overruns"] == 1 and stats["missed"] == 1 and stats["cycles"] == 9


def test_escalate_stop_ends_the_run():
    # from cycle 5 on every cycle takes 1.5 ms: overruns at cycles 5, 6, 7 -> stop after the
    # third (skip scheduling in between: slots 5, 7, 9).
    work = {k: 0.0015 for k in range(5, 100)}
    sleeper, stats, lines, result = run(work, Escalate(overruns=3, window=10, action="stop"),
                                        cycles=100)
    assert stats["cycles"] == 8 and stats["overruns"] == 3 and stats["escalations"] == 1
    assert result.failed and result.exit_code == 1
    assert "too many overruns" in result.reason
    assert any("triggered at cycle 7: stopping the run" in line for line in lines)


def test_escalate_window_forgets_old_overruns():
    # overruns 20 slots apart never reach 3 within a 10-slot window
    work = {k: 0.0015 for k in range(0, 100, 20)}
    sleeper, stats, _, result = run(work, Escalate(overruns=3, window=10), cycles=100)
    assert stats["overruns"] == 5 and stats["escalations"] == 0 and not result.failed


def test_escalate_safe_state_calls_hooks_and_keeps_running():
    work = {k: 0.0015 for k in range(5, 100)}
    sleeper, stats, lines, result = run(
        work, Escalate(overruns=3, window=10, action="safe_state"), cycles=40)
    # skip scheduling from slot 5 on: cycles at slots 5, 7, ..., 39 -> 18 overruns, every third
    # escalates (count starts over after each): 6 escalations, 6 safe_state calls.
    assert stats["overruns"] == 18 and stats["escalations"] == 6
    assert sleeper.safe_calls == 6
    assert not result.failed and result.reason == "end"
    assert any("safe_state() called on robot/sleeper" in line for line in lines)


def test_policy_arguments_are_checked():
    with pytest.raises(ExecutorError, match="action must be"):
        Escalate(action="panic")
    with pytest.raises(ExecutorError, match="max_late"):
        CatchUp(max_late=-1)
