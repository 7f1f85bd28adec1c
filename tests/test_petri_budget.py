"""Analysis budgets: states, memory and time each end exploration with a partial report that
names the budget; `mcaframe net check` prints it and exits 3; big safe nets answer quickly."""

from __future__ import annotations

import itertools
import json
import tracemalloc

import pytest

from mcaframe.cli import main
from mcaframe.nets.bench import ring_net, toggles_net
from mcaframe.petri import Budget, BudgetError, NetBuilder, analyse
from mcaframe.petri.budget import default_max_memory
from mcaframe.petri.pnml import write_pnml


def run_json(capsys, argv):
    code = main(argv)
    return code, json.loads(capsys.readouterr().out)


def test_ring_of_2000_places_is_answered_in_full(tmp_path, capsys):
    # read as P/T, as files from other tools are: explored as bit sets, no coverability walk
    path = tmp_path / "ring.pnml"
    write_pnml(ring_net(2000), path)
    code, report = run_json(capsys, ["net", "check", str(path), "--json"])
    assert code == 0 and report["result"] == "OK" and report["complete"] is True
    assert report["mode"] == "pt"
    assert report["states"] == 2000 and report["edges"] == 2000
    assert report["live"] is True and report["reversible"] is True
    assert report["safe"] is True and report["bounded"] is True
    assert report["p_invariants"] == [{f"p{i}": 1 for i in range(2000)}]
    assert report["t_invariants"] == [{f"t{i}": 1 for i in range(2000)}]


def test_ring_as_ce_net_beyond_64_places_matches_its_small_twin():
    report = analyse(ring_net(300, mode="ce"))
    assert report.states == 300 and report.graph.encoding == "packed"
    assert report.live and report.reversible and report.safe and report.ok
    assert report.deadlocks == [] and report.dead_transitions == []


def test_thousand_toggles_stop_at_the_memory_budget_and_say_so(tmp_path, capsys):
    path = tmp_path / "toggles.pnml"
    write_pnml(toggles_net(1000), path)
    budget = 40 << 20  # the net's structure alone takes 36 MB of analysis arrays
    assert main(["net", "check", str(path), "--max-memory", "40M"]) == 3
    out = capsys.readouterr().out
    assert "result: INCOMPLETE: stopped at the memory budget (40.0 MiB)" in out
    assert "raise it (--max-memory)" in out
    code, report = run_json(capsys, ["net", "check", str(path), "--max-memory", "40M",
                                     "--json"])
    assert code == 3 and report["result"] == "INCOMPLETE" and report["ok"] is False
    assert report["stopped_by"] == "memory" and report["complete"] is False
    assert report["budget"]["max_memory"] == budget
    assert budget // 2 < report["memory_bytes"] <= budget
    assert report["states"] > 1000 and report["expanded"] < report["states"]
    # nothing the partial graph cannot decide is claimed
    assert report["live"] is None and report["reversible"] is None
    assert report["dead_transitions"] is None and report["safe"] is None
    assert report["deadlocks"] == [] and report["failures"] == []


def test_memory_estimate_bounds_what_the_analysis_really_allocates():
    budget = 4 << 20
    net = toggles_net(200)
    tracemalloc.start()
    try:
        report = analyse(net, max_memory=budget)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert report.stopped_by == "memory"
    assert report.graph.memory_bytes <= budget
    assert peak <= budget
    assert peak > budget // 3  # and the estimate is not wildly pessimistic


def test_state_budget_from_the_cli(capsys):
    code = main(["net", "check", "table2", "--max-states", "5"])
    assert code == 3
    out = capsys.readouterr().out
    assert "reachable markings: at least 5" in out
    assert "state budget (5 markings)" in out and "--max-states" in out


def test_time_budget_stops_exploration_with_a_fake_clock():
    ticks = itertools.count()

    def clock():
        return float(next(ticks))  # one second per reading: the budget lasts a few states

    report = analyse(toggles_net(100), timeout=20, clock=clock)
    assert report.stopped_by == "time" and not report.complete
    assert 1 < report.states < 10_000
    assert "time budget (20 s)" in report.format_text()


def test_deadlock_in_a_partial_exploration_is_real_and_fails(tmp_path, capsys):
    net = (NetBuilder("early_end").place("start", initial=1).place("dead")
           .transition("die", ["start"], ["dead"]))
    for i in range(12):
        net.place(f"off{i}").place(f"on{i}")
        net.transition(f"up{i}", [f"off{i}"], [f"on{i}"])
        net.transition(f"down{i}", [f"on{i}"], [f"off{i}"])
    net.transition("spread", ["start"], [f"off{i}" for i in range(12)])
    path = tmp_path / "early_end.pnml"
    write_pnml(net.build(), path)
    code, report = run_json(capsys, ["net", "check", str(path), "--max-states", "50",
                                     "--json"])
    assert report["complete"] is False and report["stopped_by"] == "states"
    assert report["deadlocks"] == [["die"]] and report["failures"] == ["deadlock"]
    assert code == 1 and report["result"] == "FAILED"


@pytest.mark.parametrize("argv, message", [
    (["--timeout", "nan"], "positive, finite number of seconds"),
    (["--timeout", "-1"], "positive, finite number of seconds"),
    (["--max-memory", "12X"], "not a size"),
    (["--max-memory", "0"], "at least 1 byte"),
    (["--max-states", "0"], "at least 1"),
])
def test_bad_budget_options_are_usage_errors(capsys, argv, message):
    with pytest.raises(SystemExit) as exit_info:
        main(["net", "check", "table2", *argv])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err


def test_budget_options_accept_units_and_none(capsys):
    code, report = run_json(capsys, ["net", "check", "table2", "--max-memory", "1.5GiB",
                                     "--timeout", "none", "--max-states", "none", "--json"])
    assert code == 0
    assert report["budget"] == {"max_states": None, "max_memory": 3 << 29, "timeout": None}


def test_default_budget_survives_the_machine():
    budget = Budget.make()
    assert budget.max_memory == default_max_memory() <= 2 << 30
    assert budget.max_states is not None and budget.timeout is not None


@pytest.mark.parametrize("kwargs", [{"max_states": 0}, {"max_memory": -5},
                                    {"timeout": float("inf")}, {"timeout": 0},
                                    {"max_states": 2.5}])
def test_bad_budgets_in_python_are_project_errors(kwargs):
    with pytest.raises(BudgetError):
        analyse(toggles_net(2), **kwargs)
