"""Analysis: reachability, deadlocks with sequences, liveness, safeness, invariants, conflicts."""

from __future__ import annotations

import numpy as np

from mcaframe.nets.table2 import generalised_table2, table2_net
from mcaframe.petri import NetBuilder, analyse
from mcaframe.petri.invariants import integer_nullspace


def test_table2_is_the_intended_net():
    report = analyse(table2_net())
    assert report.states == 8
    assert report.graph.n_edges == 7 + 3 * 1 + 3 * 2 + 3  # from m0, one/two/three active
    assert report.deadlocks == []
    assert report.dead_transitions == []
    assert report.live is True
    assert report.live_transitions == [str(n) for n in range(1, 11)]
    assert report.safe and report.bounded and report.reversible
    assert report.p_invariants == [{"A1": 1, "A2": 1}, {"B1": 1, "B2": 1}, {"C1": 1, "C2": 1}]
    # each start transition and the "done" transitions of the subsystems it starts
    expected = [
        {"1": 1, "4": 1}, {"2": 1, "5": 1}, {"3": 1, "6": 1}, {"1": 1, "2": 1, "7": 1},
        {"2": 1, "3": 1, "8": 1}, {"1": 1, "3": 1, "9": 1}, {"1": 1, "2": 1, "3": 1, "10": 1}]
    assert sorted(map(sorted, (v.items() for v in report.t_invariants))) == \
        sorted(map(sorted, (v.items() for v in expected)))
    assert report.ok


def test_table2_reachable_markings_are_every_active_subset():
    graph = analyse(table2_net()).graph
    markings = {graph.marking(s).marked for s in range(graph.n_states)}
    expected = set()
    for a in (0, 1):
        for b in (0, 1):
            for c in (0, 1):
                expected.add((f"A{2 - a}", f"B{2 - b}", f"C{2 - c}"))
    assert markings == expected


def test_literal_rule_analysis_shows_transitions_4_to_9_dead():
    report = analyse(table2_net(rule="literal"))
    assert report.dead_transitions == ["4", "5", "6", "7", "8", "9"]
    assert report.live is False


def two_locks():
    """Two processes taking two locks in opposite order: the textbook deadlock."""
    return (NetBuilder("two_locks")
            .place("p_idle", initial=1).place("p_has1").place("p_done")
            .place("q_idle", initial=1).place("q_has2").place("q_done")
            .place("lock1", initial=1).place("lock2", initial=1)
            .transition("p1", ["p_idle", "lock1"], ["p_has1"])
            .transition("q1", ["q_idle", "lock2"], ["q_has2"])
            .transition("p2", ["p_has1", "lock2"], ["p_done"])
            .transition("q2", ["q_has2", "lock1"], ["q_done"])
            .build())


def test_known_deadlock_is_reported_with_a_shortest_firing_sequence():
    net = two_locks()
    report = analyse(net)
    markings = [set(d["marking"]) for d in report.deadlocks]
    assert {"p_has1", "q_has2"} in markings
    stuck = report.deadlocks[markings.index({"p_has1", "q_has2"})]
    assert stuck["sequence"] in (["p1", "q1"], ["q1", "p1"])
    replay = net.new_state()
    for name in stuck["sequence"]:
        replay.fire(name)
    assert set(replay.marking.marked) == {"p_has1", "q_has2"}
    assert replay.enabled() == ()
    assert not report.ok
    assert report.to_dict()["deadlocks"] == [d["sequence"] for d in report.deadlocks]


def test_unbounded_pt_net_is_detected():
    net = (NetBuilder("producer", mode="pt")
           .place("on", initial=1).place("items")
           .transition("make", ["on"], ["on", "items"])
           .transition("take", {"items": 2}, [])
           .build())
    report = analyse(net)
    assert report.bounded is False
    assert report.unbounded_places == ["items"]
    assert report.bounds["items"] == "omega" and report.bounds["on"] == 1
    assert report.safe is False
    assert report.live is None and report.reversible is None
    assert report.dead_transitions == []


def test_bounded_pt_net_counts_tokens():
    net = (NetBuilder("buffer", mode="pt")
           .place("free", initial=3).place("full")
           .transition("put", ["free"], ["full"])
           .transition("get", {"full": 2}, {"free": 2})
           .build())
    report = analyse(net)
    # markings (free, full): (3,0) (2,1) (1,2) (0,3); get leads back to (3,0) and (2,1)
    assert report.states == 4
    assert report.bounds == {"free": 3, "full": 3}
    assert report.bounded and not report.safe
    assert report.p_invariants == [{"free": 1, "full": 1}]


def test_contact_makes_a_ce_net_unsafe():
    net = (NetBuilder("double_start")
           .place("ready", initial=1).place("go1", initial=1).place("active")
           .transition("start", ["ready"], ["active"])
           .transition("restart", ["go1"], ["active"])
           .transition("finish", ["active"], ["ready"])
           .build())
    report = analyse(net)
    assert report.safe is False
    assert report.unsafe_places[0]["place"] == "active"
    assert report.unsafe_places[0]["transition"] in ("start", "restart")
    assert len(report.unsafe_places[0]["sequence"]) == 1
    assert not report.ok


def test_dead_transition_is_reported():
    net = (NetBuilder("orphan")
           .place("a", initial=1).place("b").place("never")
           .transition("go", ["a"], ["b"]).transition("back", ["b"], ["a"])
           .transition("ghost", ["never"], ["a"]).build())
    report = analyse(net)
    assert report.dead_transitions == ["ghost"]
    assert report.live is False and report.live_transitions == ["go", "back"]
    assert report.reversible is True


def test_conflicts_on_table2():
    report = analyse(table2_net())
    behavioural = [c for c in report.conflicts if c["kind"] == "behavioural"]
    ready_a = next(c for c in behavioural if c["cause"] == "input" and c["place"] == "A2")
    assert ready_a["transitions"] == ["4", "5", "6", "7", "8", "9", "10"]
    assert ready_a["marking"] == ["A2", "B2", "C2"] and ready_a["sequence"] == []
    structural = [c for c in report.conflicts if c["kind"] == "structural"]
    assert {"kind": "structural", "cause": "output", "place": "A1",
            "transitions": ["4", "7", "9", "10"]} in structural
    # transitions 1, 2, 3 never compete: no conflict lists two of them
    assert not any({"1", "2"} <= set(c["transitions"]) for c in report.conflicts)


def test_generalisation_reproduces_table2_for_three_subsystems():
    def arcs(net):
        return {(frozenset(p for p, _ in t.inputs), frozenset(p for p, _ in t.outputs))
                for t in net.transitions}
    assert arcs(generalised_table2(3)) == arcs(table2_net())


def test_generalisation_sizes():
    net = generalised_table2(5)
    assert len(net.places) == 10 and len(net.transitions) == 5 + 2 ** 5 - 1
    report = analyse(net)
    assert report.states == 2 ** 5
    assert report.live and report.safe and report.reversible
    assert len(report.p_invariants) == 5


def test_state_limit_gives_a_partial_report_naming_the_budget():
    report = analyse(generalised_table2(6), max_states=10)
    assert report.states == 10 and not report.complete and report.stopped_by == "states"
    assert report.result == "INCOMPLETE" and not report.ok
    assert report.live is None and report.dead_transitions is None and report.safe is None
    assert "state budget (10 markings)" in report.format_text()


def test_integer_nullspace_is_exact():
    a = np.array([[2, -4, 0, 6], [1, -2, 3, 0]])
    basis = integer_nullspace(a)
    assert len(basis) == 2
    for vector in basis:
        x = np.zeros(4, dtype=np.int64)
        for k, v in vector.items():
            x[k] = v
        assert not (a @ x).any()
    assert basis[0] == {0: 2, 1: 1}


def test_invariant_basis_prefers_semi_positive_vectors():
    # elimination alone gives "lock1 - p_idle - q_idle - q_has2"; the lock invariants say
    # "a lock is free or held by the process that took it (and kept it when done)"
    report = analyse(two_locks())
    assert report.p_invariants == [
        {"p_idle": 1, "p_has1": 1, "p_done": 1}, {"q_idle": 1, "q_has2": 1, "q_done": 1},
        {"p_has1": 1, "p_done": 1, "q_done": 1, "lock1": 1},
        {"p_done": 1, "q_has2": 1, "q_done": 1, "lock2": 1}]


def test_python_bitset_path_for_nets_beyond_64_places():
    builder = NetBuilder("ring")
    n = 70
    for i in range(n):
        builder.place(f"p{i}", initial=1 if i == 0 else 0)
    for i in range(n):
        builder.transition(f"t{i}", [f"p{i}"], [f"p{(i + 1) % n}"])
    report = analyse(builder.build())
    assert report.states == n and report.live and report.reversible and report.safe
