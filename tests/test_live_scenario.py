"""Operator commands of fetch-and-place through the live view: the right arm's task interface
cancels its running grasp (the task net retries it, as its on_failure says) and restarts it
from its first step, and refuses where no action runs."""

from __future__ import annotations

import threading
import time

import pytest

from mcaframe.executor import Executor
from mcaframe.groups.scenarios.common.run import compile_group
from mcaframe.groups.scenarios.fetch_and_place.scenario import build
from mcaframe.live import Live, LiveError


def call(live, service, **request):
    import json

    return live.services.call(service, 3, json.dumps(request).encode())


def test_cancel_ends_the_grasp_as_failed_and_the_net_retries():
    root, parts = build(1)
    plan = compile_group(root)
    runner = parts["runner"]
    arm = parts["robot"].find("right_arm/task/interface")
    live = Live(plan, port=0)
    assert {"/mcaframe/task/cancel", "/mcaframe/task/restart"} <= set(live.services.handlers)
    executor = Executor(plan, 100.0, "sim", observers=[live], print_table=False,
                        handle_signals=False, log=lambda line: None)
    run = threading.Thread(target=executor.run, kwargs={"duration": 60.0})
    run.start()
    try:
        with pytest.raises(LiveError, match="several modules offer 'cancel'"):
            call(live, "/mcaframe/task/cancel")  # both arms do: the operator names one
        with pytest.raises(LiveError, match="nothing to cancel"):
            call(live, "/mcaframe/task/cancel", module=arm.path)
        _wait_until(lambda: arm.running and arm.action == "grasp")
        restarted = call(live, "/mcaframe/task/restart", module=arm.path)
        cancelled = call(live, "/mcaframe/task/cancel", module=arm.path)
        _wait_until(lambda: len(runner.failures) == 1 and arm.running)
        failure = dict(runner.failures[0])
    finally:
        executor.stop("test over")
        run.join(30)
    assert restarted == {"module": arm.path, "command": "restart",
                         "result": {"action": "grasp", "step": "look"}}
    assert cancelled["result"]["action"] == "grasp"
    assert cancelled["result"]["step"] == "back_off"  # the gripper opens, the hand backs off
    assert (failure["subtask"], failure["subsystem"], failure["failure"]) == \
        ("grasp", "right_arm", 6.0)  # FAIL_CANCELLED; the net answered with its retry
    steps = [step for _, step in arm.skills.history]
    assert steps.count("look") == 3  # the first attempt, its restart, the retry
    assert "back_off" in steps


def _wait_until(predicate, timeout_s: float = 30.0):
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, "condition not reached"
        time.sleep(0.005)
