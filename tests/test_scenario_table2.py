"""Scenario table2: the paper's Table 2 experiment, run through the planner from
nets/tasks/table2.toml, three task-executing subsystems gated by the compiled net."""

from __future__ import annotations

import json

import pytest

from mcaframe.cli import main
from mcaframe.groups.scenarios.common.run import run_scenario
from mcaframe.groups.scenarios.table2 import scenario as table2
from mcaframe.groups.scenarios.table2 import world
from mcaframe.groups.scenarios.tasks.run import run_task
from mcaframe.nets import load_net
from mcaframe.nets.tasks import task_file
from mcaframe.task import read_task


@pytest.fixture(scope="module")
def verdict():
    return table2.run(sim=True, seed=1, quiet=True)


def test_every_transition_fires_and_no_group_runs_while_not_active(verdict):
    metrics = verdict["metrics"]
    assert verdict["success"], verdict["reason"]
    assert verdict["reason"] == "" and verdict["scenario"] == "table2"
    assert metrics["transitions_fired"] == 10
    assert all(metrics["transition_counts"][str(n)] >= 1 for n in range(1, 11))
    assert all(n >= 1 for n in metrics["subtask_starts"].values())
    assert metrics["violations"] == 0
    assert metrics["late_activations"] == 0  # activation effective at the next cycle boundary
    assert metrics["judged_cycles"] == pytest.approx(verdict["duration_s"] * 100, abs=3)
    assert all(metrics["ticks"][s] > 0 for s in "abc")
    assert metrics["missed_events"] == {}
    assert metrics["rounds"] >= 1 and metrics["task_state"] == "running"  # it repeats


def test_the_firings_are_a_legal_run_of_the_papers_net_and_match_the_work_done(verdict):
    """Relabelled by the paper's numbers, the planner's firings are a run of the hand-written
    Table 2 net, which is back at all-ready after every round."""
    task_net = world.build(read_task(task_file("table2")))[1]["report"].task_net
    numbers = world.table2_numbers(task_net)
    paper = load_net("table2")
    state = paper.new_state()
    for name in verdict["firings"]:
        if name == "task.restart":
            assert state.marking.tokens == paper.initial_marking.tokens  # all ready
        else:
            state.fire(numbers[name])  # raises if impossible in the paper's net
    counts = verdict["metrics"]["transition_counts"]
    done = verdict["metrics"]["tasks_completed"]
    assert done["a"] == counts["1"] >= 4 and done["b"] == counts["2"] and done["c"] == counts["3"]
    # a task of A is started by 4, 7, 9, 10; the run may stop right after a new 4
    assert counts["4"] + counts["7"] + counts["9"] + counts["10"] - done["a"] in (0, 1)
    assert counts["5"] + counts["7"] + counts["8"] + counts["10"] == done["b"]
    assert 0.2 <= verdict["metrics"]["task_length_min_s"] <= verdict["metrics"][
        "task_length_max_s"] <= 1.5


def test_runs_are_deterministic_per_seed(verdict):
    again = table2.run(sim=True, seed=1, quiet=True)
    other = table2.run(sim=True, seed=2, quiet=True)
    assert again["firings"] == verdict["firings"]
    assert again["duration_s"] == verdict["duration_s"]
    assert other["success"]
    assert other["duration_s"] != verdict["duration_s"]  # other task lengths


def test_the_scenario_and_the_task_file_give_the_same_verdict(verdict, capsys):
    code = main(["run", "armar", "--task", str(task_file("table2")), "--sim", "--json"])
    by_file = json.loads(capsys.readouterr().out)
    assert code == 0 and by_file["success"]
    assert by_file["firings"] == verdict["firings"]
    assert {k: v for k, v in by_file["metrics"].items() if k not in ("wall_s", "timing")} == {
        k: v for k, v in verdict["metrics"].items() if k not in ("wall_s", "timing")}


def test_the_monitor_catches_groups_that_are_not_gated_by_the_net():
    root, parts = world.build(read_task(task_file("table2")))
    root.gates.clear()  # the subsystems now ignore the net
    plan = root.compile()
    run_scenario(plan, nets=[parts["runner"]], done=lambda: False, duration=3.0, quiet=True)
    assert parts["monitor"].violations > 0


def test_a_too_short_run_is_reported_not_passed():
    short = table2.run(sim=True, seed=1, duration=1.0, quiet=True)
    assert short["success"] is False
    assert "transitions never fired: " in short["reason"] and "sync.abc.start (10)" in \
        short["reason"]


def test_a_failing_subsystem_aborts_into_the_safe_state_and_fails_the_run(tmp_path):
    text = task_file("table2").read_text().replace(
        'subsystem = "b"\naction = "work"\n',
        'subsystem = "b"\naction = "work"\nparameters = { shortest = 1.0, longest = 0.5 }\n', 1)
    path = tmp_path / "inverted.toml"
    path.write_text(text)
    result = run_task(path, quiet=True)
    assert result["success"] is False
    assert result["metrics"]["task_state"] == "aborted"
    assert "subtask 'b' failed on b with code 1" in result["reason"]
    assert result["metrics"]["violations"] == 0


def test_a_recorded_run_holds_the_net_its_firings_and_every_module(tmp_path):
    import mcaframe.log

    path = tmp_path / "table2.mcap"
    result = table2.run(sim=True, seed=1, quiet=True, record=str(path))
    log = mcaframe.log.open(str(path))
    try:
        firings = log.read_json("/table2/coordination/firings")
        assert [obj["transition"] for _, obj in firings] == result["firings"]
        assert log.firings() == len(result["firings"])
        assert "task_table2" in log.net_pnml
        assert log.config["task"] == "table2"
        assert log.duration_s == pytest.approx(result["duration_s"], abs=0.02)
    finally:
        log.close()
