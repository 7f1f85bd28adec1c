"""The absolute grid never drifts, and modules see grid time, true dt and missed counts."""

from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mcaframe import Group, Module
from mcaframe.executor import Executor, ExecutorError, Grid, RealClock, SimClock


class TimeLog(Module):
    """Records what the executor told it about time, every cycle."""

    sensor_outputs = ("now",)

    def __init__(self, name, clock=None, work_s=None):
        super().__init__(name)
        self.seen = []
        self.clock = clock
        self.work_s = work_s or {}

    def sense(self):
        t = self.time
        self.seen.append((t.now, t.dt, t.missed, t.cycle))
        self.so[0] = t.now
        if self.time.cycle in self.work_s:
            self.clock.sleep(self.work_s[self.time.cycle])


def one_container(module, rate, **kwargs):
    root = Group("robot")
    root.add(module)
    return Executor(root.compile(), rate, log=lambda line: None, **kwargs)


def test_30hz_grid_is_exact_after_many_cycles():
    grid = Grid(30.0, t0_ns=7)
    assert grid.period == Fraction(100_000_000, 3)
    assert grid.time(3000) == 7 + 100 * 1_000_000_000  # 100 s exactly: no accumulated error
    assert grid.time(1) == 7 + 33_333_333
    assert grid.time(2) == 7 + 66_666_666
    assert grid.time(3) == 7 + 100_000_000


@given(rate=st.sampled_from([1.0, 30.0, 100.0, 333.3, 1000.0, 4096.0]),
       t=st.integers(min_value=-10, max_value=10**12))
def test_first_slot_at_or_after(rate, t):
    grid = Grid(rate, t0_ns=5)
    k = grid.first_slot_at_or_after(t)
    assert grid.time(k) >= t
    assert k == 0 or grid.time(k - 1) < t


def test_grid_rejects_non_positive_rate():
    with pytest.raises(ExecutorError, match="rate must be > 0"):
        Grid(0.0)


def test_executor_grid_without_drift_despite_work():
    """30 Hz for 100 s with work in some cycles (below the period): every wake is on the grid."""
    clock = SimClock()
    work = {k: 0.03 for k in range(0, 3000, 7)}  # 30 ms of 33.3 ms, every 7th cycle
    log = TimeLog("log", clock, work)
    executor = one_container(log, 30.0, clock=clock)
    result = executor.run(duration=100.0)
    assert result.reason == "end" and result.exit_code == 0
    assert len(log.seen) == 3000
    for k, (now, _dt, missed, cycle) in enumerate(log.seen):
        assert now == ((k * 1_000_000_000) // 30) / 1e9
        assert missed == 0
        assert cycle == k
    assert log.seen[-1][0] == 99_966_666_666 / 1e9
    assert log.seen[0][1] == 33_333_333 / 1e9  # first dt: the nominal period
    assert {round(dt * 1e9) for _, dt, _, _ in log.seen[1:]} == {33_333_333, 33_333_334}


def test_late_cycle_does_not_shift_the_following_slots():
    """An overrun at 100 Hz (25 ms of work in cycle 3): the next wake is the next grid slot."""
    clock = SimClock()
    log = TimeLog("log", clock, {3: 0.025})
    one_container(log, 100.0, clock=clock).run(cycles=10)
    nows = [round(now * 1000, 6) for now, *_ in log.seen]
    assert nows == [0, 10, 20, 30, 60, 70, 80, 90]
    dt_missed = [(round(dt * 1000, 6), missed) for _, dt, missed, _ in log.seen]
    assert dt_missed[4] == (30.0, 2)  # true dt and the two dropped slots
    assert dt_missed[5] == (10.0, 0)


def test_cycles_counts_slots_of_the_fastest_container():
    root = Group("robot")
    fast = root.add(Group("fast", container="fast"))
    fast.add(TimeLog("a"))
    slow = root.add(Group("slow", container="slow"))
    slow.add(TimeLog("b"))
    executor = Executor(root.compile(), {"fast": 1000, "slow": 100}, log=lambda line: None)
    executor.run(cycles=250)
    assert executor.stats()["containers"]["fast"]["cycles"] == 250
    assert executor.stats()["containers"]["slow"]["cycles"] == 25


def test_rates_must_name_every_container():
    root = Group("robot")
    root.add(TimeLog("a"))
    with pytest.raises(ExecutorError, match=r"missing \['main'\]"):
        Executor(root.compile(), {"fast": 1000.0})
    with pytest.raises(ExecutorError, match=r"unknown \['fast'\]"):
        Executor(root.compile(), {"main": 10.0, "fast": 1000.0})


def test_run_twice_is_refused():
    executor = one_container(TimeLog("a"), 10.0)
    executor.run(cycles=1)
    with pytest.raises(ExecutorError, match="runs once"):
        executor.run(cycles=1)


def test_sim_clock_is_bit_for_bit_repeatable():
    def run_once():
        clock = SimClock(cost_ns=lambda name, k: (k * 7919) % 1_300_000,
                         wake_jitter_ns=lambda name, k: (k * 104729) % 50_000)
        log = TimeLog("log")
        executor = one_container(log, 1000.0, clock=clock)
        executor.run(cycles=2000)
        return log.seen, executor.stats()["containers"]

    assert run_once() == run_once()


def test_real_clock_never_wakes_before_the_deadline():
    clock = RealClock()
    for _ in range(20):
        deadline = clock.now_ns() + 200_000
        assert clock.sleep_until(deadline) >= deadline
    spinning = RealClock(spin_margin_s=0.0001)
    deadline = spinning.now_ns() + 300_000
    assert spinning.sleep_until(deadline) >= deadline
