"""The Table 2 experiment as a task (nets/tasks/table2.toml): it checks live and safe, runs in
its world, and its compiled net behaves as the paper's hand-written Table 2 net."""

from __future__ import annotations

import json

import pytest

from mcaframe.cli import main
from mcaframe.errors import TargetError
from mcaframe.groups.scenarios.table2 import world
from mcaframe.groups.scenarios.table2.catalogue import catalogue
from mcaframe.groups.scenarios.tasks.worlds import world_for
from mcaframe.nets import load_net
from mcaframe.nets.tasks import task_file, task_names
from mcaframe.petri.reachability import reachability_graph
from mcaframe.task import TaskRejected, parse_task, plan_task, read_task

PAPER_PLACES = {"a": "A", "b": "B", "c": "C"}


@pytest.fixture(scope="module")
def report():
    return plan_task(read_task(task_file("table2")), catalogue())


def test_the_shipped_task_checks_live_safe_and_without_deadlocks(capsys):
    assert "table2" in task_names()
    code = main(["task", "check", str(task_file("table2")), "--json"])
    checked = json.loads(capsys.readouterr().out)
    assert code == 0, checked["problems"]
    assert checked["live"] is True and checked["safe"] is True
    assert checked["deadlocks"] == [] and checked["problems"] == []
    assert checked["catalogue"] == "table2"
    assert len(checked["subtasks"]) == 12


def test_the_task_names_its_world_and_repeats():
    spec = read_task(task_file("table2"))
    assert spec.repeat is True
    assert world_for(spec).name == "table2"


def test_each_paper_request_is_one_start_and_each_subsystem_completes_on_its_own(report):
    task_net = report.task_net
    numbers = world.table2_numbers(task_net)
    starts = {numbers[t]: sorted(r.subsystem for r in requests)
              for t, requests in task_net.starts.items()}
    assert starts == {"4": ["a"], "5": ["b"], "6": ["c"], "7": ["a", "b"], "8": ["b", "c"],
                      "9": ["a", "c"], "10": ["a", "b", "c"]}
    completions = sorted(n for t, n in numbers.items() if t not in task_net.starts)
    assert completions == ["1"] * 4 + ["2"] * 4 + ["3"] * 4  # each of its four subtasks


def _paper_place(place: str) -> str | None:
    """The paper's place for a task-net place: X.active -> X1, X.ready -> X2; None else."""
    sub, _, role = place.partition(".")
    if sub in PAPER_PLACES and role in ("active", "ready"):
        return PAPER_PLACES[sub] + ("1" if role == "active" else "2")
    return None


def _paper_edges(graph, place_of, label_of):
    """Edges (state, label, state) of ``graph`` with states projected onto the paper's places
    and transitions relabelled; an unlabelled transition must not change the projection."""
    edges, states = set(), set()
    for s, t, d in zip(graph.src.tolist(), graph.label.tolist(), graph.dst.tolist(),
                       strict=True):
        a = frozenset(place_of(p) for p in graph.marking(s).marked) - {None}
        b = frozenset(place_of(p) for p in graph.marking(d).marked) - {None}
        states |= {a, b}
        name = label_of(graph.net.transitions[t])
        if name is None:
            assert a == b, graph.net.transitions[t].id
            continue
        edges.add((a, name, b))
    return states, edges


def test_the_generated_nets_graph_projected_on_ready_active_is_the_papers_graph(report):
    """The task net remembers which subtask a subsystem runs and which of the round are done;
    projected onto the subsystems' ready/active places (X.active -> X1, X.ready -> X2) its
    reachability graph has exactly the states and labelled edges of the paper's Table 2 net
    (the round's restart changes no ready/active place). The graph is the one verification
    explores: the normal flow, without the abort path, which the paper's net does not have."""
    paper = load_net("table2")
    paper_states, paper_edges = _paper_edges(reachability_graph(paper), lambda p: p,
                                             lambda t: t.name)
    assert len(paper_states) == 8 and len(paper_edges) == 19

    numbers = world.table2_numbers(report.task_net)
    graph = report.graph
    assert graph.complete
    states, edges = _paper_edges(graph, _paper_place, lambda t: numbers.get(t.id))
    assert states == paper_states
    assert edges == paper_edges
    assert graph.n_states > len(paper_states)  # the round's bookkeeping: not isomorphic


def test_without_the_order_the_starts_no_longer_wait_for_all_ready():
    """The `after` chain is what makes every request wait for all three subsystems: without
    it, A and B start on their own and the projection has edges Table 2 does not."""
    text = task_file("table2").read_text()
    loose = "\n".join(line for line in text.splitlines() if not line.startswith("after"))
    loose_report = plan_task(parse_task(loose, file="loose.toml"), catalogue())
    numbers = world.table2_numbers(loose_report.task_net)
    _, edges = _paper_edges(loose_report.graph, _paper_place, lambda t: numbers.get(t.id))
    _, paper_edges = _paper_edges(reachability_graph(load_net("table2")), lambda p: p,
                                  lambda t: t.name)
    assert edges - paper_edges  # e.g. B starts while A is active


def test_a_task_in_the_table2_world_must_use_its_catalogue(tmp_path):
    path = tmp_path / "look.toml"
    path.write_text('[task]\nname = "look"\nworld = "table2"\n\n'
                    '[subtasks.look]\nsubsystem = "head"\naction = "look_at"\n'
                    'parameters = { object = "table" }\n')
    with pytest.raises(TargetError, match=r"look.toml:\d+: task 'look' runs in world 'table2'"):
        world.build(read_task(path))
    lookalike = tmp_path / "lookalike.toml"  # named like it, but not its subsystems
    lookalike.write_text('[task]\nname = "work"\nworld = "table2"\n\n'
                         '[subtasks.a]\nsubsystem = "a"\naction = "work"\n\n'
                         '[catalogue]\nname = "table2"\n\n[catalogue.subsystems.a]\n'
                         'group = "a"\ninterface = "a/task"\nactions = ["work"]\n\n'
                         '[catalogue.actions.work]\ndoc = "no length parameters"\n')
    with pytest.raises(TargetError, match="must name the 'table2' catalogue"):
        world.build(read_task(lookalike))


def test_options_the_world_has_no_use_for_are_refused():
    spec = read_task(task_file("table2"))
    with pytest.raises(TargetError, match="--slips does not apply"):
        world.build(spec, slips=1)
    with pytest.raises(TargetError, match="--replan does not apply"):
        world.build(spec, replanner=lambda context: None)


def test_a_length_range_outside_the_catalogue_is_refused_before_anything_runs(tmp_path):
    text = task_file("table2").read_text().replace(
        'subsystem = "a"\naction = "work"\n',
        'subsystem = "a"\naction = "work"\nparameters = { longest = 90.0 }\n', 1)
    path = tmp_path / "long.toml"
    path.write_text(text)
    with pytest.raises(TaskRejected, match=r"long.toml:\d+: subtask 'a': parameter 'longest' "
                                           r"= 90.0 is outside its range \[0, 60\]"):
        world.build(read_task(path))
