"""Real-time set-up degrades with a warning and still runs; the summary says what was obtained.

These runs use the real clock for a few cycles but assert nothing about time."""

import gc
import os
import sys
import threading

from mcaframe import Group, Module
from mcaframe.bench.rt import _histogram_percentiles, build_graph
from mcaframe.executor import Executor, RealtimeConfig
from mcaframe.executor.realtime import StepResult, summary_line, warnings_for


class Tick(Module):
    sensor_outputs = ("n",)

    def sense(self):
        self.so[0] += 1


def plan():
    root = Group("robot")
    root.add(Tick("tick"))
    return root.compile()


def test_refused_steps_warn_and_the_run_goes_on():
    lines = []
    config = RealtimeConfig(priority=None, priorities={"main": 500}, cpus=frozenset({4095}),
                            lock_memory=False, cpu_dma_latency_us=None)
    result = Executor(plan(), 200.0, "real", realtime=config, log=lines.append,
                      print_table=False).run(cycles=5)
    assert result.exit_code == 0
    warnings = [line for line in lines if line.startswith("warning:")]
    assert any("container 'main': SCHED_FIFO 500 refused" in w and "SCHED_OTHER" in w
               for w in warnings), lines
    assert any("container 'main': affinity [4095] refused" in w for w in warnings), lines
    summary = [line for line in lines if line.startswith("realtime:")]
    assert len(summary) == 1
    assert "NO SCHED_FIFO" in summary[0] and "NO affinity" in summary[0]
    assert "gc frozen" in summary[0]


def test_process_state_is_restored_after_a_run():
    enabled = gc.isenabled()
    switch = sys.getswitchinterval()
    policy = os.sched_getscheduler(0) & ~os.SCHED_RESET_ON_FORK
    config = RealtimeConfig(priority=None, lock_memory=False, cpu_dma_latency_us=None)
    Executor(plan(), 200.0, "real", realtime=config, log=lambda line: None,
             print_table=False).run(cycles=3)
    assert gc.isenabled() == enabled
    assert gc.get_freeze_count() == 0
    assert sys.getswitchinterval() == switch
    assert os.sched_getscheduler(0) & ~os.SCHED_RESET_ON_FORK == policy  # the supervisor's


def test_a_refused_supervisor_priority_warns():
    lines = []
    config = RealtimeConfig(priority=None, supervisor_priority=500, lock_memory=False,
                            cpu_dma_latency_us=None)
    result = Executor(plan(), 200.0, "real", realtime=config, log=lines.append,
                      print_table=False).run(cycles=3)
    assert result.exit_code == 0
    assert any(line.startswith("warning: supervisor SCHED_FIFO 500 refused") for line in lines)


class Spawner(Module):
    """Starts a thread from the container thread (as a library's worker pool would) and
    records the scheduling policy it starts with."""

    sensor_outputs = ("n",)

    def __init__(self, name):
        super().__init__(name)
        self.policies = []

    def sense(self):
        if not self.policies:
            thread = threading.Thread(
                target=lambda: self.policies.append(os.sched_getscheduler(0)))
            thread.start()
            thread.join()
            self.policies.append(os.sched_getscheduler(0))  # the container's own


def test_threads_started_by_a_real_time_container_do_not_inherit_its_priority():
    root = Group("robot")
    spawner = root.add(Spawner("spawner"))
    lines = []
    config = RealtimeConfig(priority=1, lock_memory=False, cpu_dma_latency_us=None,
                            supervisor_priority=None)
    Executor(root.compile(), 200.0, "real", realtime=config, log=lines.append,
             print_table=False).run(cycles=2)
    child, own = spawner.policies
    if any("SCHED_FIFO 1 refused" in line for line in lines):  # no privilege here: said so
        assert own == child == os.SCHED_OTHER
    else:
        assert own == os.SCHED_FIFO | os.SCHED_RESET_ON_FORK
        assert child == os.SCHED_OTHER


def test_priorities_are_rate_monotonic_by_default():
    config = RealtimeConfig(priority=80, priorities={"vision": 10})
    assert config.priority_for("joint", 0) == 80
    assert config.priority_for("coord", 1) == 79
    assert config.priority_for("vision", 2) == 10
    assert RealtimeConfig.off().priority_for("joint", 0) is None


def test_summary_and_warning_lines():
    process = [StepResult("mlockall", False, "mlockall refused: Operation not permitted"),
               StepResult("gc", True, "gc frozen (10 objects), off in loop")]
    threads = {"fast": [StepResult("SCHED_FIFO", True, "FIFO 80")], "slow": []}
    assert summary_line(process, threads) == (
        "realtime: fast: FIFO 80; slow: defaults; NO mlockall; gc frozen (10 objects), off in loop")
    assert warnings_for(process, threads) == [
        "warning: mlockall refused: Operation not permitted"]


def test_cyclictest_histogram_percentiles_nearest_rank():
    histogram = {10: 50, 11: 40, 20: 9, 300: 1}  # 100 samples
    assert _histogram_percentiles(histogram, 100, 0) == {
        "p50_us": 10.0, "p99_us": 20.0, "p999_us": 300.0}
    # samples beyond the histogram range: the top percentiles are unknown (inf), not invented
    assert _histogram_percentiles({10: 99}, 100, 1)["p999_us"] == float("inf")


def test_bench_graph_has_the_requested_size_and_is_fully_wired():
    for n in (1, 7, 10, 100, 105):
        graph = build_graph(n)
        plan = graph.compile(strict=n % 10 == 0)  # full arm groups have no open inputs
        assert len(plan.leaves) == n
