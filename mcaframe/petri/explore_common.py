"""What the explorers share: the 1-safe test, transition bit masks, edge arrays."""

from __future__ import annotations

from array import array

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


def as_numpy(values: array) -> np.ndarray:
    return np.frombuffer(values, dtype=np.int64) if len(values) else np.zeros(0, np.int64)
