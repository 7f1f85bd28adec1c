"""`on_ready`: called on the real clock once the containers are set up, before the first cycle
(a part's start barrier); an observer that fails there stops the run, reported, without a
cycle and without leaving a container thread behind."""

from __future__ import annotations

import threading

from mcaframe import Group, Module
from mcaframe.executor import Executor, RealtimeConfig


class Count(Module):
    sensor_outputs = ("n",)

    def sense(self) -> None:
        self.so[0] += 1.0


class Ready:
    def __init__(self, fail: bool):
        self.fail = fail
        self.cycles_before_ready: int | None = None
        self.cycles = 0

    def on_ready(self, executor) -> None:
        self.cycles_before_ready = self.cycles
        if self.fail:
            raise OSError("the link would not open")

    def on_cycle(self, partition, t_intended) -> None:
        self.cycles += 1


def _run(fail: bool):
    root = Group("robot")
    root.add(Count("count"))
    plan = root.compile()
    observer, lines = Ready(fail), []
    executor = Executor(plan, 200.0, "real", observers=[observer], handle_signals=False,
                        realtime=RealtimeConfig.off(), print_table=False, log=lines.append)
    result = executor.run(duration=0.2)
    return observer, result, lines


def test_on_ready_comes_before_the_first_cycle():
    observer, result, _ = _run(fail=False)
    assert observer.cycles_before_ready == 0 and observer.cycles >= 30
    assert result.exit_code == 0


def test_an_observer_failing_on_ready_stops_the_run_before_a_cycle():
    observer, result, lines = _run(fail=True)
    assert observer.cycles == 0
    assert result.exit_code == 1 and "could not start: the link would not open" in result.reason
    assert any("Ready.on_ready() failed: OSError: the link would not open" in line
               for line in lines)
    assert not [t for t in threading.enumerate() if t.name.startswith("mcaframe-")]
