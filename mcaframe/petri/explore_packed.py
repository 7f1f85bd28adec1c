"""Breadth-first exploration of 1-safe nets of more than 64 places, markings as packed bytes.

A marking is the little-endian bytes of its bit set. Bytes rather than one wide int because
an int hashes to itself modulo 2**61 - 1: bit sets whose bits lie 61 apart collide, and the
dict of visited markings crawls (the 1,000-toggle net spent most of its time probing). A
transition's test and firing touch only the bytes of its own places, so a marking of thousands
of places costs a few byte operations per transition tried, and each marking only tries the
transitions that consume from one of its marked places (plus those with an empty pre-set).
Contacts are handled as in `explore_bits`.
"""

from __future__ import annotations

import sys
from array import array

import numpy as np

from mcaframe.petri.budget import STATE_OVERHEAD, STATES, BudgetStop, Meter
from mcaframe.petri.explore_common import (
    Candidates,
    NotOneSafe,
    as_numpy,
    bit_masks,
    initial_bits,
)
from mcaframe.petri.graph import PACKED, Contact, ReachabilityGraph
from mcaframe.petri.net import Net


def _byte_groups(mask: int) -> tuple[tuple[int, int], ...]:
    """(byte index, bit mask within that byte) for every byte the mask touches."""
    groups: dict[int, int] = {}
    while mask:
        low = mask & -mask
        bit = low.bit_length() - 1
        groups[bit >> 3] = groups.get(bit >> 3, 0) | (1 << (bit & 7))
        mask ^= low
    return tuple(sorted(groups.items()))


def _writes(pre: int, post: int) -> tuple[tuple[int, int, int], ...]:
    """(byte, keep mask, set mask) for every byte firing changes: new = old & keep | set."""
    cleared, filled = dict(_byte_groups(pre)), dict(_byte_groups(post))
    return tuple((b, 0xFF & ~cleared.get(b, 0), filled.get(b, 0))
                 for b in sorted(cleared.keys() | filled.keys()))


def explore_packed(net: Net, meter: Meter) -> ReachabilityGraph:
    """Reachability graph of a 1-safe exploration; raises NotOneSafe for a P/T net that is not."""
    abort_on_contact = net.mode == "pt"
    pre, post, side, block = bit_masks(net)
    pre_groups = [_byte_groups(m) for m in pre]
    side_groups = [_byte_groups(m) for m in side]
    block_groups = [_byte_groups(m) for m in block]
    writes = [_writes(p, q) for p, q in zip(pre, post, strict=True)]
    n_bytes = (len(net.places) + 7) // 8
    candidates_of = Candidates(net, pre)
    max_states, max_memory, edge_cost = meter.max_states, meter.max_memory, meter.edge_bytes
    key0 = initial_bits(net).to_bytes(n_bytes, "little")
    state_bytes = sys.getsizeof(key0) + STATE_OVERHEAD
    index, states, parent, parent_label = {key0: 0}, [key0], [-1], [-1]
    src, label, dst = array("q"), array("q"), array("q")
    contacts: list[Contact] = []
    seen_places: set[int] = set()
    meter.bytes += state_bytes
    s = 0
    mark = 0
    stopped_by = None
    try:
        while s < len(states):  # states are appended in discovery order: this is BFS
            mark = len(dst)
            meter.check(len(states), mark)
            key = states[s]
            marked = np.flatnonzero(np.unpackbits(np.frombuffer(key, dtype=np.uint8),
                                                  bitorder="little"))
            for j in candidates_of.of(marked.tolist(), marked.size):
                enabled = True
                for b, m in pre_groups[j]:
                    if key[b] & m != m:
                        enabled = False
                        break
                if not enabled:
                    continue
                for b, m in side_groups[j]:
                    if key[b] & m:
                        if abort_on_contact:
                            raise NotOneSafe
                        _record_contacts(key, side_groups[j], s, j, seen_places, contacts)
                        break
                blocked = False
                for b, m in block_groups[j]:
                    if key[b] & m:
                        blocked = True
                        break
                if blocked:
                    continue
                new = bytearray(key)
                for b, keep, put in writes[j]:
                    new[b] = new[b] & keep | put
                n = bytes(new)
                found = index.get(n)
                if found is None:
                    found = len(states)
                    if found >= max_states:
                        raise BudgetStop(STATES)
                    meter.bytes += state_bytes
                    if meter.bytes + len(dst) * edge_cost > max_memory:
                        meter.check(found + 1, len(dst))
                    index[n] = found
                    states.append(n)
                    parent.append(s)
                    parent_label.append(j)
                src.append(s)
                label.append(j)
                dst.append(found)
            s += 1
    except BudgetStop as stop:
        stopped_by = stop.which
        del src[mark:], label[mark:], dst[mark:]
    return ReachabilityGraph(net, states, as_numpy(src), as_numpy(label), as_numpy(dst),
                             parent, parent_label, contacts, encoding=PACKED, expanded=s,
                             stopped_by=stopped_by, budget=meter.budget,
                             memory_bytes=meter.used(len(dst)))


def _record_contacts(key: bytes, groups, state: int, transition: int, seen: set[int],
                     contacts: list[Contact]) -> None:
    """One contact per place, at the first (shortest-path) marking where it occurs."""
    for b, m in groups:
        hit = key[b] & m
        for bit in range(8):
            place = 8 * b + bit
            if hit >> bit & 1 and place not in seen:
                seen.add(place)
                contacts.append(Contact(state, transition, place))
