"""One call that answers the questions a coordination net must pass before it runs a robot.

`analyse(net)` builds the reachability graph (coverability graph for unbounded P/T nets) and
derives: deadlocks with a shortest firing sequence to each, dead and live transitions,
1-safeness and boundedness, reversibility, P-/T-invariant bases and conflicts. Exact for safe
nets up to a few dozen places; for unbounded nets, liveness and reversibility are not decidable
from the coverability graph and are reported as None.

Safe, for a C/E net, means "contact-free": no reachable marking has a transition whose pre-set
is marked while a place of post(t) \\ pre(t) already is, i.e. the net is 1-safe under the plain
token game too and the side condition never has to block anything. A contact is a modelling
error (two tasks would start one subsystem), so `mcaframe net check` fails on it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from mcaframe.petri.conflicts import behavioural_conflicts, structural_conflicts
from mcaframe.petri.invariants import p_invariants, t_invariants
from mcaframe.petri.net import Net
from mcaframe.petri.reachability import (
    _W,
    DEFAULT_MAX_STATES,
    ReachabilityGraph,
    reachability_graph,
    strongly_connected_components,
)


@dataclass
class NetReport:
    net: Net
    graph: ReachabilityGraph
    deadlocks: list[dict]
    dead_transitions: list[str]
    live_transitions: list[str] | None
    live: bool | None
    safe: bool
    bounded: bool
    unsafe_places: list[dict]
    unbounded_places: list[str]
    bounds: dict[str, int | str]
    reversible: bool | None
    p_invariants: list[dict[str, int]]
    t_invariants: list[dict[str, int]]
    conflicts: list[dict]
    seconds: float = 0.0
    notes: list[str] = field(default_factory=list)

    @property
    def states(self) -> int:
        return self.graph.n_states

    @property
    def ok(self) -> bool:
        """False when `mcaframe net check` must fail: a deadlock, or an unsafe C/E net."""
        return not self.deadlocks and (self.net.mode != "ce" or self.safe)

    def to_dict(self) -> dict:
        net = self.net
        return {
            "net": net.name, "mode": net.mode, "rule": net.rule,
            "places": [p.name for p in net.places],
            "transitions": [t.name for t in net.transitions],
            "states": self.graph.n_states, "edges": self.graph.n_edges,
            "deadlocks": [d["sequence"] for d in self.deadlocks],
            "deadlock_markings": [d["marking"] for d in self.deadlocks],
            "dead_transitions": self.dead_transitions,
            "live": self.live, "live_transitions": self.live_transitions,
            "safe": self.safe, "bounded": self.bounded, "unsafe_places": self.unsafe_places,
            "unbounded_places": self.unbounded_places, "bounds": self.bounds,
            "reversible": self.reversible,
            "p_invariants": self.p_invariants, "t_invariants": self.t_invariants,
            "conflicts": self.conflicts, "notes": self.notes, "ok": self.ok,
        }

    def format_text(self) -> str:
        net = self.net
        lines = [f"net '{net.name}' ({net.mode.upper()}"
                 + (f", {net.rule} rule" if net.mode == "ce" else "") + f"): "
                 f"{len(net.places)} places, {len(net.transitions)} transitions",
                 f"  reachable markings: {self.states}, edges: {self.graph.n_edges}"
                 + (" (coverability graph)" if self.graph.has_omega else "")]
        if self.deadlocks:
            lines.append(f"  DEADLOCKS: {len(self.deadlocks)}")
            for d in self.deadlocks[:10]:
                sequence = " ".join(d["sequence"]) or "(m0 itself)"
                lines.append(f"    marking {{{', '.join(d['marking'])}}} after: {sequence}")
        else:
            lines.append("  deadlocks: none")
        lines.append(f"  dead transitions: {', '.join(self.dead_transitions) or 'none'}")
        if self.live is None:
            lines.append("  live: undecided (unbounded net)")
        else:
            lines.append(f"  live: {'yes' if self.live else 'no'}"
                         + ("" if self.live else
                            f" (live: {', '.join(self.live_transitions or []) or 'none'})"))
        lines.append(f"  safe: {'yes' if self.safe else 'NO'}; bounded: "
                     f"{'yes' if self.bounded else 'NO: ' + ', '.join(self.unbounded_places)}")
        for u in self.unsafe_places:
            lines.append(f"    place {u['place']}: transition {u['transition']} would add a "
                         f"second token after: {' '.join(u['sequence']) or '(m0)'}")
        lines.append("  reversible: " + ("undecided (unbounded net)" if self.reversible is None
                                         else ("yes" if self.reversible else "no")))
        lines.append("  P-invariants: " + ("; ".join(_format_vector(v) for v in self.p_invariants)
                                           or "none"))
        if len(self.t_invariants) <= 20:
            lines.append("  T-invariants: " + (
                "; ".join(_format_vector(v) for v in self.t_invariants) or "none"))
        else:
            lines.append(f"  T-invariants: {len(self.t_invariants)} basis vectors")
        structural = [c for c in self.conflicts if c["kind"] == "structural"]
        behavioural = [c for c in self.conflicts if c["kind"] == "behavioural"]
        lines.append(f"  conflicts: {len(structural)} structural, {len(behavioural)} behavioural")
        for c in behavioural[:10]:
            names = c["transitions"]
            shown = ", ".join(names[:8]) + (f", ... ({len(names)})" if len(names) > 8 else "")
            lines.append(f"    {c['cause']} place {c['place']}: {shown}")
        for note in self.notes:
            lines.append(f"  note: {note}")
        lines.append(f"  result: {'OK' if self.ok else 'FAILED'} ({self.seconds * 1e3:.1f} ms)")
        return "\n".join(lines)


def _format_vector(vector: dict[str, int]) -> str:
    parts = []
    for name, weight in vector.items():
        sign = "-" if weight < 0 else "+"
        magnitude = abs(weight)
        parts.append(f"{sign} {'' if magnitude == 1 else magnitude}{name}")
    text = " ".join(parts)
    return text[2:] if text.startswith("+ ") else text


def analyse(net: Net, *, max_states: int = DEFAULT_MAX_STATES) -> NetReport:
    """Full analysis of ``net`` from its initial marking (see the module docstring)."""
    began = time.perf_counter()
    graph = reachability_graph(net, max_states=max_states)
    names = [t.name for t in net.transitions]
    n_s, n_t = graph.n_states, len(net.transitions)
    notes: list[str] = []

    out_degree = graph.out_degree()
    deadlocks = [{"marking": list(graph.marking(s).marked),
                  "sequence": [names[j] for j in graph.sequence_to(s)]}
                 for s in np.nonzero(out_degree == 0)[0].tolist()]

    fired = np.zeros(n_t, dtype=bool)
    fired[graph.label] = True
    dead = [names[j] for j in range(n_t) if not fired[j]]

    if graph.has_omega:
        live_transitions, live, reversible = None, None, None
        notes.append("unbounded net: liveness and reversibility are not decided from the "
                     "coverability graph; deadlock sequences may pass through ω-markings")
    else:
        comp = np.array(strongly_connected_components(n_s, graph.src, graph.dst), dtype=np.int64)
        n_comp = int(comp.max()) + 1 if n_s else 0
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
        reversible = n_comp == 1

    safe = True
    unsafe: list[dict] = []
    bounds: dict[str, int | str] = {}
    if net.bitmask:
        union = 0
        for s in graph.states:
            union |= s
        bounds = {p.name: (union >> i) & 1 for i, p in enumerate(net.places)}
        for c in graph.contacts:
            unsafe.append({"place": net.places[c.place].name,
                           "transition": names[c.transition],
                           "sequence": [names[j] for j in graph.sequence_to(c.state)]})
        safe = not unsafe if net.mode == "ce" else True
    else:
        for i, p in enumerate(net.places):
            top = max(int(m[i]) for m in graph.states)
            bounds[p.name] = "omega" if top >= _W else top
        safe = all(b != "omega" and b <= 1 for b in bounds.values())
    unbounded = [name for name, b in bounds.items() if b == "omega"]

    conflicts = structural_conflicts(net) + behavioural_conflicts(graph)
    report = NetReport(
        net=net, graph=graph, deadlocks=deadlocks, dead_transitions=dead,
        live_transitions=live_transitions, live=live, safe=safe, bounded=not unbounded,
        unsafe_places=unsafe, unbounded_places=unbounded, bounds=bounds, reversible=reversible,
        p_invariants=p_invariants(net), t_invariants=t_invariants(net), conflicts=conflicts,
        notes=notes)
    report.seconds = time.perf_counter() - began
    return report
