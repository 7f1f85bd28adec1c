"""The wide-net explorer (packed bytes, beyond 64 places) and the sparse elimination give the
same answers as the vectorised explorer and the dense elimination they stand in for."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mcaframe.petri import Net, Place, Transition, analyse
from mcaframe.petri.invariants import integer_nullspace
from mcaframe.petri.reachability import strongly_connected_components


@st.composite
def ce_nets(draw):
    n_places = draw(st.integers(2, 7))
    places = [Place(f"p{i}", initial=draw(st.integers(0, 1))) for i in range(n_places)]
    transitions = []
    for j in range(draw(st.integers(1, 8))):
        ins = draw(st.sets(st.integers(0, n_places - 1), max_size=3))
        outs = draw(st.sets(st.integers(0, n_places - 1), max_size=3))
        transitions.append(Transition(f"t{j}", [f"p{i}" for i in ins],
                                      [f"p{i}" for i in outs]))
    rule = draw(st.sampled_from(["side-condition", "literal"]))
    return Net("random", places, transitions, rule=rule)


def widened(net: Net, extra: int, at: int) -> Net:
    """The same net with ``extra`` isolated empty places inserted before place ``at``."""
    at = min(at, len(net.places))
    padding = [Place(f"pad{i}") for i in range(extra)]
    places = list(net.places[:at]) + padding + list(net.places[at:])
    return Net(net.name, places, net.transitions, mode=net.mode, rule=net.rule)


def summary(report):
    graph = report.graph
    names = [p.name for p in report.net.places if not p.name.startswith("pad")]
    markings = [tuple(m for m in graph.marking(s).marked) for s in range(graph.n_states)]
    edges = sorted(zip(graph.src.tolist(), graph.label.tolist(), graph.dst.tolist(),
                       strict=True))
    return (markings, edges, graph.parent, graph.parent_label, report.deadlocks,
            report.dead_transitions, report.live, report.reversible, report.safe,
            report.unsafe_places, {k: v for k, v in report.bounds.items() if k in names},
            report.conflicts)


@settings(max_examples=120, deadline=None)
@given(ce_nets(), st.integers(0, 8))
def test_packed_explorer_agrees_with_the_vectorised_one(net, at):
    narrow = analyse(net)
    wide = analyse(widened(net, 70, at))
    assert narrow.graph.encoding == "bits" and wide.graph.encoding == "packed"
    assert summary(wide) == summary(narrow)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 14), st.integers(1, 14), st.floats(0.05, 1.0), st.integers(0, 2**32 - 1))
def test_sparse_elimination_gives_the_dense_basis(n_rows, n_cols, density, seed):
    rng = np.random.default_rng(seed)
    matrix = rng.integers(-3, 4, (n_rows, n_cols)) * (rng.random((n_rows, n_cols)) < density)
    dense = integer_nullspace(matrix, method="dense")
    sparse = integer_nullspace(matrix, method="sparse")
    assert sparse == dense
    for vector in sparse:
        x = np.zeros(n_cols, dtype=np.int64)
        for k, v in vector.items():
            x[k] = v
        assert not (matrix @ x).any()


def test_strongly_connected_components_of_a_chain_of_cycles():
    # 0 <-> 1 -> 2 <-> 3 -> 4 (a sink): bottom component {4} first, then {2, 3}, then {0, 1}
    src = np.array([0, 1, 1, 2, 3, 3])
    dst = np.array([1, 0, 2, 3, 2, 4])
    comp = list(strongly_connected_components(5, src, dst))
    assert comp[4] == 0 and comp[2] == comp[3] == 1 and comp[0] == comp[1] == 2
