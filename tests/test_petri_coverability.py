"""P/T nets: the coverability graph agrees with the textbook Karp-Miller construction, capacities
bound places, 1-safe P/T nets switch to token counts when a place gets a second token, and an
unbounded net fails `mcaframe net check`."""

from __future__ import annotations

import json
import math
from collections import deque

from hypothesis import given, settings
from hypothesis import strategies as st

from mcaframe.cli import main
from mcaframe.petri import OMEGA, Net, NetBuilder, Place, Transition, analyse
from mcaframe.petri.pnml import write_pnml


def textbook_karp_miller(net, limit=2000):
    """Breadth-first Karp-Miller, walking every ancestor of every new marking (slow, plain)."""
    pre, change = net.pre_matrix, net.incidence
    n_p, n_t = len(net.places), len(net.transitions)
    m0 = tuple(p.initial for p in net.places)
    index, states, parent = {m0: 0}, [m0], [-1]
    edges = set()
    queue = deque([0])
    while queue:
        s = queue.popleft()
        m = states[s]
        for j in range(n_t):
            if any(m[i] < pre[j, i] for i in range(n_p)):
                continue
            new = [m[i] if m[i] == math.inf else m[i] + int(change[i, j]) for i in range(n_p)]
            a = s
            while a >= 0:
                old = states[a]
                if all(x >= y for x, y in zip(new, old, strict=True)) and tuple(new) != old:
                    new = [math.inf if x > y else x for x, y in zip(new, old, strict=True)]
                a = parent[a]
            key = tuple(new)
            if key not in index:
                index[key] = len(states)
                states.append(key)
                parent.append(s)
                queue.append(index[key])
                if len(states) > limit:
                    return None
            edges.add((m, j, key))

    def plain(m):
        return tuple(OMEGA if x == math.inf else x for x in m)
    return {plain(m) for m in states}, {(plain(a), j, plain(b)) for a, j, b in edges}


def explored(report):
    graph = report.graph
    markings = [graph.marking(s).tokens for s in range(graph.n_states)]
    edges = {(markings[s], j, markings[d])
             for s, j, d in zip(graph.src.tolist(), graph.label.tolist(), graph.dst.tolist(),
                                strict=True)}
    return set(markings), edges


@st.composite
def growing_nets(draw):
    """Small P/T nets whose arcs need not conserve tokens: many are unbounded."""
    n_places = draw(st.integers(1, 5))
    places = [Place(f"p{i}", initial=draw(st.integers(0, 2))) for i in range(n_places)]
    transitions = []
    for j in range(draw(st.integers(1, 5))):
        ins = draw(st.dictionaries(st.integers(0, n_places - 1), st.integers(1, 2), max_size=2))
        outs = draw(st.dictionaries(st.integers(0, n_places - 1), st.integers(1, 2),
                                    max_size=2))
        transitions.append(Transition(f"t{j}", {f"p{i}": w for i, w in ins.items()},
                                      {f"p{i}": w for i, w in outs.items()}))
    return Net("growing", places, transitions, mode="pt")


@settings(max_examples=200, deadline=None)
@given(growing_nets())
def test_coverability_graph_matches_the_textbook_construction(net):
    expected = textbook_karp_miller(net)
    if expected is None:
        return  # too large to compare
    report = analyse(net)
    assert report.complete
    assert explored(report) == expected
    unbounded = any(OMEGA in m for m in expected[0])
    assert report.bounded is (not unbounded)
    assert ("unbounded" in report.failures) is unbounded


def test_capacity_bounds_a_pumped_place_instead_of_omega():
    net = (NetBuilder("capped", mode="pt")
           .place("on", initial=1).place("items", capacity=3).place("log")
           .transition("make", ["on"], ["on", "items", "log"])
           .transition("take", ["items"], [])
           .build())
    report = analyse(net)
    assert report.bounds["items"] == 3  # the capacity, not ω
    assert report.bounds["log"] == "omega" and report.unbounded_places == ["log"]
    assert report.failures == ["unbounded"]


def test_counting_pt_net_is_ok_but_not_safe(capsys):
    net = (NetBuilder("buffer", mode="pt")
           .place("free", initial=3).place("full")
           .transition("put", ["free"], ["full"]).transition("get", ["full"], ["free"])
           .build())
    report = analyse(net)
    assert report.bounded is True and report.safe is False and report.ok
    assert "safe: no (up to 3 tokens on a place); bounded: yes" in report.format_text()


def test_one_safe_start_switches_to_token_counts_when_a_place_doubles():
    net = (NetBuilder("doubling", mode="pt")
           .place("a", initial=1).place("b").place("c")
           .transition("split", ["a"], ["b", "c"]).transition("merge", ["c"], ["b"])
           .build())
    report = analyse(net)
    assert report.graph.encoding == "tokens"
    assert {report.graph.marking(s).tokens for s in range(report.states)} == \
        {(1, 0, 0), (0, 1, 1), (0, 2, 0)}
    assert report.bounds == {"a": 1, "b": 2, "c": 1}
    assert report.deadlocks == [{"marking": ["b"], "sequence": ["split", "merge"]}]


def test_one_safe_pt_net_is_explored_as_bit_sets():
    net = (NetBuilder("loop", mode="pt").place("a", initial=1).place("b")
           .transition("go", ["a"], ["b"]).transition("back", ["b"], ["a"]).build())
    report = analyse(net)
    assert report.graph.encoding == "bits"
    assert report.states == 2 and report.safe and report.bounded and report.ok


def test_unbounded_net_fails_the_check(tmp_path, capsys):
    net = (NetBuilder("producer", mode="pt")
           .place("on", initial=1).place("items")
           .transition("make", ["on"], ["on", "items"])
           .transition("take", {"items": 2}, [])
           .build())
    path = tmp_path / "producer.pnml"
    write_pnml(net, path)
    assert main(["net", "check", str(path)]) == 1
    out = capsys.readouterr().out
    assert "bounded: NO: items" in out and "result: FAILED: unbounded" in out
    assert main(["net", "check", str(path), "--json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["bounded"] is False and report["result"] == "FAILED"
    assert report["failures"] == ["unbounded"] and report["deadlocks"] == []
