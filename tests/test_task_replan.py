"""Replanning and operator edits of a running task: each new net is compiled from the current
progress and verified before it replaces the running one at a cycle boundary; a refused one
changes nothing. Simulated subsystems of the small test catalogue."""

from __future__ import annotations

import pytest
from task_samples import CATALOGUE, build_world

from mcaframe.executor import Executor
from mcaframe.task import SubtaskSpec, TaskBuilder, TaskEditError, TaskRejected, plan_task
from mcaframe.task.edits import cancel, insert, reorder
from mcaframe.task.runner import ABORTED_STATE, DONE_STATE


class At:
    """Executor observer: calls ``action()`` once, at the first cycle boundary at or after t."""

    def __init__(self, t: float, action):
        self.t, self.action, self.done, self.result = t, action, False, None

    def on_cycle(self, partition, t_intended: float) -> None:
        if not self.done and t_intended >= self.t - 1e-9:
            self.done = True
            self.result = self.action()


def fetch_task():
    return (TaskBuilder("fetch")
            .subtask("grab", "a", "grasp", parameters={"object": "cup", "duration": 0.2})
            .subtask("drive", "c", "drive_to", parameters={"goal": "table", "duration": 0.5})
            .subtask("place", "a", "move", parameters={"offset": [0.0, 0.0, -0.1]},
                     after=["grab", "drive"])
            .build())


def run(task, *, duration=3.0, observers=(), **world):
    root, runner, interfaces = build_world(plan_task(task, CATALOGUE).task_net, **world)
    fired = []
    runner.add_listener(lambda f: fired.append((runner.version, f.transition)))
    plan = root.compile()
    Executor(plan, rates=100.0, clock="sim", print_table=False,
             observers=list(observers)).run(duration=duration)
    return runner, interfaces, fired


def test_a_failure_without_handler_is_replanned_verified_and_swapped():
    seen = []

    def replanner(context):
        seen.append(context)
        return bottle_instead(context)

    runner, interfaces, fired = run(fetch_task(), fail={"a": [1]}, replanner=replanner)
    (context,) = seen
    assert (context.subtask, context.subsystem, context.failure) == ("grab", "a", 7.0)
    assert context.progress.states["drive"] == "running"  # the drive went on meanwhile
    assert runner.version == 2 and runner.replans == 1 and runner.state == DONE_STATE
    swap = [h for h in runner.history if h["kind"] == "swap"]
    assert swap and swap[0]["from"] == 1 and swap[0]["to"] == 2
    assert [s[2]["object"] for s in interfaces["a"].started if s[1] == "grasp"] == \
        ["cup", "bottle"]
    # the drive that ran across the swap completed in the new net
    assert (2, "drive.completed") in fired
    assert (2, "place.start") in fired and fired[-1] == (2, "task.finish")
    assert interfaces["c"].stopped == 0


def test_a_refused_replan_falls_back_to_the_safe_abort():
    def replanner(context):  # puts the arm twice into one sync point: refused
        extra = SubtaskSpec("twice", ("a",), "wait", sync="s")
        again = SubtaskSpec("again", ("a",), "wait", sync="s")
        return context.task.with_subtasks([*context.task.subtasks, extra, again])

    runner, _, fired = run(fetch_task(), fail={"a": [1]}, replanner=replanner)
    assert runner.version == 1 and runner.state == ABORTED_STATE
    refused = [h for h in runner.history if h["kind"] == "replan-refused"]
    assert refused and "share subsystem 'a'" in refused[0]["problems"][0]
    assert fired[-1] == (1, "task.abort")


def test_a_declared_failure_policy_never_asks_the_replanner():
    calls = []
    task = TaskBuilder("declared").subtask("grab", "a", "grasp", parameters={"object": "cup"},
                                           on_failure="abort").build()
    runner, _, _ = run(task, fail={"a": [1]}, replanner=lambda c: calls.append(c))
    assert calls == [] and runner.state == ABORTED_STATE


def test_a_replanner_that_declines_leaves_the_default_abort():
    runner, _, _ = run(fetch_task(), fail={"a": [1]}, replanner=lambda context: None)
    assert runner.state == ABORTED_STATE
    assert [h["kind"] for h in runner.history] == ["replan-declined"]


def test_operator_inserts_a_subtask_before_a_pending_one():
    look = SubtaskSpec("look", ("b",), "wait", {"duration": 0.3})
    holder = {}
    edit = At(0.1, lambda: holder["runner"].edit(insert(look, before=["place"])))
    task = fetch_task()
    root, runner, interfaces = build_world(plan_task(task, CATALOGUE).task_net)
    holder["runner"] = runner
    plan = root.compile()
    Executor(plan, rates=100.0, clock="sim", print_table=False, observers=[edit]).run(
        duration=3.0)
    assert edit.result is not None and edit.result.ok
    assert runner.version == 2 and runner.edits == 1 and runner.state == DONE_STATE
    (look_start, *_), = interfaces["b"].started
    place_start = next(t for t, action, _ in interfaces["a"].started if action == "move")
    assert place_start >= look_start + 0.3 - 1e-9


def test_operator_cancels_a_pending_subtask_but_not_a_running_one():
    task = (TaskBuilder("four")
            .subtask("second", "a", "wait", parameters={"duration": 0.1})
            .subtask("third", "c", "wait", parameters={"duration": 0.1}, after="second")
            .subtask("fourth", "b", "wait", parameters={"duration": 0.1}, after="third")
            .build())
    holder = {}

    def edits():
        runner = holder["runner"]
        with pytest.raises(TaskEditError, match="'second': it is running"):
            runner.edit(cancel("second"))
        return runner.edit(cancel("third"))

    at = At(0.05, edits)
    root, runner, interfaces = build_world(plan_task(task, CATALOGUE).task_net)
    holder["runner"] = runner
    plan = root.compile()
    Executor(plan, rates=100.0, clock="sim", print_table=False, observers=[at]).run(
        duration=1.0)
    assert at.result.ok and runner.version == 2 and runner.state == DONE_STATE
    assert interfaces["c"].started == []  # cancelled
    fourth = interfaces["b"].started[0][0]
    assert fourth >= 0.1  # it inherited "second" as what it waits for
    assert [s.name for s in runner.task_net.task.subtasks] == ["second", "fourth"]


def test_reorder_applies_at_the_next_cycle_and_is_followed():
    task = (TaskBuilder("three")
            .subtask("first", "b", "wait", parameters={"duration": 0.3})
            .subtask("second", "a", "wait", parameters={"duration": 0.1})
            .subtask("third", "c", "wait", parameters={"duration": 0.1}, after="second")
            .build())
    holder = {}
    edit = At(0.05, lambda: holder["runner"].edit(reorder("third", after=["first"])))
    root, runner, interfaces = build_world(plan_task(task, CATALOGUE).task_net)
    holder["runner"] = runner
    plan = root.compile()
    Executor(plan, rates=100.0, clock="sim", print_table=False, observers=[edit]).run(
        duration=2.0)
    assert runner.version == 2 and runner.state == DONE_STATE
    third_start = interfaces["c"].started[0][0]
    assert third_start >= 0.3  # waited for "first" (0.3 s), not "second" (0.1 s)


def test_an_edit_that_makes_the_task_unsound_is_refused_and_changes_nothing():
    task = (TaskBuilder("pair")
            .subtask("x", "a", "wait", parameters={"duration": 0.5})
            .subtask("y", "b", "wait", parameters={"duration": 0.5}, after="x")
            .subtask("z", "c", "wait", parameters={"duration": 0.5}, after="y")
            .build())
    root, runner, _ = build_world(plan_task(task, CATALOGUE).task_net)
    before = runner.net
    # y and z start together but z runs after y: refused before it is queued
    def together(spec, progress):
        return spec.with_subtasks([SubtaskSpec(s.name, s.subsystems, s.action, s.parameters,
                                               s.after, "both" if s.name in "yz" else None)
                                   for s in spec.subtasks])

    with pytest.raises(TaskRejected, match="start together"):
        runner.edit(together)
    assert runner.net is before and runner.version == 1
    assert runner.history[-1]["kind"] == "edit-refused"


def test_both_nets_and_the_swap_are_in_the_log(tmp_path):
    from mcaframe.log import Recorder
    from mcaframe.log import open as open_log

    look = SubtaskSpec("look", ("b",), "wait")
    holder = {}
    edit = At(0.1, lambda: holder["runner"].edit(insert(look, before=["place"])))
    root, runner, _ = build_world(plan_task(fetch_task(), CATALOGUE).task_net)
    holder["runner"] = runner
    plan = root.compile()
    path = tmp_path / "edit.mcap"
    with Recorder(str(path), plan) as recorder:
        Executor(plan, rates=100.0, clock="sim", print_table=False,
                 observers=[recorder, edit]).run(duration=2.0)
    log = open_log(str(path))
    nets = [m for _, m in log.read_json("/world/tasks/task_net")]
    assert [n["version"] for n in nets] == [1, 2]
    assert "look" in nets[1]["subtasks"] and "look" not in nets[0]["subtasks"]
    assert "look.pending" in nets[1]["pnml"]
    swaps = [m for _, m in log.read_json("/world/tasks/swaps")]
    assert swaps == [{"t": swaps[0]["t"], "kind": "swap", "from": 1, "to": 2,
                      "reason": "operator edit"}]
    versions = {m["version"] for _, m in log.read_json("/world/tasks/firings")}
    assert versions == {1, 2}


def bottle_instead(context):
    other = SubtaskSpec("grab_bottle", ("a",), "grasp", {"object": "bottle"})
    kept = [s for s in context.task.subtasks if s.name != context.subtask]
    moved = [SubtaskSpec(s.name, s.subsystems, s.action, s.parameters,
                         tuple("grab_bottle" if a == context.subtask else a for a in s.after))
             for s in kept]
    return context.task.with_subtasks([other, *moved])


def test_a_replan_in_the_background_swaps_in_after_the_failing_cycle():
    task = fetch_task()
    root, runner, interfaces = build_world(plan_task(task, CATALOGUE).task_net,
                                           fail={"a": [1]}, replanner=bottle_instead)
    runner.replan_in_background = True
    plan = root.compile()

    class WaitForPlanner:  # the simulated clock would outrun the planner's thread
        def on_cycle(self, partition, t_intended):
            assert runner.wait_for_replan(timeout=30.0)

    Executor(plan, rates=100.0, clock="sim", print_table=False,
             observers=[WaitForPlanner()]).run(duration=3.0)
    assert runner.state == DONE_STATE and runner.replans == 1
    failed_at = runner.failures[0]["t"]
    (swap,) = [h for h in runner.history if h["kind"] == "swap"]
    assert swap["t"] > failed_at  # verified off the cycle, swapped at a later one
    assert [s[2]["object"] for s in interfaces["a"].started if s[1] == "grasp"] == \
        ["cup", "bottle"]


def test_a_background_replan_lands_a_set_number_of_cycles_after_the_failure():
    import time

    def slow(context):  # slower than the simulated cycles: the runner waits for it
        time.sleep(0.2)
        return bottle_instead(context)

    task = fetch_task()
    root, runner, interfaces = build_world(plan_task(task, CATALOGUE).task_net,
                                           fail={"a": [1]}, replanner=slow)
    runner.replan_in_background = True
    runner.replan_swap_cycles = 7
    Executor(root.compile(), rates=100.0, clock="sim", print_table=False).run(duration=3.0)
    assert runner.state == DONE_STATE and runner.replans == 1
    (swap,) = [h for h in runner.history if h["kind"] == "swap"]
    assert swap["t"] == pytest.approx(runner.failures[0]["t"] + 7 * 0.01)
    assert [s[2]["object"] for s in interfaces["a"].started if s[1] == "grasp"] == \
        ["cup", "bottle"]


@pytest.mark.parametrize("cycles", [0, -1, 1.5, True])
def test_the_swap_cycles_must_be_a_positive_whole_number(cycles):
    from mcaframe.errors import ParameterError
    from mcaframe.task.runner import TaskRunner

    with pytest.raises(ParameterError, match="replan_swap_cycles"):
        TaskRunner("tasks", plan_task(fetch_task(), CATALOGUE).task_net,
                   replan_in_background=True, replan_swap_cycles=cycles)


def test_a_replanner_that_raises_fails_safe():
    def broken(context):
        raise RuntimeError("planner crashed")

    runner, _, _ = run(fetch_task(), fail={"a": [1]}, replanner=broken)
    assert runner.state == ABORTED_STATE
    (note,) = runner.history
    assert note["kind"] == "replan-declined" and "planner crashed" in note["error"]


def test_a_start_in_the_cycle_of_an_in_cycle_replan_fires_once_in_the_new_net():
    def task():
        return (TaskBuilder("watched")
                .subtask("grab", "a", "grasp", parameters={"object": "cup", "duration": 0.2})
                .subtask("watch", "b", "wait", parameters={"duration": 0.3},
                         when="person_detected")
                .build())

    probe, _, _ = run(task(), fail={"a": [1]}, duration=0.5)  # when the grasp fails
    failed_at = probe.failures[0]["t"]
    # the event rises in the very cycle whose failure is replanned (inside the cycle)
    runner, interfaces, fired = run(task(), fail={"a": [1]}, replanner=bottle_instead,
                                    events={"person_detected": failed_at})
    assert runner.replans == 1 and runner.state == DONE_STATE
    assert [t for t, *_ in interfaces["b"].started] == [pytest.approx(failed_at + 0.01)]
    assert [(v, t) for v, t in fired if t == "watch.start"] == [(2, "watch.start")]
