"""One call that answers the questions a coordination net must pass before it runs a robot.

`analyse(net)` builds the reachability graph (coverability graph for unbounded P/T nets) and
derives: deadlocks with a shortest firing sequence to each, dead and live transitions,
1-safeness and boundedness, reversibility, P-/T-invariant bases and conflicts. For unbounded
nets, liveness and reversibility are not decidable from the coverability graph and are reported
as None.

Safe, for a C/E net, means "contact-free": no reachable marking has a transition whose pre-set
is marked while a place of post(t) \\ pre(t) already is, i.e. the net is 1-safe under the plain
token game too and the side condition never has to block anything. A contact is a modelling
error (two tasks would start one subsystem), so `mcaframe net check` fails on it. A P/T net
may count (k-bounded is fine) but must be bounded.

The analysis keeps to a budget of states, memory and wall time (`mcaframe.petri.budget`). When
one is met the report is partial (``complete`` is False, ``stopped_by`` names the budget): the
deadlocks, contacts and ω-places it lists are real, everything it cannot decide is None.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import reduce
from operator import or_

import numpy as np

from mcaframe.petri.budget import DEFAULT_MAX_STATES, DEFAULT_TIMEOUT, Budget
from mcaframe.petri.conflicts import behavioural_conflicts, structural_conflicts
from mcaframe.petri.graph import BITS, OMEGA_COUNT, ReachabilityGraph
from mcaframe.petri.invariants import p_invariants, t_invariants
from mcaframe.petri.net import Net
from mcaframe.petri.reachability import reachability_graph, strongly_connected_components
from mcaframe.petri.report import NetReport

__all__ = ["NetReport", "analyse"]

_BOUND_CELLS = 1 << 18  # token counts converted per numpy step when finding place bounds


def analyse(net: Net, *, max_states: int | None = DEFAULT_MAX_STATES,
            max_memory: int | str | None = "auto", timeout: float | None = DEFAULT_TIMEOUT,
            budget: Budget | None = None,
            clock: Callable[[], float] = time.perf_counter) -> NetReport:
    """Full analysis of ``net`` from its initial marking (see the module docstring).

    Budgets: ``max_states`` markings, ``max_memory`` bytes ("auto": 2 GiB, or half the
    available memory if less), ``timeout`` seconds of ``clock``; None means unlimited. Or
    pass a `Budget`."""
    began = time.perf_counter()
    if budget is None:
        budget = Budget.make(max_states=max_states, max_memory=max_memory, timeout=timeout)
    graph = reachability_graph(net, budget=budget, clock=clock)
    names = [t.name for t in net.transitions]
    notes: list[str] = []

    out_degree = graph.out_degree()[:graph.expanded]
    deadlocks = [{"marking": list(graph.marking(s).marked),
                  "sequence": [names[j] for j in graph.sequence_to(s)]}
                 for s in np.nonzero(out_degree == 0)[0].tolist()]

    live_transitions = live = reversible = dead = None
    if graph.complete:
        fired = np.zeros(len(names), dtype=bool)
        fired[graph.label] = True
        dead = [names[j] for j in range(len(names)) if not fired[j]]
        if graph.has_omega:
            notes.append("unbounded net: liveness and reversibility are not decided from the "
                         "coverability graph; deadlock sequences may pass through ω-markings")
        else:
            live_transitions, live, reversible = _liveness(graph, names)
    else:
        notes.append("exploration incomplete: the deadlocks, contacts and unbounded places "
                     "listed are real, but others may exist; dead transitions, liveness and "
                     "reversibility are undecided and bounds are lower bounds")

    unsafe: list[dict] = []
    if graph.bitset:
        union = _union(graph)
        bounds: dict[str, int | str] = {p.name: (union >> i) & 1
                                        for i, p in enumerate(net.places)}
        for c in graph.contacts:
            unsafe.append({"place": net.places[c.place].name,
                           "transition": names[c.transition],
                           "sequence": [names[j] for j in graph.sequence_to(c.state)]})
        safe = False if unsafe else (True if graph.complete else None)
        bounded = True if graph.complete else None
    else:
        top = _token_bounds(graph.states, len(net.places))
        bounds = {p.name: "omega" if t >= OMEGA_COUNT else int(t)
                  for p, t in zip(net.places, top.tolist(), strict=True)}
        omega = any(b == "omega" for b in bounds.values())
        over = omega or any(b > 1 for b in bounds.values() if isinstance(b, int))
        safe = False if over else (True if graph.complete else None)
        bounded = False if omega else (True if graph.complete else None)
    unbounded = [name for name, b in bounds.items() if b == "omega"]

    conflicts = structural_conflicts(net) + behavioural_conflicts(graph)
    report = NetReport(
        net=net, graph=graph, deadlocks=deadlocks, dead_transitions=dead,
        live_transitions=live_transitions, live=live, safe=safe, bounded=bounded,
        unsafe_places=unsafe, unbounded_places=unbounded, bounds=bounds, reversible=reversible,
        p_invariants=p_invariants(net), t_invariants=t_invariants(net), conflicts=conflicts,
        notes=notes)
    report.seconds = time.perf_counter() - began
    return report


def _liveness(graph: ReachabilityGraph, names: list[str]):
    """(live transitions, live, reversible) from the bottom strongly connected components: a
    transition is live iff it fires inside every bottom component."""
    n_t = len(names)
    comp = np.asarray(strongly_connected_components(graph.n_states, graph.src, graph.dst),
                      dtype=np.int64)
    n_comp = int(comp.max()) + 1 if comp.size else 0
    leaving = comp[graph.src] != comp[graph.dst]
    bottom = np.ones(n_comp, dtype=bool)
    bottom[comp[graph.src[leaving]]] = False
    bottom_ids = np.nonzero(bottom)[0]
    inside = bottom[comp[graph.src]]
    pairs = np.unique(comp[graph.src[inside]] * n_t + graph.label[inside])
    count = np.bincount(pairs % n_t, minlength=n_t) if pairs.size else np.zeros(n_t, int)
    live_mask = count == bottom_ids.size
    live_transitions = [names[j] for j in range(n_t) if live_mask[j]]
    live = bool(live_mask.all()) if n_t else True
    return live_transitions, live, n_comp == 1


def _union(graph: ReachabilityGraph) -> int:
    """Bit set of the places marked in some state."""
    if graph.encoding == BITS:
        return reduce(or_, graph.states, 0)
    n_bytes = (len(graph.net.places) + 7) // 8
    union = np.zeros(n_bytes, dtype=np.uint8)
    rows = max(1, _BOUND_CELLS // max(1, n_bytes))
    for start in range(0, graph.n_states, rows):
        packed = np.frombuffer(b"".join(graph.states[start:start + rows]), dtype=np.uint8)
        np.bitwise_or(union, np.bitwise_or.reduce(packed.reshape(-1, n_bytes), axis=0),
                      out=union)
    return int.from_bytes(union.tobytes(), "little")


def _token_bounds(states: list, n_places: int) -> np.ndarray:
    """Largest count of each place over all markings (bytes or tuples), a chunk at a time."""
    top = np.zeros(n_places, dtype=np.int64)
    if not n_places:
        return top
    rows = max(1, _BOUND_CELLS // n_places)
    for start in range(0, len(states), rows):
        part = states[start:start + rows]
        if all(isinstance(m, bytes) for m in part):
            counts = np.frombuffer(b"".join(part), dtype=np.uint8).reshape(-1, n_places)
        else:
            counts = np.array([tuple(m) for m in part], dtype=np.int64)
        np.maximum(top, counts.max(axis=0), out=top)
    return top
