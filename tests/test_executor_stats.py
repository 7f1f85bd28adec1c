"""Statistics against known injected delays (simulated wake-up jitter and cycle cost)."""

import math
import random
import time

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mcaframe import Group, Module
from mcaframe.executor import VECTOR_FIELDS, Executor, SimClock


class Idle(Module):
    sensor_outputs = ("x",)

    def sense(self):
        self.so[0] += 1.0


class RealSleeper(Module):
    """Really sleeps 2 ms: its measured execution time cannot be below that."""

    sensor_outputs = ("x",)

    def sense(self):
        time.sleep(0.002)


class Empty(Module):
    """Overrides neither sense nor control: the plan has nothing to run for it."""

    sensor_outputs = ("x",)


def shuffled(n, seed):
    values = list(range(n))
    random.Random(seed).shuffle(values)
    return values


def percentile(sorted_values, p):
    """Linear interpolation between closest ranks (numpy's default), written out by hand."""
    position = p / 100 * (len(sorted_values) - 1)
    low = math.floor(position)
    high = min(low + 1, len(sorted_values) - 1)
    return sorted_values[low] + (sorted_values[high] - sorted_values[low]) * (position - low)


def test_latency_and_exec_percentiles_match_injected_delays():
    n = 1000
    jitter_us = shuffled(n, 1)  # cycle k wakes jitter_us[k] us late: 0..999 us once each
    cost_us = shuffled(n, 2)    # cycle k costs 2 * cost_us[k] us: 0..1998 us
    clock = SimClock(cost_ns=lambda name, k: 2000 * cost_us[k],
                     wake_jitter_ns=lambda name, k: 1000 * jitter_us[k])
    root = Group("robot")
    root.add(Idle("idle"))
    executor = Executor(root.compile(), 100.0, clock=clock, log=lambda line: None)
    executor.run(cycles=n)
    stats = executor.stats()["containers"]["main"]
    assert stats["cycles"] == n and stats["overruns"] == 0 and stats["missed"] == 0
    values = list(range(n))
    assert stats["latency"]["p50_us"] == pytest.approx(percentile(values, 50))  # 499.5
    assert stats["latency"]["p99_us"] == pytest.approx(percentile(values, 99))  # 989.01
    assert stats["latency"]["p999_us"] == pytest.approx(percentile(values, 99.9))
    assert stats["latency"]["max_us"] == 999.0
    doubled = [2 * v for v in values]
    assert stats["exec"]["p50_us"] == pytest.approx(percentile(doubled, 50))
    assert stats["exec"]["max_us"] == 1998.0
    # achieved rate: (n - 1) cycles between the first and the last wake-up
    first_wake = jitter_us[0] * 1000
    last_wake = (n - 1) * 10_000_000 + jitter_us[n - 1] * 1000
    assert stats["achieved_rate_hz"] == pytest.approx((n - 1) * 1e9 / (last_wake - first_wake))


def test_overrun_and_missed_counts_and_achieved_rate():
    # every cycle costs 15 ms at 100 Hz: one run every 20 ms -> 50 Hz, each overruns by 5 ms
    clock = SimClock(cost_ns=lambda name, k: 15_000_000)
    root = Group("robot")
    root.add(Idle("idle"))
    executor = Executor(root.compile(), 100.0, clock=clock, log=lambda line: None,
                        module_sample_every=5)
    executor.run(duration=1.0)
    stats = executor.stats()["containers"]["main"]
    assert stats["cycles"] == 50 and stats["overruns"] == 50 and stats["missed"] == 50
    assert stats["overruns_on_sampled_cycles"] == 10  # executed cycles 0, 5, ..., 45
    assert stats["achieved_rate_hz"] == pytest.approx(50.0)
    assert stats["exec"]["p99_us"] == pytest.approx(15000.0)


def test_stats_vector_is_published_and_matches_the_summary():
    clock = SimClock(cost_ns=lambda name, k: 15_000_000 if k == 3 else 1_000,
                     wake_jitter_ns=lambda name, k: 7_000 if k == 5 else 0)
    root = Group("robot")
    root.add(Idle("idle"))
    seen = []

    class Observer:
        def on_start(self, executor):
            self.vector = executor.stats_vector("main")

        def on_cycle(self, partition, t_intended):
            seen.append((t_intended, self.vector.copy()))

    executor = Executor(root.compile(), 100.0, clock=clock, observers=[Observer()],
                        log=lambda line: None)
    executor.run(cycles=10)
    field = {name: i for i, name in enumerate(VECTOR_FIELDS)}
    # cycle 3 (30 ms) costs 15 ms: slot 4 is skipped, so intended times jump 30 -> 50 ms
    assert [round(t * 1000, 6) for t, _ in seen] == [0, 10, 20, 30, 50, 60, 70, 80, 90]
    t, v = seen[4]  # first cycle after the overrun: the vector already counts it
    assert v[field["overruns"]] == 1 and v[field["missed"]] == 1
    assert v[field["t_intended"]] == pytest.approx(0.05)
    assert v[field["exec_us"]] == 15000.0  # the previous (completed) cycle
    t, v = seen[5]  # wake-up index 5 (the cycle at 60 ms) was 7 us late
    assert v[field["latency_us"]] == 7.0 and v[field["latency_max_us"]] == 7.0
    final = executor.stats_vector("main")
    summary = executor.stats()["containers"]["main"]
    assert final[field["cycle"]] == summary["cycles"] == 9
    assert final[field["overruns"]] == summary["overruns"] == 1


def test_module_times_are_sampled_every_kth_cycle():
    root = Group("robot")
    root.add(Idle("fast"))
    root.add(RealSleeper("slow"))
    root.add(Empty("empty"))
    lines = []
    executor = Executor(root.compile(), 10.0, log=lines.append, module_sample_every=4)
    executor.run(cycles=10)
    modules = executor.stats()["modules"]
    assert set(modules) == {"robot/fast", "robot/slow", "robot/empty"}
    assert {s["samples"] for s in modules.values()} == {3}  # cycles 0, 4 and 8
    assert modules["robot/slow"]["p50_us"] >= 2000.0  # time.sleep never returns early
    assert modules["robot/empty"]["max_us"] == 0.0
    assert modules["robot/slow"]["container"] == "main"
    table = "\n".join(lines)
    assert "robot/slow" in table and "lat p50" in table


def test_summary_percentiles_use_the_ring_window():
    from mcaframe.executor.stats import ContainerStats

    stats = ContainerStats("c", 1000.0, ("m",), capacity=4)
    for k, latency in enumerate([900, 1, 2, 3, 4]):  # the 900 ns sample leaves the window
        t = k * 1_000_000
        stats.record_cycle(t, t + latency, t + latency + 10, False, 0)
    summary = stats.summary()
    assert summary["latency"]["p50_us"] == pytest.approx(0.0025)
    assert summary["latency"]["max_us"] == pytest.approx(0.9)  # the max covers the whole run
    assert summary["cycles"] == 5
    assert np.isnan(ContainerStats("d", 1.0, ()).summary()["latency"]["p50_us"])


def test_timing_monitor_publishes_the_container_statistics_as_a_port():
    from mcaframe.executor import TimingMonitor

    class Reader(Module):
        """A supervisor reading the monitor through an ordinary sensor edge."""

        sensor_inputs = ("latency_us", "overruns")

        def __init__(self, name):
            super().__init__(name)
            self.seen = []

        def sense(self):
            self.seen.append(tuple(self.si))

    root = Group("robot")
    fast = root.add(Group("fast", container="fast"))
    fast.add(Idle("idle"))
    slow = root.add(Group("slow", container="slow"))
    monitor = slow.add(TimingMonitor("timing"))
    reader = slow.add(Reader("reader"))
    slow.sensor_edge(monitor, reader)
    # the slow container (100 Hz) wakes 3 us late on its wake-up 2 and overruns on cycle 1
    clock = SimClock(cost_ns=lambda name, k: 12_000_000 if (name, k) == ("slow", 1) else 0,
                     wake_jitter_ns=lambda name, k: 3_000 if (name, k) == ("slow", 2) else 0)
    executor = Executor(root.compile(), {"fast": 1000.0, "slow": 100.0}, clock=clock,
                        log=lambda line: None)
    executor.run(cycles=50)
    # slots 0, 1 (overrun, 12 ms), 3 (woken 3 us late), 4: five 10-ms slots minus one skipped
    assert reader.seen == [(0.0, 0.0), (0.0, 0.0), (3.0, 1.0), (0.0, 1.0)]
    field = {name: i for i, name in enumerate(VECTOR_FIELDS)}
    assert monitor.so[field["cycle"]] == 3  # at the start of the last cycle, three had run
    assert executor.stats_vectors["fast"][field["cycle"]] == 50


@given(st.lists(st.integers(min_value=0, max_value=10**9), min_size=1, max_size=300),
       st.sampled_from([(50.0,), (50.0, 99.0, 99.9), (0.0, 100.0), (12.5, 87.5)]))
def test_partition_percentiles_agree_with_numpy(values, ps):
    from mcaframe.executor.stats import percentiles

    samples = np.array(values, dtype=np.int64)
    assert np.allclose(percentiles(samples, ps), np.percentile(samples, ps))
    table = np.stack([samples, samples[::-1] * 2], axis=1)
    assert np.allclose(percentiles(table, ps, axis=0), np.percentile(table, ps, axis=0))


def test_long_names_are_shortened_in_the_middle_keeping_both_ends():
    from mcaframe.executor.stats import shorten_middle

    path = "fetch_and_place/armar/right_arm/task/hand_controller/ik_solver"
    short = shorten_middle(path, 43)
    assert len(short) == 43
    assert short.startswith("fetch_and_place/") and short.endswith("controller/ik_solver")
    assert "…" in short
    assert shorten_middle("example/axis_a/pd", 43) == "example/axis_a/pd"
