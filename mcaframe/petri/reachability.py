"""Reachability (and coverability) graphs: every marking reachable from m0, with its edges.

Safe nets (bit-set markings) are explored breadth first, one frontier at a time, with the
enabling test vectorised over frontier x transitions in numpy (places <= 64), so the
Table 2 generalisation with 4107 transitions explores in milliseconds. Other P/T nets are
explored with the Karp-Miller construction: a marking that strictly covers one of its ancestors
gets ω on the growing places, so unbounded nets terminate and are reported as unbounded.
BFS order makes the tree path to every state a shortest firing sequence from m0.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from mcaframe.petri.errors import StateSpaceTooLarge
from mcaframe.petri.marking import OMEGA, Marking
from mcaframe.petri.net import Net

DEFAULT_MAX_STATES = 1_000_000
_W = 1 << 62  # internal ω: any count >= _W is unbounded
_CHUNK_CELLS = 1 << 21  # frontier x transitions cells per numpy step (bounds memory)


@dataclass
class Contact:
    """A reachable marking where t's pre-set is marked but a place of post(t) \\ pre(t) is
    already marked: the plain token game would put a second token there (C/E: unsafe)."""

    state: int
    transition: int
    place: int


@dataclass
class ReachabilityGraph:
    net: Net
    states: list  # bit sets (safe nets) or token tuples (internal ω = _W)
    src: np.ndarray
    label: np.ndarray
    dst: np.ndarray
    parent: list[int]
    parent_label: list[int]
    contacts: list[Contact] = field(default_factory=list)
    has_omega: bool = False

    @property
    def n_states(self) -> int:
        return len(self.states)

    @property
    def n_edges(self) -> int:
        return int(self.src.size)

    def marking(self, state: int) -> Marking:
        value = self.states[state]
        if isinstance(value, int):
            return Marking.from_bits(self.net, value)
        return Marking(self.net, tuple(OMEGA if n >= _W else n for n in value))

    def sequence_to(self, state: int) -> list[int]:
        """Transition indices of a shortest firing sequence from m0 to ``state``."""
        path = []
        while state > 0:
            path.append(self.parent_label[state])
            state = self.parent[state]
        return path[::-1]

    def out_degree(self) -> np.ndarray:
        return np.bincount(self.src, minlength=self.n_states)


def reachability_graph(net: Net, *, max_states: int = DEFAULT_MAX_STATES) -> ReachabilityGraph:
    """The reachability graph of a safe net, or the Karp-Miller coverability graph otherwise."""
    if net.bitmask:
        if len(net.places) <= 64:
            return _explore_bits_numpy(net, max_states)
        return _explore_bits_python(net, max_states)
    return _explore_tokens(net, max_states)


def _too_large(net: Net, max_states: int) -> StateSpaceTooLarge:
    return StateSpaceTooLarge(f"net '{net.name}': more than {max_states} reachable markings; "
                              "raise max_states or reduce the net")


def _explore_bits_numpy(net: Net, max_states: int) -> ReachabilityGraph:
    pre = np.array(net.pre_masks, dtype=np.uint64)
    post = np.array(net.post_masks, dtype=np.uint64)
    block = np.array(net.block_masks, dtype=np.uint64)
    side = np.array(net.side_masks, dtype=np.uint64)
    keep = ~pre
    any_side = bool(side.any())
    m0 = net.initial_bits
    index = {m0: 0}
    states = [m0]
    parent, parent_label = [-1], [-1]
    srcs, labels, dsts = [], [], []
    contacts: list[Contact] = []
    contact_places: set[int] = set()
    frontier = np.array([m0], dtype=np.uint64)
    frontier_ids = np.array([0], dtype=np.int64)
    # Transitions sharing a pre-set are tested once: in the Table 2 family all 2^n - 1 start
    # transitions need the same "all ready" places, so the test costs states x distinct pre-sets.
    unique_pre, group_of = np.unique(pre, return_inverse=True)
    group_of = group_of.ravel()
    members = np.argsort(group_of, kind="stable")
    group_size = np.bincount(group_of, minlength=unique_pre.size)
    group_start = np.concatenate(([0], np.cumsum(group_size)[:-1]))
    chunk = max(1, _CHUNK_CELLS // max(1, unique_pre.size))
    zero = np.uint64(0)
    while frontier.size:
        next_states, next_ids = [], []
        for start in range(0, frontier.size, chunk):
            f = frontier[start:start + chunk]
            ids = frontier_ids[start:start + chunk]
            ok_rows, ok_groups = np.nonzero((~f[:, None] & unique_pre) == zero)
            if not ok_rows.size:
                continue
            counts = group_size[ok_groups]
            rows = np.repeat(ok_rows, counts)
            offsets = np.arange(rows.size) - np.repeat(np.cumsum(counts) - counts, counts)
            cols = members[np.repeat(group_start[ok_groups], counts) + offsets]
            order = np.lexsort((cols, rows))
            rows, cols = rows[order], cols[order]
            fr = f[rows]
            if any_side:
                touched = np.nonzero((fr & side[cols]) != zero)[0]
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
            for u in order:
                value = unique_list[u]
                found = index.get(value)
                if found is None:
                    found = len(states)
                    if found >= max_states:
                        raise _too_large(net, max_states)
                    index[value] = found
                    states.append(value)
                    k = first_list[u]
                    parent.append(parent_of[k])
                    parent_label.append(cols_list[k])
                    next_states.append(value)
                    next_ids.append(found)
                unique_ids[u] = found
            unique_ids = np.array(unique_ids, dtype=np.int64)
            srcs.append(ids[rows])
            labels.append(cols.astype(np.int64))
            dsts.append(unique_ids[inverse.ravel()])
        frontier = np.array(next_states, dtype=np.uint64)
        frontier_ids = np.array(next_ids, dtype=np.int64)
    return _finish(net, states, srcs, labels, dsts, parent, parent_label, contacts, False)


def _explore_bits_python(net: Net, max_states: int) -> ReachabilityGraph:
    masks = list(zip(net.pre_masks, net.block_masks, net.side_masks, net.post_masks,
                     strict=True))
    m0 = net.initial_bits
    index, states, parent, parent_label = {m0: 0}, [m0], [-1], [-1]
    src, label, dst = [], [], []
    contacts: list[Contact] = []
    seen_places: set[int] = set()
    queue = deque([0])
    while queue:
        s = queue.popleft()
        m = states[s]
        for j, (pre, block, side, post) in enumerate(masks):
            if m & pre != pre:
                continue
            if m & side:
                hit = m & side
                for place in range(hit.bit_length()):
                    if hit >> place & 1 and place not in seen_places:
                        seen_places.add(place)
                        contacts.append(Contact(s, j, place))
            if m & block:
                continue
            n = (m & ~pre) | post
            found = index.get(n)
            if found is None:
                found = len(states)
                if found >= max_states:
                    raise _too_large(net, max_states)
                index[n] = found
                states.append(n)
                parent.append(s)
                parent_label.append(j)
                queue.append(found)
            src.append(s)
            label.append(j)
            dst.append(found)
    return _finish(net, states, [np.array(src, dtype=np.int64)], [np.array(label, np.int64)],
                   [np.array(dst, np.int64)], parent, parent_label, contacts, False)


def _explore_tokens(net: Net, max_states: int) -> ReachabilityGraph:
    arcs = list(zip(net.input_arcs, net.change_arcs, strict=True))
    capacity = net.capacities
    m0 = tuple(p.initial for p in net.places)
    index, states, parent, parent_label = {m0: 0}, [m0], [-1], [-1]
    src, label, dst = [], [], []
    has_omega = False
    queue = deque([0])
    while queue:
        s = queue.popleft()
        m = states[s]
        for j, (needs, delta) in enumerate(arcs):
            if any(m[i] < w for i, w in needs):
                continue
            new = list(m)
            ok = True
            for i, d in delta:
                if new[i] >= _W:
                    continue
                new[i] += d
                if capacity[i] is not None and new[i] > capacity[i]:
                    ok = False
                    break
            if not ok:
                continue
            # Karp-Miller acceleration: strictly covering an ancestor means the path pumps.
            a = s
            while a >= 0:
                old = states[a]
                if all(x >= y for x, y in zip(new, old, strict=True)) and tuple(new) != old:
                    for i, (x, y) in enumerate(zip(new, old, strict=True)):
                        if x > y:
                            new[i] = _W
                            has_omega = True
                a = parent[a]
            key = tuple(new)
            found = index.get(key)
            if found is None:
                found = len(states)
                if found >= max_states:
                    raise _too_large(net, max_states)
                index[key] = found
                states.append(key)
                parent.append(s)
                parent_label.append(j)
                queue.append(found)
            src.append(s)
            label.append(j)
            dst.append(found)
    return _finish(net, states, [np.array(src, dtype=np.int64)], [np.array(label, np.int64)],
                   [np.array(dst, np.int64)], parent, parent_label, [], has_omega)


def _finish(net, states, srcs, labels, dsts, parent, parent_label, contacts, has_omega):
    def join(parts):
        return np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)

    return ReachabilityGraph(net, states, join(srcs), join(labels), join(dsts), parent,
                             parent_label, contacts, has_omega)


def strongly_connected_components(n: int, src: np.ndarray, dst: np.ndarray) -> list[int]:
    """Component number of every node (iterative Tarjan; components in reverse topological
    order, so component 0 is a bottom component)."""
    order = np.argsort(src, kind="stable")
    targets = dst[order].tolist()
    indptr = np.searchsorted(src[order], np.arange(n + 1)).tolist()
    index = [-1] * n
    low = [0] * n
    on_stack = [False] * n
    comp = [-1] * n
    stack: list[int] = []
    counter = 0
    n_comp = 0
    for root in range(n):
        if index[root] != -1:
            continue
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack[root] = True
        work = [[root, indptr[root]]]
        while work:
            frame = work[-1]
            v, ptr = frame
            if ptr < indptr[v + 1]:
                frame[1] = ptr + 1
                w = targets[ptr]
                if index[w] == -1:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack[w] = True
                    work.append([w, indptr[w]])
                elif on_stack[w] and index[w] < low[v]:
                    low[v] = index[w]
                continue
            work.pop()
            if work:
                u = work[-1][0]
                if low[v] < low[u]:
                    low[u] = low[v]
            if low[v] == index[v]:
                while True:
                    w = stack.pop()
                    on_stack[w] = False
                    comp[w] = n_comp
                    if w == v:
                        break
                n_comp += 1
    return comp
