"""Karp-Miller coverability exploration of P/T nets with token counts.

A marking that strictly covers one of its ancestors on its BFS tree path gets ω on the places
that grew (places with a capacity are bounded and never get ω), so unbounded nets terminate and
are reported as unbounded. Walking the ancestors is only needed when the new marking holds more
tokens in total than the fewest any ancestor held (a strictly covered marking has fewer), so
every state keeps that path minimum: nets that conserve tokens never walk, and other walks stop
at the first ancestor above which no marking could be covered.

Markings are stored as bytes while every count fits in one (8x smaller than tuples, and the
same marking always gets the same key), as tuples otherwise. Each marking only tries the
transitions that consume from one of its marked places, plus those with an empty pre-set.
"""

from __future__ import annotations

import sys
from array import array
from itertools import compress

from mcaframe.petri.budget import STATE_OVERHEAD, STATES, BudgetStop, Meter
from mcaframe.petri.explore_common import Candidates, as_numpy
from mcaframe.petri.graph import OMEGA_COUNT, TOKENS, ReachabilityGraph
from mcaframe.petri.net import Net

_PATH_BYTES = 2 * (8 + 32)  # token sum and path minimum per state: list slots and int objects


def _key(tokens: list[int]) -> bytes | tuple[int, ...]:
    try:
        return bytes(tokens)
    except ValueError:  # a count above 255, or ω
        return tuple(tokens)


def explore_tokens(net: Net, meter: Meter) -> ReachabilityGraph:
    n_p = len(net.places)
    needs = net.input_arcs
    changes = net.change_arcs
    capacity = net.capacities
    uncapped = [c is None for c in capacity]
    candidates_of = Candidates(net, needs)
    places = range(n_p)
    max_states, max_memory, edge_cost = meter.max_states, meter.max_memory, meter.edge_bytes
    m0 = [p.initial for p in net.places]
    key0 = _key(m0)
    index, states, parent, parent_label = {key0: 0}, [key0], [-1], [-1]
    total, lowest = [sum(m0)], [sum(m0)]  # token sum of each state, minimum on its tree path
    src, label, dst = array("q"), array("q"), array("q")
    has_omega = False
    meter.bytes += sys.getsizeof(key0) + STATE_OVERHEAD + _PATH_BYTES
    s = 0
    mark = 0
    stopped_by = None
    try:
        while s < len(states):  # states are appended in discovery order: this is BFS
            mark = len(dst)
            meter.check(len(states), mark)
            m = states[s]
            marked = list(compress(places, m))
            for j in candidates_of.of(marked, len(marked)):
                if any(m[i] < w for i, w in needs[j]):
                    continue
                new = list(m)
                ok = True
                for i, d in changes[j]:
                    if new[i] >= OMEGA_COUNT:
                        continue
                    new[i] += d
                    cap = capacity[i]
                    if cap is not None and new[i] > cap:
                        ok = False
                        break
                if not ok:
                    continue
                tokens = sum(new)
                a = s
                while a >= 0 and lowest[a] < tokens:
                    # only an ancestor with fewer tokens can be strictly covered
                    if total[a] < tokens:
                        old = states[a]
                        if all(x >= y for x, y in zip(new, old, strict=True)):
                            for i in places:
                                if new[i] > old[i] and uncapped[i]:
                                    new[i] = OMEGA_COUNT
                                    has_omega = True
                            tokens = sum(new)
                    a = parent[a]
                key = _key(new)
                found = index.get(key)
                if found is None:
                    found = len(states)
                    if found >= max_states:
                        raise BudgetStop(STATES)
                    meter.bytes += sys.getsizeof(key) + STATE_OVERHEAD + _PATH_BYTES
                    if meter.bytes + len(dst) * edge_cost > max_memory:
                        meter.check(found + 1, len(dst))
                    index[key] = found
                    states.append(key)
                    parent.append(s)
                    parent_label.append(j)
                    total.append(tokens)
                    lowest.append(min(lowest[s], tokens))
                src.append(s)
                label.append(j)
                dst.append(found)
            s += 1
    except BudgetStop as stop:
        stopped_by = stop.which
        del src[mark:], label[mark:], dst[mark:]
    return ReachabilityGraph(net, states, as_numpy(src), as_numpy(label), as_numpy(dst),
                             parent, parent_label, [], has_omega, encoding=TOKENS, expanded=s,
                             stopped_by=stopped_by, budget=meter.budget,
                             memory_bytes=meter.used(len(dst)))
