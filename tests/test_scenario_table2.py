"""Scenario table2: the paper's Table 2 net gating three task-executing subsystems."""

from __future__ import annotations

import pytest

from mcaframe.groups.scenarios.common.run import run_scenario
from mcaframe.groups.scenarios.table2 import scenario as table2
from mcaframe.nets import load_net


@pytest.fixture(scope="module")
def verdict():
    return table2.run(sim=True, seed=1, quiet=True)


def test_every_transition_fires_and_no_group_runs_while_ready(verdict):
    metrics = verdict["metrics"]
    assert verdict["success"], verdict["reason"]
    assert verdict["reason"] == ""
    assert metrics["transitions_fired"] == 10
    assert all(metrics["transition_counts"][str(n)] >= 1 for n in range(1, 11))
    assert metrics["violations"] == 0
    assert metrics["late_activations"] == 0  # activation effective at the next cycle boundary
    assert metrics["judged_cycles"] == pytest.approx(verdict["duration_s"] * 100, abs=3)
    assert metrics["missed_events"] == {}


def test_firing_order_is_a_legal_run_of_the_net_and_matches_the_work_done(verdict):
    state = load_net("table2").new_state()
    for name in verdict["firings"]:
        state.fire(name)  # raises if the scenario's order were impossible in the net
    assert state.marking.tokens == load_net("table2").initial_marking.tokens  # all ready
    counts = verdict["metrics"]["transition_counts"]
    done = verdict["metrics"]["tasks_completed"]
    # a task of A is started by 4, 7, 9, 10 and completed by 1
    assert done["a"] == counts["1"] == counts["4"] + counts["7"] + counts["9"] + counts["10"]
    assert done["b"] == counts["2"] == counts["5"] + counts["7"] + counts["8"] + counts["10"]
    assert done["c"] == counts["3"] == counts["6"] + counts["8"] + counts["9"] + counts["10"]
    assert 0.2 <= verdict["metrics"]["task_length_min_s"] <= verdict["metrics"][
        "task_length_max_s"] <= 1.5


def test_runs_are_deterministic_per_seed(verdict):
    again = table2.run(sim=True, seed=1, quiet=True)
    other = table2.run(sim=True, seed=2, quiet=True)
    assert again["firings"] == verdict["firings"]
    assert again["duration_s"] == verdict["duration_s"]
    assert other["success"]
    assert other["firings"] != verdict["firings"]


def test_the_monitor_catches_groups_that_are_not_gated_by_the_net():
    root, parts = table2.build(seed=1)
    root.gates.clear()  # the subsystems now ignore the net
    plan = root.compile()
    run_scenario(plan, nets=[parts["coordination"]], done=lambda: False, duration=3.0,
                 quiet=True)
    assert parts["monitor"].violations > 0


def test_a_too_short_run_is_reported_not_passed():
    short = table2.run(sim=True, seed=1, duration=1.0, quiet=True)
    assert short["success"] is False
    assert "never fired" in short["reason"]


def test_a_recorded_run_holds_the_net_its_firings_and_every_module(tmp_path):
    import mcaframe.log

    path = tmp_path / "table2.mcap"
    result = table2.run(sim=True, seed=1, quiet=True, record=str(path))
    log = mcaframe.log.open(str(path))
    try:
        firings = log.read_json("/table2/coordination/firings")
        assert [obj["transition"] for _, obj in firings] == result["firings"]
        assert log.firings() == len(result["firings"])
        assert "table2" in log.net_pnml
        assert log.config["scenario"] == "table2"
        assert log.duration_s == pytest.approx(result["duration_s"], abs=0.02)
    finally:
        log.close()
