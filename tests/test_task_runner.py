"""The task runner on simulated subsystems: controller selection (action, parameters, request),
gating by the net, completion and failure events, retries, alternatives, abort into the safe
state, synchronised starts, waits on events, repeating tasks, and the log."""

from __future__ import annotations

from task_samples import CATALOGUE, build_world

from mcaframe.executor import Executor
from mcaframe.task import TaskBuilder, plan_task
from mcaframe.task.runner import ABORTED_STATE, DONE_STATE, element


def run(task, *, duration=3.0, **world):
    report = plan_task(task, CATALOGUE)
    root, runner, interfaces = build_world(report.task_net, **world)
    fired = []
    runner.add_listener(lambda f: fired.append((round(runner.time.now, 3), f.transition)))
    plan = root.compile()
    Executor(plan, rates=100.0, clock="sim", print_table=False).run(duration=duration)
    return runner, interfaces, fired


def names(fired):
    return [t for _, t in fired]


def test_start_writes_action_parameters_and_a_new_request():
    task = (TaskBuilder("one")
            .subtask("drive", "c", "drive_to", parameters={"goal": "table", "speed": 0.25})
            .subtask("grab", "a", "grasp", parameters={"object": "cup"}, after="drive")
            .build())
    runner, interfaces, fired = run(task, duration=1.0)
    assert names(fired) == ["drive.start", "drive.completed", "grab.start", "grab.completed",
                            "task.finish"]
    assert runner.state == DONE_STATE and runner.finished
    (t0, action, params), = interfaces["c"].started
    assert action == "drive_to"
    assert params == {"goal": (2.0, 0.0, 0.0, 0.0, 0.0, 1.57), "speed": 0.25, "duration": 0.1}
    assert runner.co[runner.CO[element("c", "action")]] == 1  # drive_to is c's first action
    assert runner.co[runner.CO[element("a", "action")]] == 2  # grasp is a's second
    assert runner.co[runner.CO[element("a", "grasp_object")]] == 2  # cup: second object
    assert runner.co[runner.CO[element("c", "request")]] == 1
    # the grasp began only after the drive was reported done
    assert interfaces["a"].started[0][0] > t0 + 0.1 - 1e-9


def test_a_subsystem_runs_its_control_pass_only_while_active():
    task = (TaskBuilder("gate")
            .subtask("first", "b", "wait", parameters={"duration": 0.3})
            .subtask("second", "a", "wait", parameters={"duration": 0.2}, after="first")
            .build())
    runner, interfaces, fired = run(task, duration=1.0)
    a = interfaces["a"]
    started = a.started[0][0]
    # a's control pass (which records its start) did not run before b completed
    done_b = next(t for t, name in fired if name == "first.completed")
    assert started > done_b
    assert runner.co[runner.CO[element("a", "active")]] == 0.0  # ready again at the end


def test_independent_subtasks_run_in_parallel_and_a_lift_starts_both_arms_at_once():
    task = (TaskBuilder("par")
            .subtask("left", "a", "wait", parameters={"duration": 0.2})
            .subtask("right", "b", "wait", parameters={"duration": 0.4})
            .subtask("lift", ["a", "b"], "lift", parameters={"height": 0.3},
                     after=["left", "right"])
            .build())
    runner, interfaces, fired = run(task, duration=2.0)
    starts = {name: t for t, name in fired if name.endswith(".start")}
    assert starts["left.start"] == starts["right.start"] == 0.0
    lift_a = [s for s in interfaces["a"].started if s[1] == "lift"]
    lift_b = [s for s in interfaces["b"].started if s[1] == "lift"]
    assert lift_a[0][0] == lift_b[0][0]  # one transition started both
    assert lift_a[0][2]["height"] == 0.3
    assert names(fired)[-2:] == ["lift.end", "task.finish"]


def test_a_subtask_waits_for_its_event():
    task = (TaskBuilder("wait_event")
            .subtask("grab", "a", "grasp", parameters={"object": "bottle"},
                     when="person_detected")
            .build())
    runner, interfaces, fired = run(task, duration=1.0, events={"person_detected": 0.5})
    assert interfaces["a"].started[0][0] >= 0.5
    assert fired[0] == (0.5, "grab.start")


def test_a_one_cycle_event_that_comes_while_the_subtask_waits_still_starts_it():
    task = (TaskBuilder("latched")
            .subtask("drive", "c", "drive_to", parameters={"goal": "table", "duration": 0.5})
            .subtask("grab", "a", "grasp", parameters={"object": "bottle"}, after="drive",
                     when="person_detected")
            .build())
    runner, interfaces, fired = run(task, duration=1.5, pulses={"person_detected": [0.2]})
    done = next(t for t, name in fired if name == "drive.completed")
    assert done > 0.2  # the pulse was over long before grab could start
    assert ("grab.start" in names(fired)
            and next(t for t, name in fired if name == "grab.start") == done)
    assert runner.state == DONE_STATE


def test_the_latch_is_cleared_when_the_subtask_starts():
    task = (TaskBuilder("relatch")
            .subtask("grab", "a", "grasp", parameters={"object": "bottle", "duration": 0.3},
                     when="person_detected", on_failure="retry 1")
            .build())
    # the first pulse starts grab; one while it runs (not waiting) is not kept; the retry
    # waits for the next pulse
    runner, interfaces, fired = run(task, duration=1.5, fail={"a": [1]},
                                    pulses={"person_detected": [0.1, 0.2, 1.0]})
    starts = [t for t, name in fired if name == "grab.start"]
    assert starts == [0.1, 1.0]
    assert "grab.retry_1" in names(fired) and runner.state == DONE_STATE


def test_without_an_edge_a_waiting_start_never_fires():
    task = (TaskBuilder("no_event")
            .subtask("grab", "a", "grasp", parameters={"object": "bottle"},
                     when="person_detected")
            .build())
    runner, interfaces, fired = run(task, duration=0.5)
    assert fired == [] and interfaces["a"].started == []


def test_a_failed_subtask_is_retried_then_completes():
    task = TaskBuilder("retry").subtask("grab", "a", "grasp", parameters={"object": "cup"},
                                        on_failure="retry 2").build()
    runner, interfaces, fired = run(task, duration=2.0, fail={"a": [1, 2]})
    assert names(fired) == ["grab.start", "grab.retry_1", "grab.start", "grab.retry_2",
                            "grab.start", "grab.completed", "task.finish"]
    assert len(interfaces["a"].started) == 3
    assert [f["failure"] for f in runner.failures] == [7.0, 7.0]


def test_retries_used_up_abort_into_the_safe_state():
    task = (TaskBuilder("give_up")
            .subtask("grab", "a", "grasp", parameters={"object": "cup", "duration": 0.2},
                     on_failure="retry 1")
            .subtask("drive", "c", "drive_to", parameters={"goal": "home", "duration": 5.0})
            .subtask("after", "b", "wait", after="grab")
            .build())
    runner, interfaces, fired = run(task, duration=2.0, fail={"a": [1, 2]})
    assert "grab.fail" in names(fired) and names(fired)[-1] == "task.abort"
    assert "drive.cancel" in names(fired)  # the long drive is stopped
    assert runner.state == ABORTED_STATE
    for sub in CATALOGUE.subsystem_names:  # every group gated off
        assert runner.co[runner.CO[element(sub, "active")]] == 0.0
    c = interfaces["c"]
    assert c.stopped == 1 and not c.running  # told to stop, not left driving
    assert interfaces["b"].started == []  # what waited for the grasp never started


def test_an_alternative_runs_instead_and_counts_as_the_failed_subtask():
    task = (TaskBuilder("alt")
            .subtask("grab", "a", "grasp", parameters={"object": "cup"},
                     on_failure="alternative grab_other")
            .subtask("grab_other", "a", "grasp", parameters={"object": "bottle"})
            .subtask("carry", "c", "drive_to", parameters={"goal": "table"}, after="grab")
            .build())
    runner, interfaces, fired = run(task, duration=2.0, fail={"a": [1]})
    assert names(fired) == ["grab.start", "grab.fail", "grab_other.start",
                            "grab_other.completed", "carry.start", "carry.completed",
                            "task.finish"]
    assert [s[2]["object"] for s in interfaces["a"].started] == ["cup", "bottle"]


def test_a_failed_part_of_a_two_arm_action_stops_the_other_arm():
    task = TaskBuilder("lift_fail").subtask(
        "lift", ["a", "b"], "lift", parameters={"duration": 0.3}, on_failure="retry 1").build()
    runner, interfaces, fired = run(task, duration=2.0, fail={"a": [1]})
    seq = names(fired)
    assert seq[:2] == ["lift.start", "lift.a.failed"]
    assert "lift.retry_1" in seq and seq[-1] == "task.finish"
    assert len(interfaces["b"].started) == 2


def test_a_repeating_task_starts_again():
    task = (TaskBuilder("cycle", repeat=True)
            .subtask("x", "a", "wait", parameters={"duration": 0.1})
            .subtask("y", ["a", "b"], "lift", parameters={"duration": 0.1}, after="x")
            .build())
    runner, interfaces, fired = run(task, duration=1.5)
    assert names(fired).count("task.restart") >= 3
    assert not runner.finished


def test_the_log_holds_the_net_and_every_firing(tmp_path):
    from mcaframe.log import Recorder
    from mcaframe.log import open as open_log

    task = TaskBuilder("logged").subtask("x", "a", "wait").build()
    root, runner, _ = build_world(plan_task(task, CATALOGUE).task_net)
    plan = root.compile()
    path = tmp_path / "run.mcap"
    with Recorder(str(path), plan) as recorder:
        Executor(plan, rates=100.0, clock="sim", print_table=False,
                 observers=[recorder]).run(duration=0.5)
    log = open_log(str(path))
    topics = set(log.topics)
    assert {"/world/tasks/task_net", "/world/tasks/firings"} <= topics
    nets = [m for _, m in log.read_json("/world/tasks/task_net")]
    assert nets[0]["version"] == 1 and "<pnml" in nets[0]["pnml"]
    firings = [m["transition"] for _, m in log.read_json("/world/tasks/firings")]
    assert firings == ["x.start", "x.completed", "task.finish"]
