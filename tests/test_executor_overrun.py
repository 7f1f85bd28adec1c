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
from mcaframe.executor.overrun import parse_policies, parse_policy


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
    # the robot is brought to its safe state before the run stops, and the report says so
    assert sleeper.safe_calls == 1
    assert result.escalations == [
        "container 'main': escalate (stop after 3 overruns in 10 cycles) triggered at cycle 7: "
        "safe_state() called on robot/sleeper; stopping the run"]
    assert f"error: {result.escalations[0]}" in lines


def test_escalate_window_forgets_old_overruns():
    # overruns 20 cycles apart never reach 3 within a 10-cycle window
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
    # the run went on to its end, but a run that needed its safe state is not a success
    assert result.reason == "end" and result.failed and result.exit_code == 1
    assert len(result.escalations) == 6
    assert all("safe_state() called on robot/sleeper; the run goes on" in line
               for line in result.escalations)


def test_policy_arguments_are_checked():
    with pytest.raises(ExecutorError, match="action must be"):
        Escalate(action="panic")
    with pytest.raises(ExecutorError, match="max_late"):
        CatchUp(max_late=-1)


def test_escalate_stop_brings_every_container_to_its_safe_state():
    # the fast container escalates; the slow one's safe_state() runs once it has stopped,
    # before the stop hooks, and both are reported
    clock = SimClock()
    root = Group("robot")
    fast = root.add(Group("fast", container="fast")).add(
        Sleeper("sleeper", clock, {k: 0.0015 for k in range(2, 100)}))
    slow = root.add(Group("slow", container="slow")).add(Sleeper("sleeper", clock, {}))
    lines = []
    result = Executor(root.compile(), {"fast": 1000.0, "slow": 100.0}, clock=clock,
                      overrun={"fast": Escalate(overruns=2, window=10)},
                      log=lines.append).run(cycles=100)
    assert fast.safe_calls == 1 and slow.safe_calls == 1
    assert result.exit_code == 1 and len(result.escalations) == 1
    assert any(line == "error: after the escalation: safe_state() called on robot/slow/sleeper, "
               "robot/slow (container 'slow')" for line in lines), lines


def test_overloaded_container_is_reported_not_failed_under_skip():
    # a 1 kHz loop whose module takes 50 ms every cycle: it runs at 20 Hz (one cycle per
    # 50 slots), every cycle ends late; skip reports it and exits 0, escalate fails it
    sleeper, stats, lines, result = run(lambda k: 0.05, SkipToNextSlot(), cycles=1000)
    assert stats["cycles"] == 20 and stats["overruns"] == 20 and stats["missed"] == 980
    assert result.exit_code == 0
    (entry,) = result.overloaded
    assert entry["container"] == "main" and entry["overrun_fraction"] == 1.0
    assert entry["missed"] == 980 and round(entry["achieved_rate_hz"], 6) == 20.0
    assert any(line.startswith("warning: container 'main' overloaded: 20 of 20 cycles ended "
                               "after their deadline (100 %), 980 slots missed, 20.0 Hz "
                               "achieved of 1000 Hz") for line in lines)
    _, _, _, failing = run(lambda k: 0.05, parse_policy("escalate"), cycles=1000)
    assert failing.exit_code == 1 and failing.escalations


def test_occasional_overruns_are_not_an_overload():
    # 1 overrun in 100 cycles: under the default threshold of one cycle in ten
    _, stats, lines, result = run({50: 0.0015}, SkipToNextSlot(), cycles=100)
    assert stats["overruns"] == 1 and result.overloaded == []
    assert not any("overloaded" in line for line in lines)


def test_overrun_policies_parse_from_their_command_line_form():
    assert parse_policy("skip") == SkipToNextSlot()
    assert parse_policy("catch-up") == CatchUp(max_late=3)
    assert parse_policy("catch-up:0") == CatchUp(max_late=0)
    assert parse_policy("escalate") == Escalate(overruns=5, window=100, action="stop")
    assert parse_policy("escalate:2/50") == Escalate(overruns=2, window=50, action="stop")
    assert parse_policy("escalate:2/50:safe-state") == Escalate(2, 50, "safe_state")
    assert parse_policies("main=escalate:3/10,coord=catch-up:1") == {
        "main": Escalate(3, 10), "coord": CatchUp(1)}


@pytest.mark.parametrize("text, message", [
    ("panic", "is not one of: skip | catch-up"),
    ("skip:3", "is not one of"),
    ("catch-up:-1", "MAX_LATE must be >= 0, got -1"),
    ("catch-up:x", "MAX_LATE 'x' is not a whole number"),
    ("escalate:5", "give OVERRUNS/WINDOW"),
    ("escalate:0/10", "OVERRUNS must be >= 1"),
    ("escalate:5/100:brake", "'stop' or 'safe-state', not 'brake'"),
    ("main=skip,=skip", "give NAME=POLICY per container"),
])
def test_bad_overrun_policies_are_refused_by_name(text, message):
    with pytest.raises(ExecutorError, match=message) as caught:
        parse_policies(text)
    assert repr(text.split(",")[-1]) in str(caught.value) or text in str(caught.value)
