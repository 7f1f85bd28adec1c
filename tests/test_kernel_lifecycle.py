"""The module lifecycle: the state diagram, refused transitions, hook failures (path and hook,
the group handled as a failing cycle handles it), start resetting by default, resources opened
in start and closed in stop, and a plan run, stopped, reset and run again repeating itself."""

from __future__ import annotations

import numpy as np
import pytest
from kernel_blocks import Constant, Scale

from mcaframe import Group, Lifecycle, LifecycleError, Module, ModuleError, TransitionError
from mcaframe.executor import Executor
from mcaframe.groups.example import build_example
from mcaframe.lifecycle import transition

U, C, R, S, E = ("unconfigured", "configured", "running", "stopped", "error")
# the documented diagram, written out by hand: (state, hook) -> state after, for legal moves
LEGAL = {
    (U, "configure"): C,
    (C, "start"): R, (S, "start"): R,
    (R, "stop"): S, (E, "stop"): E,
    (U, "reset"): U, (C, "reset"): C, (R, "reset"): R, (S, "reset"): S, (E, "reset"): S,
}


class Recording(Module):
    """Counts its hook calls; a hook named in `fail` raises."""

    sensor_outputs = ("n",)

    def __init__(self, name: str, fail: str = "", log: list | None = None):
        super().__init__(name)
        self.fail = fail
        self.calls: list[str] = []
        self.log = log if log is not None else []
        self.count = 0

    def _hook(self, hook: str) -> None:
        self.calls.append(hook)
        self.log.append((hook, self.path))
        if hook == self.fail:
            raise OSError(f"{hook} hook of {self.name} broke")

    def configure(self) -> None:
        self._hook("configure")

    def start(self) -> None:
        self._hook("start")
        super().start()

    def stop(self) -> None:
        self._hook("stop")

    def reset(self) -> None:
        self.count = 0
        self._hook("reset")

    def sense(self) -> None:
        self.count += 1
        self.so[0] = self.count


@pytest.mark.parametrize("state", [U, C, R, S, E])
@pytest.mark.parametrize("hook", ["configure", "start", "stop", "reset"])
def test_every_state_and_hook_follows_the_diagram(state, hook):
    module = Recording("m")
    module.calls.clear()
    module.lifecycle = Lifecycle(state)
    if (state, hook) in LEGAL:
        transition(module, hook)
        assert module.lifecycle == LEGAL[(state, hook)]
        assert module.calls[0] == hook
    else:
        with pytest.raises(TransitionError, match=f"'m' cannot {hook}\\(\\) while {state}"):
            transition(module, hook)
        assert module.calls == [] and module.lifecycle == state  # refused before the hook


def test_a_new_module_is_unconfigured_and_states_compare_as_strings():
    module = Recording("m")
    assert module.lifecycle is Lifecycle.UNCONFIGURED and module.lifecycle == "unconfigured"
    assert str(Lifecycle.RUNNING) == "running"


def _robot(**fail):
    """robot/{arm,head}/{a,b}: four Recording modules, `fail` maps a name to a failing hook."""
    log: list = []
    root = Group("robot")
    for side in ("arm", "head"):
        group = root.add(Group(side))
        for name in ("a", "b"):
            group.add(Recording(name, fail.get(f"{side}_{name}", ""), log))
    return root, log


def _leaf(root, path):
    return root.find(path)


def test_plan_start_configures_once_and_starts_stop_reverses_and_restart_needs_no_configure():
    root, log = _robot()
    plan = root.compile()
    plan.start()
    assert [h for h, p in log if p == "robot/arm/a"] == ["configure", "start", "reset"]
    assert all(leaf.lifecycle == R for leaf in plan.leaves)
    log.clear()
    plan.stop()
    assert log == [("stop", p) for p in ("robot/head/b", "robot/head/a", "robot/arm/b",
                                         "robot/arm/a")]
    assert all(leaf.lifecycle == S for leaf in plan.leaves)
    plan.stop()  # nothing running: nothing to do
    log.clear()
    plan.start()
    assert [h for h, _ in log] == ["start", "reset"] * 4  # configured once only


def test_starting_a_running_plan_or_a_failed_one_without_reset_is_refused():
    root, _ = _robot(arm_b="stop")
    plan = root.compile()
    plan.start()
    with pytest.raises(TransitionError, match="'robot/arm/a' cannot start\\(\\) while running"):
        plan.start()
    with pytest.raises(LifecycleError):
        plan.stop()
    with pytest.raises(TransitionError, match="while error \\(reset\\(\\) it first\\)"):
        plan.start()
    plan.reset()
    assert _leaf(root, "arm/b").lifecycle == S
    plan.start()
    assert all(leaf.lifecycle == R for leaf in plan.leaves)


def test_a_failing_start_names_path_and_hook_and_leaves_only_its_group_out():
    root, log = _robot(arm_b="start")
    plan = root.compile()
    with pytest.raises(LifecycleError) as caught:
        plan.start()
    error = caught.value
    assert isinstance(error, ModuleError)
    assert (error.path, error.hook, error.phase, error.unit) == (
        "robot/arm/b", "start", "start", "robot/arm")
    assert "module 'robot/arm/b' failed in its lifecycle hook start(): OSError: start hook " \
           "of b broke" in str(error)
    assert error.location is not None and error.location.function == "_hook"
    assert plan.errors == [error]
    arm_a, arm_b = _leaf(root, "arm/a"), _leaf(root, "arm/b")
    assert arm_b.lifecycle == E and isinstance(arm_b.error, OSError)
    assert arm_a.lifecycle == S and arm_a.calls[-1] == "stop"  # started, then stopped
    assert all(_leaf(root, f"head/{n}").lifecycle == R for n in "ab")
    plan.cycle()
    assert arm_a.count == 0 and _leaf(root, "head/a").count == 1  # the arm stays out
    arm_b.fail = ""  # repaired
    plan.reset()  # the failed group starts again with the plan
    assert all(leaf.lifecycle == R for leaf in plan.leaves) and plan.errors == []


def test_a_failing_configure_leaves_the_module_unconfigured_and_its_group_out():
    root, _ = _robot(head_a="configure")
    plan = root.compile()
    with pytest.raises(LifecycleError, match="'robot/head/a' failed in its lifecycle hook "
                                             "configure\\(\\)"):
        plan.start()
    assert _leaf(root, "head/a").lifecycle == U
    assert _leaf(root, "head/b").lifecycle == U and _leaf(root, "head/b").calls == []  # left out
    assert _leaf(root, "arm/a").lifecycle == R


def test_a_failing_stop_or_reset_names_its_hook_and_the_others_still_run_theirs():
    root, _ = _robot(head_b="stop", arm_a="reset")
    plan = root.compile()
    with pytest.raises(LifecycleError) as caught:
        plan.start()  # arm/a's start resets: the reset hook fails inside start
    assert (caught.value.path, caught.value.hook) == ("robot/arm/a", "start")
    with pytest.raises(LifecycleError) as caught:
        plan.stop()
    assert (caught.value.path, caught.value.hook) == ("robot/head/b", "stop")
    assert _leaf(root, "head/a").lifecycle == S and _leaf(root, "head/b").lifecycle == E
    with pytest.raises(LifecycleError) as caught:
        plan.reset()
    assert (caught.value.path, caught.value.hook) == ("robot/arm/a", "reset")
    assert [e.path for e in plan.errors] == ["robot/arm/a"]


def test_start_calls_reset_by_default_and_an_override_without_super_keeps_the_state():
    class Counter(Module):
        sensor_outputs = ("n",)

        def reset(self) -> None:
            self.n = 0

        def sense(self) -> None:
            self.n += 1
            self.so[0] = self.n

    class KeepsCount(Counter):
        def start(self) -> None:
            """Keeps counting across runs on purpose: no super().start()."""

    root = Group("robot")
    counter, keeps = root.add(Counter("counter")), root.add(KeepsCount("keeps"))
    counter.n = keeps.n = 40  # as a previous run would have left them
    plan = root.compile()
    plan.start()
    plan.cycle()
    assert (counter.so[0], keeps.so[0]) == (1.0, 41.0)


def test_a_resource_opened_in_start_is_closed_in_stop_also_when_its_group_fails(tmp_path):
    class FileSink(Module):
        """Writes its input to a file opened by start() and closed by stop()."""

        sensor_inputs = ("x",)

        def __init__(self, name: str, path, fail_at: int | None = None):
            super().__init__(name)
            self.file_path, self.fail_at, self.file = path, fail_at, None

        def start(self) -> None:
            self.file = open(self.file_path, "w")  # noqa: SIM115 - closed by stop()
            super().start()

        def stop(self) -> None:
            self.file.close()

        def sense(self) -> None:
            if self.time.cycle == self.fail_at:
                raise RuntimeError("disk full")
            self.file.write(f"{self.si[0]:g}\n")

    root = Group("robot")
    source = root.add(Constant("src", {"x": 2.5}))
    good = root.add(FileSink("good", tmp_path / "good.txt"))
    arm = root.add(Group("arm"))
    bad = arm.add(FileSink("bad", tmp_path / "bad.txt", fail_at=2))
    arm.export("si", bad)
    root.sensor_edge(source, good)
    root.sensor_edge(source, arm)
    result = Executor(root.compile(), 100.0, print_table=False, log=lambda line: None,
                      handle_signals=False, keep_going=True).run(cycles=5)
    assert result.exit_code == 1 and [e.path for e in result.errors] == ["robot/arm/bad"]
    assert good.file.closed and bad.file.closed
    assert (good.lifecycle, bad.lifecycle) == (S, E)
    assert (tmp_path / "good.txt").read_text() == "2.5\n" * 5
    assert (tmp_path / "bad.txt").read_text() == "2.5\n" * 2


def test_a_failing_start_fails_the_run_before_its_first_cycle():
    root, _ = _robot(head_a="start")
    lines: list[str] = []
    result = Executor(root.compile(), 100.0, print_table=False, log=lines.append,
                      handle_signals=False).run(cycles=10)
    assert result.exit_code == 1
    [error] = result.errors
    assert (error.path, error.hook, error.unit) == ("robot/head/a", "start", "robot/head")
    assert _leaf(root, "arm/a").count == 0  # no cycle ran
    assert {leaf.path: leaf.lifecycle for leaf in (_leaf(root, "head/a"), _leaf(root, "arm/a"))} \
        == {"robot/head/a": E, "robot/arm/a": S}
    assert any("failed in its lifecycle hook start()" in line for line in lines)


def test_keep_going_runs_the_other_groups_after_a_failing_start():
    root, _ = _robot(head_a="start")
    result = Executor(root.compile(), 100.0, print_table=False, log=lambda line: None,
                      handle_signals=False, keep_going=True).run(cycles=10)
    assert result.exit_code == 1 and [e.path for e in result.errors] == ["robot/head/a"]
    assert _leaf(root, "arm/a").count == 10 and _leaf(root, "head/b").count == 0


def test_a_failing_stop_at_the_end_of_a_run_fails_it():
    root, _ = _robot(arm_a="stop")
    result = Executor(root.compile(), 100.0, print_table=False, log=lambda line: None,
                      handle_signals=False).run(cycles=3)
    assert result.exit_code == 1 and result.reason == "end"
    assert [(e.path, e.hook) for e in result.errors] == [("robot/arm/a", "stop")]


class _Buffers:
    """Observer: a copy of the plan's buffer after every cycle."""

    def __init__(self, plan):
        self.plan, self.rows = plan, []

    def on_cycle(self, partition, t_intended) -> None:
        self.rows.append(self.plan.buffer.copy())


def _run(plan, cycles: int) -> np.ndarray:
    buffers = _Buffers(plan)
    Executor(plan, 500.0, print_table=False, log=lambda line: None, handle_signals=False,
             observers=[buffers]).run(cycles=cycles)
    return np.array(buffers.rows)


def test_start_run_stop_reset_start_run_repeats_the_first_run_exactly():
    root = build_example()
    root.add(Scale("probe", inputs=("q",)))
    root.sensor_edge(root.child("axis_a"), root.child("probe"), ["q"])
    plan = root.compile()
    plan.start()
    first = _run(plan, 1500)  # the setpoint steps at 1 s: the axes move and settle
    assert np.ptp(first[:, plan.slot(root.child("probe"), "so", "q")]) > 0.5
    plan.stop()
    plan.reset()
    plan.start()
    second = _run(plan, 1500)
    assert first.shape == second.shape and np.array_equal(first, second)
