"""Scenario fetch-and-place on the simulated clock, run by the planner on the shipped task
nets/tasks/fetch_and_place.toml: the hand-over, the drive, the placing, a slipped grasp
retried, slips that end in the safe state, a crate put on the planned path that the lasers
find and the navigator drives round, and a CAN board that stops answering mid-grasp. The
variants run through the CLI as a user would ask for them."""

from __future__ import annotations

import json

import pytest

from mcaframe.cli import main
from mcaframe.errors import TargetError
from mcaframe.groups.scenarios.fetch_and_place import scenario as fetch

NOMINAL = ["look.start", "look.completed", "grasp.start", "grasp.completed", "sync.leave.start",
           "look_table.completed", "drive.completed", "place.start", "place.completed",
           "task.finish"]
RETRIED = ["grasp.start", "grasp.retry_1"]  # a failed grasp, then the retry's start


def _cli(capsys, *options: str) -> tuple[int, dict]:
    code = main(["run", "armar", "--scenario", "fetch-and-place", "--sim", "--json", *options])
    return code, json.loads(capsys.readouterr().out)


@pytest.fixture(scope="module")
def nominal():
    return fetch.run(sim=True, seed=1, quiet=True)


def test_bottle_is_placed_on_target_without_touching_anything(nominal):
    metrics = nominal["metrics"]
    assert nominal["success"], nominal["reason"]
    assert nominal["reason"] == ""
    assert metrics["bottle_on_table"] is True
    assert metrics["placement_error_m"] <= 0.03
    assert metrics["placement_error_m"] <= 0.01  # what the run achieves, with margin
    assert metrics["min_clearance_m"] > 0.0
    assert metrics["grasp_attempts"] == 1 and metrics["failed_grasps"] == 0
    assert metrics["final_phase"] == "finished"
    assert metrics["missed_events"] == {}
    # the lasers saw the person, who is in no prior map: the grid took them in
    assert metrics["map_cells_added"] > 0
    assert metrics["replans"] == 0  # nothing new on the planned path
    assert metrics["subtasks_done"] == ["drive", "grasp", "look", "look_table", "place"]
    assert metrics["net_version"] == 1 and metrics["task_replans"] == 0
    assert metrics["subsystem_failures"] == []


def test_firing_order_is_the_scenarios_intent(nominal):
    assert nominal["firings"] == NOMINAL
    assert 10.0 < nominal["duration_s"] < fetch.DEFAULT_DURATION_S


def test_one_slip_is_retried_and_the_task_succeeds(capsys):
    code, result = _cli(capsys, "--slips", "1")
    assert code == 0 and result["success"], result["reason"]
    assert result["firings"] == NOMINAL[:2] + RETRIED + NOMINAL[2:]
    metrics = result["metrics"]
    (failure,) = metrics["subsystem_failures"]
    assert (failure["subtask"], failure["subsystem"], failure["why"]) == \
        ("grasp", "right_arm", "nothing held")
    assert metrics["grasp_attempts"] == 2 and metrics["failed_grasps"] == 1
    assert metrics["bottle_on_table"] is True and metrics["placement_error_m"] <= 0.03


def test_three_slips_end_in_the_nets_safe_state_and_the_verdict_says_why():
    result = fetch.run(sim=True, seed=1, quiet=True, slips=3)
    assert result["firings"] == NOMINAL[:2] + RETRIED + ["grasp.start", "grasp.fail",
                                                         "task.abort"]
    assert result["success"] is False
    assert result["reason"].startswith("the task net ended in its safe state 'task.aborted' "
                                       "after 'task.abort': subtask 'grasp' failed on "
                                       "right_arm (nothing held)")
    assert "the grasp failed 2 of 2 times" in result["reason"]
    assert "slipped" in result["reason"] and "2 of 3 injected slips" in result["reason"]
    metrics = result["metrics"]
    assert metrics["grasp_attempts"] == 2 and metrics["failed_grasps"] == 2
    assert metrics["bottle_holder"] == "person"  # nothing was dropped
    assert metrics["final_phase"] == "aborted" and metrics["safe_state"] is True
    assert metrics["right_arm_braked_joints"] == 7  # the net's abort braked the arm


def test_crate_on_the_planned_path_is_mapped_and_driven_round(capsys):
    code, result = _cli(capsys, "--unmapped-obstacle")
    assert code == 0 and result["success"], result["reason"]
    metrics = result["metrics"]
    crate = metrics["crate"]
    assert crate["path_clearance_m"] < 0.0  # the path being driven ran into the crate
    assert crate["cells_mapped"] > 0  # the lasers found it and the grid took it in
    assert metrics["replans"] >= 1
    # measured against the true shapes, the crate among them: never touched
    assert metrics["min_clearance_m"] > 0.0
    assert result["firings"] == NOMINAL
    assert metrics["placement_error_m"] <= 0.03


def test_scenario_options_are_checked(capsys):
    assert main(["run", "armar", "--scenario", "fetch-and-place", "--sim",
                 "--slips", "-1"]) == 1
    assert "--slips" in capsys.readouterr().err
    with pytest.raises(TargetError, match="slips must be a whole number"):
        fetch.run(slips=1.5)


def test_board_that_stops_answering_mid_grasp_ends_in_the_nets_safe_state():
    result = fetch.run(sim=True, seed=1, quiet=True, fault="right_arm_board")
    metrics = result["metrics"]
    assert result["success"] is False
    # the arm's interface fails the grasp on the driver's fault; its retry fails at once
    assert result["firings"] == NOMINAL[:2] + RETRIED + ["grasp.start", "grasp.fail",
                                                         "task.abort"]
    assert [f["why"] for f in metrics["subsystem_failures"]] == ["driver fault"] * 2
    assert metrics["final_phase"] == "aborted"
    assert metrics["safe_state"] is True  # every subsystem gated back to ready
    assert "safe state 'task.aborted'" in result["reason"]
    assert "subtask 'grasp' failed on right_arm (driver fault)" in result["reason"]
    assert "board 2" in result["reason"] and "STALE" in result["reason"]
    # detected within the driver's stale limit (10 cycles at 100 Hz) of the injection; the
    # run then holds the safe state for 0.5 s, in which the net's abort brakes the arm: the
    # 4 joints on healthy boards report DISABLED, the 3 on the silent board 2 cannot
    hold = fetch.SAFE_STATE_HOLD_S
    assert 0.0 < result["duration_s"] - hold - metrics["fault_injected_at_s"] <= 0.2
    assert metrics["right_arm_braked_joints"] == 4
    assert metrics["bottle_holder"] == "person"


def test_the_fault_run_is_repeatable():
    first = fetch.run_board_fault(sim=True, seed=1, quiet=True)
    again = fetch.run_board_fault(sim=True, seed=1, quiet=True)
    assert first["firings"] == again["firings"]
    assert first["duration_s"] == again["duration_s"]
    assert first["metrics"]["fault_injected_at_s"] == again["metrics"]["fault_injected_at_s"]
    assert first["reason"] == again["reason"]


def test_unknown_fault_is_refused():
    with pytest.raises(TargetError, match="unknown fault"):
        fetch.run(fault="meteor")
