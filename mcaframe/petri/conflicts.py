"""Conflicts: where the choice of one transition takes another one's chance away.

Structural (from the arcs alone): two or more transitions read a place and at least one of them
consumes it ("input"); in a C/E net, two or more transitions fill the same place, so the side
condition lets only one of them go ("output"); in a P/T net the same for a place with a
capacity ("capacity"). Behavioural (from the reachability graph): in a reachable marking two or
more of those transitions are enabled at once and firing one disables another. Each conflict is
reported once per (cause, place, transitions), with the first (shortest-path) marking it occurs in.
"""

from __future__ import annotations

import numpy as np

from mcaframe.petri.graph import OMEGA_COUNT, ReachabilityGraph
from mcaframe.petri.net import Net


def _roles(net: Net):
    pre, post = net.pre_matrix, net.post_matrix
    readers = pre > 0
    consumers = pre > post
    producers = post > pre
    return pre, post, readers, consumers, producers


def _output_cause(net: Net, place: int) -> str | None:
    if net.mode == "ce":
        return "output"
    return "capacity" if net.capacities[place] is not None else None


def structural_conflicts(net: Net) -> list[dict]:
    _, _, readers, consumers, producers = _roles(net)
    names = [t.name for t in net.transitions]
    found = []
    for i, place in enumerate(net.places):
        r = np.nonzero(readers[:, i])[0]
        if r.size >= 2 and consumers[r, i].any():
            found.append({"kind": "structural", "cause": "input", "place": place.name,
                          "transitions": [names[j] for j in r.tolist()]})
        q = np.nonzero(producers[:, i])[0]
        cause = _output_cause(net, i)
        if cause and q.size >= 2:
            found.append({"kind": "structural", "cause": cause, "place": place.name,
                          "transitions": [names[j] for j in q.tolist()]})
    return found


def behavioural_conflicts(graph: ReachabilityGraph) -> list[dict]:
    net = graph.net
    pre, post, readers, consumers, producers = _roles(net)
    touches = readers | producers
    names = [t.name for t in net.transitions]
    n_p = len(net.places)
    order = np.argsort(graph.src, kind="stable")
    src, label = graph.src[order], graph.label[order]
    bounds = np.searchsorted(src, np.arange(graph.n_states + 1))
    seen: set = set()
    found: list[dict] = []
    if net.bitmask:
        touch_masks = [p | s for p, s in zip(net.pre_masks, net.side_masks, strict=True)]
    else:
        touch_masks = [sum(1 << i for i in np.flatnonzero(row).tolist()) for row in touches]
    label_list = label.tolist()
    bounds_list = bounds.tolist()
    for s in np.nonzero(np.diff(bounds) >= 2)[0].tolist():
        # cheap pre-test: do two enabled transitions touch a common place at all?
        union, overlap = 0, False
        for j in label_list[bounds_list[s]:bounds_list[s + 1]]:
            mask = touch_masks[j]
            if union & mask:
                overlap = True
                break
            union |= mask
        if not overlap:
            continue
        enabled = np.unique(label[bounds[s]:bounds[s + 1]])
        tokens = graph.tokens(s)
        for i in range(n_p):
            if tokens[i] >= OMEGA_COUNT:
                continue
            r = enabled[readers[enabled, i]]
            k = r[consumers[r, i]]
            if r.size >= 2 and k.size:
                consumption = (pre[k, i] - post[k, i])
                t_star = k[int(np.argmax(consumption))]
                others = r[r != t_star]
                if tokens[i] - int(consumption.max()) < int(pre[others, i].max()):
                    _record(found, seen, "input", net.places[i].name, r, names, graph, s)
            cause = _output_cause(net, i)
            if cause:
                q = enabled[producers[enabled, i]]
                if q.size >= 2:
                    gains = np.sort(post[q, i] - pre[q, i])[::-1]
                    capacity = 1 if net.mode == "ce" else net.capacities[i]
                    if capacity is not None and tokens[i] + int(gains[0] + gains[1]) > capacity:
                        _record(found, seen, cause, net.places[i].name, q, names, graph, s)
    return found


def _record(found, seen, cause, place, transitions, names, graph, state):
    key = (cause, place, tuple(transitions.tolist()))
    if key in seen:
        return
    seen.add(key)
    found.append({"kind": "behavioural", "cause": cause, "place": place,
                  "transitions": [names[j] for j in transitions.tolist()],
                  "marking": list(graph.marking(state).marked),
                  "sequence": [names[j] for j in graph.sequence_to(state)]})
