"""A task runner's operator commands through a live view's services: cancel or restart the
running subtask, cancel, reorder or insert pending ones; each verified before it applies,
refusals answered with the verification's reasons, every call and answer in the log."""

from __future__ import annotations

import json
import threading

import pytest
from task_samples import CATALOGUE, build_world

from mcaframe.errors import CommandRefused
from mcaframe.executor import Executor, PacedSimClock
from mcaframe.live import Live, LiveError
from mcaframe.log import Recorder
from mcaframe.log import open as open_log
from mcaframe.task import TaskBuilder, plan_task
from mcaframe.task.runner import DONE_STATE


def call(live, service, **request):
    return live.services.call(service, 7, json.dumps(request).encode())


def _task():
    return (TaskBuilder("three")
            .subtask("first", "b", "wait", parameters={"duration": 8.0})
            .subtask("second", "a", "wait", parameters={"duration": 0.2}, after="first")
            .subtask("third", "c", "wait", parameters={"duration": 0.2}, after="second")
            .subtask("fourth", "c", "drive_to", parameters={"goal": "table", "duration": 0.2},
                     after="second")
            .build())


def test_operator_edits_of_a_running_task_are_verified_applied_and_logged(tmp_path):
    root, runner, interfaces = build_world(plan_task(_task(), CATALOGUE).task_net)
    plan = root.compile()
    path = tmp_path / "run.mcap"
    recorder = Recorder(str(path), plan)
    live = Live(plan, port=0, recorder=recorder)
    services = set(live.services.handlers)
    assert {f"/mcaframe/task/{name}" for name in ("cancel_current", "restart_current", "drop",
                                                  "reorder", "insert")} <= services
    executor = Executor(plan, 100.0, PacedSimClock(4.0), observers=[recorder, live],
                        print_table=False, handle_signals=False, log=lambda line: None)
    done = threading.Event()
    run = threading.Thread(target=lambda: (executor.run(duration=20.0), done.set()))
    run.start()
    answers, refusals = {}, {}
    try:
        _wait_until(lambda: interfaces["b"].started)  # "first" runs (8 s of simulated time)
        answers["restart"] = call(live, "/mcaframe/task/restart_current")
        for name, request in {
            "reorder_cycle": ("/mcaframe/task/reorder", {"name": "second", "after": ["third"]}),
            "drop_running": ("/mcaframe/task/drop", {"name": "first"}),
            "unknown_action": ("/mcaframe/task/insert", {"subtask": {
                "name": "fly", "subsystem": "a", "action": "fly"}}),
            "bad_argument": ("/mcaframe/task/reorder", {"name": "second", "after": "first"}),
            "no_name": ("/mcaframe/task/insert", {"subtask": {"subsystem": "a"}}),
        }.items():
            with pytest.raises(LiveError) as refused:
                call(live, request[0], **request[1])
            refusals[name] = str(refused.value)
        answers["drop"] = call(live, "/mcaframe/task/drop", name="third")
        answers["insert"] = call(live, "/mcaframe/task/insert", subtask={
            "name": "look", "subsystem": "b", "action": "wait",
            "parameters": {"duration": 0.1}, "after": ["second"]}, before=["fourth"])
        answers["reorder"] = call(live, "/mcaframe/task/reorder", name="look", after=["first"])
        answers["cancel_current"] = call(live, "/mcaframe/task/cancel_current", name="first")
        assert done.wait(30.0)
    finally:
        executor.stop("test over")
        run.join(30)
        live.close()
        recorder.close()

    for key in ("restart", "drop", "insert", "reorder", "cancel_current"):
        assert answers[key]["result"]["applied"] is True, answers[key]
    versions = [answers[k]["result"]["net_version"]
                for k in ("restart", "drop", "insert", "reorder", "cancel_current")]
    assert versions == [2, 3, 4, 5, 6]
    assert "in a cycle: second -> third -> second" in refusals["reorder_cycle"]
    assert "'first': it is running" in refusals["drop_running"]
    assert "edit refused" in refusals["unknown_action"]
    assert "subsystem 'a' has no action 'fly'" in refusals["unknown_action"]
    assert "'after' must be a list of strings" in refusals["bad_argument"]
    assert "needs a \"name\"" in refusals["no_name"]
    # the effects: "first" restarted once, then dropped; "third" never ran; "look" did,
    # after "first" was gone and before "fourth"
    assert runner.state == DONE_STATE and runner.edits == 5
    assert len(interfaces["b"].started) == 3  # first, its restart, then look
    assert interfaces["c"].started and all(a == "drive_to" for _, a, _ in interfaces["c"].started)
    assert [s.name for s in runner.task_net.task.subtasks] == ["second", "fourth", "look"]
    look_start = interfaces["b"].started[-1][0]
    fourth_start = interfaces["c"].started[0][0]
    assert fourth_start >= look_start + 0.1 - 1e-9
    assert interfaces["a"].started[0][0] < 8.0  # "second" did not wait for "first"'s 8 s

    with open_log(path) as log:
        operator = [json.loads(d) for _, _, d in log.messages("/mcaframe/operator")]
        swaps = [json.loads(d) for _, _, d in log.messages("/world/tasks/swaps")]
    requests = [o["request"].rsplit("/", 1)[-1] for o in operator]
    assert requests.count("insert") == 3 and requests.count("reorder") == 3
    assert all(("answer" in o) != ("error" in o) for o in operator)
    assert sum("answer" in o for o in operator) == 5
    assert [s["kind"] for s in swaps].count("swap") == 5
    assert any(s["kind"] == "edit-refused" for s in swaps)


def test_a_runner_command_outside_a_running_task_is_refused():
    root, runner, _ = build_world(plan_task(_task(), CATALOGUE).task_net)
    commands = runner.operator_commands()
    with pytest.raises(CommandRefused, match="'name' must be a string"):
        commands["drop"].checked("drop", {"name": 3})
    with pytest.raises(CommandRefused, match="0 subtasks run now"):
        commands["restart_current"]()  # not started: nothing runs
    with pytest.raises(CommandRefused, match="'nope' is not running \\(no such subtask"):
        commands["cancel_current"](name="nope")


def _wait_until(predicate, timeout_s: float = 30.0):
    import time

    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, "condition not reached"
        time.sleep(0.005)
