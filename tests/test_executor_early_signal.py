"""A SIGINT or SIGTERM that comes while a part still sets up (before its run installs the
shutdown handlers) is kept for the run, which stops before its first cycle, interrupted."""

from __future__ import annotations

import os
import signal

import pytest

from mcaframe import Group, Module
from mcaframe.executor import Executor, shutdown


class Count(Module):
    sensor_outputs = ("n",)

    def sense(self) -> None:
        self.so[0] += 1.0


@pytest.fixture
def own_handlers():
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    yield
    for signum, handler in saved.items():
        signal.signal(signum, handler)
    shutdown._early.clear()


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_set_up_stops_the_next_run_before_a_cycle(own_handlers, signum,
                                                                  capfd):
    shutdown.catch_early_signals()
    os.kill(os.getpid(), signum)  # while "importing and building"
    root = Group("robot")
    count = root.add(Count("count"))
    plan = root.compile()
    result = Executor(plan, 100.0, "sim", print_table=False, log=lambda line: None).run(
        duration=1.0)
    assert result.exit_code == 128 + signum
    assert count.so[0] == 0.0  # no cycle ran
    err = capfd.readouterr().err
    assert f"{signal.Signals(signum).name} while setting up" in err


def test_without_a_signal_the_run_is_not_touched(own_handlers):
    shutdown.catch_early_signals()
    root = Group("robot")
    count = root.add(Count("count"))
    result = Executor(root.compile(), 100.0, "sim", print_table=False,
                      log=lambda line: None).run(duration=0.5)
    assert result.exit_code == 0 and count.so[0] == 50.0
