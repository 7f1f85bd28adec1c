"""Module failures, observers and the run's end: a failure fails the run, reported with its
path, cycle and the user's file and line; keep_going lets the other groups go on."""

from pathlib import Path

import numpy as np

from mcaframe import Group, Module
from mcaframe.executor import Executor


class Count(Module):
    sensor_outputs = ("n",)

    def __init__(self, name, fail_at=None):
        super().__init__(name)
        self.fail_at = fail_at
        self.cycles = 0
        self.stopped = 0

    def sense(self):
        if self.time.cycle == self.fail_at:
            raise RuntimeError("encoder lost")
        self.cycles += 1

    def stop(self):
        self.stopped += 1


def two_arms(fail_left_at=None, fail_right_at=None):
    root = Group("robot")
    left = root.add(Group("left"))
    a = left.add(Count("a", fail_left_at))
    right = root.add(Group("right"))
    b = right.add(Count("b", fail_right_at))
    return root.compile(), a, b


def test_a_failed_module_in_a_subgroup_stops_the_run_and_fails_it():
    plan, a, b = two_arms(fail_left_at=5)
    lines = []
    result = Executor(plan, 100.0, log=lines.append).run(cycles=20)
    # the failing cycle is finished without the failed group, then the run stops
    assert a.cycles == 5 and b.cycles == 6
    assert a.stopped == 1 and b.stopped == 1
    assert result.failed and result.exit_code == 1
    assert "robot/left/a" in result.reason
    [error] = result.errors
    assert (error.path, error.unit, error.phase, error.cycle) == (
        "robot/left/a", "robot/left", "sense", 5)
    assert error.time == 0.05 and error.container == "main"
    report = [line for line in lines if line.startswith("error:")]
    assert len(report) == 1 and "stopping the run (keep going" in report[0]


def test_the_failure_names_the_users_file_and_line():
    plan, a, b = two_arms(fail_left_at=2)
    result = Executor(plan, 100.0, log=lambda line: None).run(cycles=5)
    [error] = result.errors
    raise_line = next(n for n, text in enumerate(Path(__file__).read_text().splitlines(), 1)
                      if 'raise RuntimeError("encoder lost")' in text)
    assert (error.location.file, error.location.line, error.location.function) == (
        __file__, raise_line, "sense")
    assert f"(raised at {__file__}:{raise_line} in sense())" in str(error)
    document = error.to_dict()
    assert (document["file"], document["line"], document["cycle"]) == (__file__, raise_line, 2)


def test_the_user_line_is_the_users_own_even_when_numpy_raises():
    class Reshape(Module):
        sensor_outputs = ("x",)

        def sense(self):
            self.helper()

        def helper(self):
            np.zeros(3).reshape(2)  # numpy raises inside its own code

    root = Group("robot")
    root.add(Reshape("r"))
    result = Executor(root.compile(), 100.0, log=lambda line: None).run(cycles=2)
    [error] = result.errors
    line = next(n for n, text in enumerate(Path(__file__).read_text().splitlines(), 1)
                if "np.zeros(3).reshape(2)" in text)
    assert (error.location.line, error.location.function) == (line, "helper")


def test_keep_going_runs_the_others_to_the_end_and_still_fails():
    plan, a, b = two_arms(fail_left_at=5)
    lines = []
    result = Executor(plan, 100.0, log=lines.append, keep_going=True).run(cycles=20)
    # b runs every cycle, the failing one included: the kernel finishes that cycle without
    # the failed group
    assert a.cycles == 5 and b.cycles == 20
    assert a.stopped == 1 and b.stopped == 1  # a at failure, b at the end of the run
    assert [(e.path, e.phase, e.cycle) for e in result.errors] == [("robot/left/a", "sense", 5)]
    assert result.failed and result.exit_code == 1 and result.reason == "end"
    report = [line for line in lines if line.startswith("error:")]
    assert len(report) == 1
    assert "module 'robot/left/a' failed in sense() at cycle 5" in report[0]
    assert "'robot/left' stopped, the other groups keep running" in report[0]


def test_a_failure_in_a_slower_container_fails_the_run_too():
    root = Group("robot")
    fast = root.add(Group("fast"))
    a = fast.add(Count("a"))
    slow = root.add(Group("slow"))
    slow.container = "slow"
    b = slow.add(Count("b", fail_at=3))
    result = Executor(root.compile(), {"main": 100.0, "slow": 10.0},
                      log=lambda line: None).run(duration=2.0)
    assert result.exit_code == 1 and [e.path for e in result.errors] == ["robot/slow/b"]
    assert result.errors[0].container == "slow" and b.cycles == 3
    # slow's cycle 3 runs at 0.3 s, after main's cycle of the same instant (declared first):
    # main ran cycles 0..30, then the run stopped
    assert a.cycles == 31


def test_run_stops_when_nothing_is_left_running():
    plan, a, b = two_arms(fail_left_at=3, fail_right_at=6)
    lines = []
    result = Executor(plan, 100.0, log=lines.append, keep_going=True).run(cycles=50)
    assert b.cycles == 6  # cycles 0..5, cycle 3 (left's failure) included
    assert result.failed and result.exit_code == 1
    assert "robot/right/b" in result.reason
    assert any("nothing left running: stopping the run" in line for line in lines)


def test_observers_see_every_cycle_and_are_closed_after_stop_hooks():
    plan, a, b = two_arms()
    events = []

    class Observer:
        def on_cycle(self, partition, t_intended):
            events.append(("cycle", partition.name, round(t_intended, 9)))

        def close(self):
            events.append(("close", a.stopped, b.stopped))

    Executor(plan, 50.0, observers=[Observer()], log=lambda line: None).run(cycles=3)
    assert events == [("cycle", "main", 0.0), ("cycle", "main", 0.02), ("cycle", "main", 0.04),
                      ("close", 1, 1)]


def test_failing_observer_is_dropped_with_a_warning():
    plan, a, b = two_arms()

    class Broken:
        calls = 0

        def on_cycle(self, partition, t_intended):
            Broken.calls += 1
            raise OSError("disk full")

    lines = []
    Executor(plan, 50.0, observers=[Broken()], log=lines.append).run(cycles=5)
    assert Broken.calls == 1 and a.cycles == 5
    assert any("observer Broken failed in on_cycle at cycle 0: OSError: disk full" in line
               for line in lines)


def test_stop_from_inside_a_cycle_ends_at_the_boundary():
    root = Group("robot")
    executor = None

    class Stopper(Module):
        sensor_outputs = ("x",)

        def sense(self):
            if self.time.cycle == 4:
                executor.stop("enough")

    root.add(Stopper("s"))
    seen = []

    class Observer:
        def on_cycle(self, partition, t_intended):
            seen.append(partition.time.cycle)

    executor = Executor(root.compile(), 10.0, observers=[Observer()], log=lambda line: None)
    result = executor.run()
    assert seen == [0, 1, 2, 3, 4] and result.reason == "enough" and result.exit_code == 0
