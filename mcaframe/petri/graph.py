"""The reachability (or coverability) graph an explorer hands to the analysis.

States are numbered in breadth-first order, so the tree path to every state is a shortest firing
sequence from m0, and the states whose successors were all computed are a prefix
(``expanded``): when a budget stopped the exploration (``stopped_by``), states from
``expanded`` on are known to be reachable but their edges are missing.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mcaframe.petri.budget import Budget
from mcaframe.petri.marking import OMEGA, Marking
from mcaframe.petri.net import Net

OMEGA_COUNT = 1 << 62
"""Internal ω: any token count >= this is unbounded."""

BITS, PACKED, TOKENS = "bits", "packed", "tokens"
"""How `ReachabilityGraph.states` holds markings: bit sets as ints (up to 64 places), bit sets
as little-endian bytes (wider nets), or token counts as bytes (all counts < 256) or tuples."""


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
    states: list  # see `encoding`; token counts use OMEGA_COUNT for ω
    src: np.ndarray
    label: np.ndarray
    dst: np.ndarray
    parent: list[int]
    parent_label: list[int]
    contacts: list[Contact] = field(default_factory=list)
    has_omega: bool = False
    encoding: str = BITS
    expanded: int = -1
    stopped_by: str | None = None
    budget: Budget | None = None
    memory_bytes: int = 0

    def __post_init__(self):
        if self.expanded < 0:
            self.expanded = len(self.states)

    @property
    def complete(self) -> bool:
        """True when every reachable marking and edge is in the graph (no budget was met)."""
        return self.stopped_by is None

    @property
    def n_states(self) -> int:
        return len(self.states)

    @property
    def n_edges(self) -> int:
        return int(self.src.size)

    @property
    def bitset(self) -> bool:
        """True when the markings are bit sets (the net was explored as a 1-safe net)."""
        return self.encoding != TOKENS

    def bits(self, state: int) -> int:
        """The marking of ``state`` as an int bit set (bit-set graphs only)."""
        value = self.states[state]
        return int.from_bytes(value, "little") if self.encoding == PACKED else value

    def tokens(self, state: int) -> list[int]:
        """Token count per place of ``state`` (ω as OMEGA_COUNT)."""
        if self.encoding == TOKENS:
            return list(self.states[state])
        bits = self.bits(state)
        return [(bits >> i) & 1 for i in range(len(self.net.places))]

    def marking(self, state: int) -> Marking:
        if self.encoding != TOKENS:
            return Marking.from_bits(self.net, self.bits(state))
        return Marking(self.net, tuple(OMEGA if n >= OMEGA_COUNT else n
                                       for n in self.states[state]))

    def sequence_to(self, state: int) -> list[int]:
        """Transition indices of a shortest firing sequence from m0 to ``state``."""
        path = []
        while state > 0:
            path.append(self.parent_label[state])
            state = self.parent[state]
        return path[::-1]

    def out_degree(self) -> np.ndarray:
        return np.bincount(self.src, minlength=self.n_states)
