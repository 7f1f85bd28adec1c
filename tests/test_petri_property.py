"""The vectorised explorer agrees with a plain BFS over the engine's own firing, on random nets."""

from __future__ import annotations

from collections import deque

from hypothesis import given, settings
from hypothesis import strategies as st

from mcaframe.petri import Net, Place, Transition, analyse


@st.composite
def random_nets(draw, mode):
    n_places = draw(st.integers(2, 7))
    places = [Place(f"p{i}", initial=draw(st.integers(0, 1 if mode == "ce" else 2)))
              for i in range(n_places)]
    transitions = []
    for j in range(draw(st.integers(1, 8))):
        ins = draw(st.sets(st.integers(0, n_places - 1), max_size=3))
        outs = draw(st.sets(st.integers(0, n_places - 1), max_size=3))
        if mode == "ce":
            transitions.append(Transition(f"t{j}", [f"p{i}" for i in ins],
                                          [f"p{i}" for i in outs]))
        else:  # conservative weights keep the net bounded most of the time
            transitions.append(Transition(f"t{j}", {f"p{i}": 1 for i in ins},
                                          {f"p{i}": 1 for i in outs if ins}))
    rule = draw(st.sampled_from(["side-condition", "literal"])) if mode == "ce" else \
        "side-condition"
    return Net("random", places, transitions, mode=mode, rule=rule)


def bfs(net, limit=5000):
    state = net.new_state()
    start = state.marking
    seen, queue, edges = {start}, deque([start]), set()
    while queue and len(seen) < limit:
        marking = queue.popleft()
        state.set_marking(marking)
        for t in state.enabled():
            state.set_marking(marking)
            state.fire(t)
            after = state.marking
            edges.add((marking.tokens, t, after.tokens))
            if after not in seen:
                seen.add(after)
                queue.append(after)
    return {m.tokens for m in seen}, edges


def explored(report):
    graph = report.graph
    net = report.net
    markings = [graph.marking(s).tokens for s in range(graph.n_states)]
    edges = {(markings[s], net.transitions[t].id, markings[d])
             for s, t, d in zip(graph.src.tolist(), graph.label.tolist(), graph.dst.tolist(),
                                strict=True)}
    return set(markings), edges


@settings(max_examples=150, deadline=None)
@given(random_nets("ce"))
def test_ce_reachability_matches_engine_bfs(net):
    report = analyse(net)
    assert explored(report) == bfs(net)
    for d in report.deadlocks:  # every reported sequence replays to a dead marking
        state = net.new_state()
        for name in d["sequence"]:
            state.fire(name)
        assert state.enabled() == ()


@settings(max_examples=100, deadline=None)
@given(random_nets("pt"))
def test_bounded_pt_reachability_matches_engine_bfs(net):
    report = analyse(net, max_states=3000)
    if not report.complete:
        return  # too big to compare exhaustively; the BFS below would be cut short
    if report.bounded:
        assert explored(report) == bfs(net)
