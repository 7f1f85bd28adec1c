"""What the explorers share: the 1-safe test, transition bit masks, candidate transitions,
edge arrays."""

from __future__ import annotations

from array import array
from collections.abc import Iterable, Sequence
from itertools import chain

import numpy as np

from mcaframe.petri.net import Net


class NotOneSafe(Exception):
    """A P/T net explored as 1-safe put a second token on a place."""


def one_safe_candidate(net: Net) -> bool:
    """An ordinary P/T net (all weights 1) whose initial marking has at most one token a place:
    worth exploring as bit sets until a place gets a second token."""
    return (net.mode == "pt" and all(p.initial <= 1 for p in net.places)
            and bool(np.all(net.pre_matrix <= 1)) and bool(np.all(net.post_matrix <= 1)))


def bit_masks(net: Net) -> tuple[list[int], list[int], list[int], list[int]]:
    """(pre, post, side, block) bit masks per transition; side = post \\ pre. A P/T net has no
    side condition (block = 0): its explorer stops at the first contact instead."""
    if net.bitmask:
        return (list(net.pre_masks), list(net.post_masks), list(net.side_masks),
                list(net.block_masks))

    def mask(row):
        return sum(1 << i for i in np.flatnonzero(row).tolist())
    pre = [mask(row) for row in net.pre_matrix]
    post = [mask(row) for row in net.post_matrix]
    side = [q & ~p for p, q in zip(pre, post, strict=True)]
    return pre, post, side, [0] * len(pre)


def initial_bits(net: Net) -> int:
    return sum(1 << i for i, p in enumerate(net.places) if p.initial)


def consumers_of_places(net: Net) -> list[list[int]]:
    """Per place, the transitions with an input arc from it."""
    return [np.flatnonzero(column).tolist() for column in net.pre_matrix.T]


class Candidates:
    """The transitions worth testing for enablement in a marking: those with an input arc from a
    marked place, and those without input places. When the marked places feed most transitions
    anyway, all of them (building the set would cost more than it saves)."""

    def __init__(self, net: Net, inputs: Sequence[object]):
        """``inputs[j]`` is falsy for a transition j without input places."""
        self.consumers = consumers_of_places(net)
        self.count = len(inputs)
        self.free = [j for j in range(self.count) if not inputs[j]]
        self.fan_out = max(1, max(map(len, self.consumers), default=1))
        self.every = list(range(self.count))

    def of(self, marked: Iterable[int], n_marked: int) -> list[int]:
        """The candidates for the ``n_marked`` marked places ``marked``, in transition order."""
        if n_marked * self.fan_out < self.count:
            consumers = self.consumers
            return sorted(set(chain(self.free, *(consumers[i] for i in marked))))
        return self.every


def as_numpy(values: array) -> np.ndarray:
    return np.frombuffer(values, dtype=np.int64) if len(values) else np.zeros(0, np.int64)
