"""Task files run on ARMAR in the fetch-and-place world, through the CLI as a user would
(`mcaframe run armar --task FILE --sim --json`): the paper's fetch-and-place with a slipped
grasp retried, a hand-over between the hands from a TOML file alone, and a failure without a
policy replanned (other arm, then look again), with every net and swap in the MCAP log."""

from __future__ import annotations

import json

from mcaframe.cli import main
from mcaframe.nets.tasks import task_file

SCENARIO_KEYS = {"scenario", "success", "metrics", "firings", "duration_s", "reason"}


def _run(capsys, name: str, *options: str) -> tuple[int, dict]:
    code = main(["run", "armar", "--task", str(task_file(name)), "--sim", "--json", *options])
    return code, json.loads(capsys.readouterr().out)


def _in_order(firings: list[str], *names: str) -> bool:
    positions = [firings.index(n) for n in names]
    return positions == sorted(positions)


def test_fetch_and_place_retries_a_slipped_grasp_and_places_the_bottle(capsys):
    code, result = _run(capsys, "fetch_and_place", "--slips", "1")
    assert SCENARIO_KEYS <= set(result)
    assert code == 0 and result["success"], result["reason"]
    assert result["scenario"] == "fetch_and_place" and result["reason"] == ""
    metrics = result["metrics"]
    assert metrics["task_state"] == "done"
    assert metrics["bottle_holder"] == "support"
    assert metrics["placement_error_m"] <= 0.03  # the hand-written scenario's criterion
    assert metrics["min_clearance_m"] > 0.0
    assert metrics["grasp_attempts"] == 2 and metrics["failed_grasps"] == 1
    assert metrics["replans"] == 0 and metrics["net_version"] == 1
    firings = result["firings"]
    assert firings.count("grasp.start") == 2 and "grasp.retry_1" in firings
    assert _in_order(firings, "grasp.retry_1", "grasp.completed", "sync.leave.start",
                     "drive.completed", "place.start", "place.completed", "task.finish")
    assert 10.0 < result["duration_s"] < 90.0


def test_the_bottle_goes_from_the_right_hand_to_the_left_and_is_placed_with_it(capsys):
    code, result = _run(capsys, "hand_over")
    assert code == 0 and result["success"], result["reason"]
    metrics = result["metrics"]
    assert metrics["handovers"] == 1
    assert metrics["bottle_holder"] == "support"
    assert metrics["placement_error_m"] <= 0.03
    assert metrics["min_clearance_m"] > 0.0
    firings = result["firings"]
    # the left hand takes it before the right one lets go; the head watches the place
    assert _in_order(firings, "present.completed", "take.start", "take.completed",
                     "let_go.start", "let_go.completed", "drive.start", "sync.place.start",
                     "place.completed", "task.finish")
    assert "place.start" not in firings  # place and watch_place start in one transition


def test_a_grasp_failure_without_a_policy_aborts_without_a_replanner(capsys):
    code, result = _run(capsys, "fetch_any_arm", "--slips", "1")
    assert code == 1 and not result["success"]
    assert result["metrics"]["task_state"] == "aborted"
    assert "task.aborted" in result["reason"] and "'grasp' failed on right_arm" in \
        result["reason"]
    assert result["firings"][-1] == "task.abort"


def test_a_failed_grasp_is_replanned_verified_swapped_and_logged(capsys, tmp_path):
    from mcaframe.log import open as open_log

    path = tmp_path / "replan.mcap"
    code, result = _run(capsys, "fetch_any_arm", "--slips", "1", "--replan",
                        "--record", str(path))
    assert code == 0 and result["success"], result["reason"]
    metrics = result["metrics"]
    # the right hand slipped: the left arm was tried, could not reach the offered bottle,
    # so the right arm went again after the head looked again, approaching from further away
    assert [(d["subsystem"], d["choice"]) for d in metrics["replan_decisions"]] == [
        ("right_arm", "other_arm"), ("left_arm", "reperceive")]
    assert [f["failure"] for f in metrics["subsystem_failures"]] == [2.0, 1.0]
    assert metrics["replans"] == 2 and metrics["net_version"] == 3
    assert metrics["bottle_holder"] == "support" and metrics["placement_error_m"] <= 0.03
    assert _in_order(result["firings"], "grasp_look.start", "grasp_look.completed",
                     "grasp.completed", "place.completed", "task.finish")

    log = open_log(str(path))
    nets = [m for _, m in log.read_json("/task_world/tasks/task_net")]
    assert [n["version"] for n in nets] == [1, 2, 3]
    assert "grasp_look" in nets[2]["subtasks"] and "grasp_look" not in nets[1]["subtasks"]
    assert "left_arm.ready" in nets[1]["pnml"]
    swaps = [m for _, m in log.read_json("/task_world/tasks/swaps")]
    assert [(s["kind"], s["from"], s["to"]) for s in swaps] == [("swap", 1, 2), ("swap", 2, 3)]
    assert all("replanned after 'grasp' failed" in s["reason"] for s in swaps)
    versions = {m["version"] for _, m in log.read_json("/task_world/tasks/firings")}
    assert versions == {1, 2, 3}


def test_a_replan_in_the_background_lands_at_a_set_cycle_and_still_succeeds(capsys):
    from mcaframe.groups.scenarios.tasks.run import BACKGROUND_SWAP_CYCLES

    code, result = _run(capsys, "fetch_any_arm", "--slips", "1", "--replan",
                        "--replan-in-background")
    assert code == 0 and result["success"], result["reason"]
    metrics = result["metrics"]
    # the same decisions as replanned in the cycle; each swap a fixed number of cycles (10 ms
    # each) after its failure, whatever the planner's thread took
    assert [(d["subsystem"], d["choice"]) for d in metrics["replan_decisions"]] == [
        ("right_arm", "other_arm"), ("left_arm", "reperceive")]
    failed = [f["t"] for f in metrics["subsystem_failures"]]
    swapped = [s["t"] for s in metrics["replan_swaps"]]
    assert [(s["from"], s["to"]) for s in metrics["replan_swaps"]] == [(1, 2), (2, 3)]
    assert [round(s - f, 6) for f, s in zip(failed, swapped, strict=True)] == \
        [round(BACKGROUND_SWAP_CYCLES * 0.01, 6)] * 2
    assert metrics["bottle_holder"] == "support" and metrics["placement_error_m"] <= 0.03


def test_background_replanning_needs_replanning(capsys):
    code = main(["run", "armar", "--task", str(task_file("fetch_any_arm")), "--sim", "--json",
                 "--replan-in-background"])
    assert code != 0
    assert "--replan-in-background needs --replan" in capsys.readouterr().err
