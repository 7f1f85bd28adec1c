"""Breadth-first exploration of 1-safe nets of up to 64 places, markings as Python ints.

The enabling test is vectorised over frontier x transitions in numpy, so the Table 2
generalisation with 4107 transitions explores in milliseconds. It serves C/E nets (a contact is
recorded, and blocks the transition under the side-condition rule) and ordinary P/T nets that
start 1-safe: for those a contact means a place would get a second token, so `NotOneSafe` is
raised and the caller explores token counts instead. Wider nets use `explore_packed`.
"""

from __future__ import annotations

import sys

import numpy as np

from mcaframe.petri.budget import STATE_OVERHEAD, STATES, BudgetStop, Meter
from mcaframe.petri.explore_common import NotOneSafe, bit_masks, initial_bits
from mcaframe.petri.graph import Contact, ReachabilityGraph
from mcaframe.petri.net import Net

MAX_PLACES = 64
_CHUNK_CELLS = 1 << 21  # frontier x pre-set cells per numpy step (bounds memory)
_TEST_CELL_BYTES = 9  # the enabling test: a uint64 and a bool per cell
_FIRING_BYTES = 160  # working arrays per candidate firing (rows, columns, successors, order)
_BIT_STATE_BYTES = sys.getsizeof(1 << 63) + STATE_OVERHEAD


def explore_bits(net: Net, meter: Meter) -> ReachabilityGraph:
    """Reachability graph of a 1-safe exploration; raises NotOneSafe for a P/T net that is not."""
    abort_on_contact = net.mode == "pt"
    pre_l, post_l, side_l, block_l = bit_masks(net)
    pre = np.array(pre_l, dtype=np.uint64)
    post = np.array(post_l, dtype=np.uint64)
    block = np.array(block_l, dtype=np.uint64)
    side = np.array(side_l, dtype=np.uint64)
    keep = ~pre
    any_side = bool(side.any())
    max_states, max_memory = meter.max_states, meter.max_memory
    m0 = initial_bits(net)
    index = {m0: 0}
    states = [m0]
    parent, parent_label = [-1], [-1]
    srcs: list[np.ndarray] = []
    labels: list[np.ndarray] = []
    dsts: list[np.ndarray] = []
    n_edges = 0
    contacts: list[Contact] = []
    contact_places: set[int] = set()
    meter.bytes += _BIT_STATE_BYTES
    frontier = np.array([m0], dtype=np.uint64)
    frontier_ids = np.array([0], dtype=np.int64)
    # Transitions sharing a pre-set are tested once: in the Table 2 family all 2^n - 1 start
    # transitions need the same "all ready" places, so the test costs states x distinct pre-sets.
    unique_pre, group_of = np.unique(pre, return_inverse=True)
    group_of = group_of.ravel()
    members = np.argsort(group_of, kind="stable")
    group_size = np.bincount(group_of, minlength=unique_pre.size)
    group_start = np.concatenate(([0], np.cumsum(group_size)[:-1]))
    cells = min(_CHUNK_CELLS, max(1 << 10, int(min(max_memory, 1 << 40)) // (4 * _FIRING_BYTES)))
    chunk = max(1, cells // max(1, unique_pre.size))
    zero = np.uint64(0)
    expanded = 0
    stopped_by = None
    try:
        while frontier.size:
            next_states, next_ids = [], []
            for start in range(0, frontier.size, chunk):
                expanded = int(frontier_ids[start])
                f = frontier[start:start + chunk]
                ids = frontier_ids[start:start + chunk]
                meter.check(len(states), n_edges, f.size * unique_pre.size * _TEST_CELL_BYTES)
                ok_rows, ok_groups = np.nonzero((~f[:, None] & unique_pre) == zero)
                if not ok_rows.size:
                    continue
                counts = group_size[ok_groups]
                meter.check(len(states), n_edges, int(counts.sum()) * _FIRING_BYTES)
                rows = np.repeat(ok_rows, counts)
                offsets = np.arange(rows.size) - np.repeat(np.cumsum(counts) - counts, counts)
                cols = members[np.repeat(group_start[ok_groups], counts) + offsets]
                order = np.lexsort((cols, rows))
                rows, cols = rows[order], cols[order]
                fr = f[rows]
                if any_side:
                    touched = np.nonzero((fr & side[cols]) != zero)[0]
                    if touched.size and abort_on_contact:
                        raise NotOneSafe
                    for k in touched.tolist():
                        hit = int(fr[k] & side[cols[k]])
                        for place in range(len(net.places)):
                            if hit >> place & 1 and place not in contact_places:
                                contact_places.add(place)
                                contacts.append(Contact(int(ids[rows[k]]), int(cols[k]), place))
                enabled = (fr & block[cols]) == zero
                rows, cols, fr = rows[enabled], cols[enabled], fr[enabled]
                if not rows.size:
                    continue
                successors = (fr & keep[cols]) | post[cols]
                unique, first, inverse = np.unique(successors, return_index=True,
                                                   return_inverse=True)
                # visit new markings in order of first appearance so BFS parents stay shortest
                order = np.argsort(first, kind="stable").tolist()
                unique_list, first_list = unique.tolist(), first.tolist()
                parent_of = ids[rows].tolist()
                cols_list = cols.tolist()
                unique_ids = [0] * len(unique_list)
                edge_bytes = n_edges * meter.edge_bytes
                for u in order:
                    value = unique_list[u]
                    found = index.get(value)
                    if found is None:
                        found = len(states)
                        if found >= max_states:
                            raise BudgetStop(STATES)
                        meter.bytes += _BIT_STATE_BYTES
                        if meter.bytes + edge_bytes > max_memory:
                            meter.check(found + 1, n_edges)
                        index[value] = found
                        states.append(value)
                        k = first_list[u]
                        parent.append(parent_of[k])
                        parent_label.append(cols_list[k])
                        next_states.append(value)
                        next_ids.append(found)
                    unique_ids[u] = found
                unique_id_array = np.array(unique_ids, dtype=np.int64)
                srcs.append(ids[rows])
                labels.append(cols.astype(np.int64))
                dsts.append(unique_id_array[inverse.ravel()])
                n_edges += rows.size
            frontier = np.array(next_states, dtype=np.uint64)
            frontier_ids = np.array(next_ids, dtype=np.int64)
        expanded = len(states)
    except BudgetStop as stop:
        stopped_by = stop.which
    return ReachabilityGraph(net, states, _join(srcs), _join(labels), _join(dsts), parent,
                             parent_label, contacts, expanded=expanded, stopped_by=stopped_by,
                             budget=meter.budget, memory_bytes=meter.used(n_edges))


def _join(parts: list[np.ndarray]) -> np.ndarray:
    return np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)
