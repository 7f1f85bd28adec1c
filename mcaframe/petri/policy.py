"""How a controllable transition is chosen when several are enabled.

Candidates reach a policy already ordered by (higher priority first, then declaration order).
`PriorityPolicy` takes the first, so a net runs deterministically; `RandomPolicy` draws uniformly
among the candidates of the top priority, from its own seeded generator, for simulation and
benchmarks. Any object with the same ``choose`` method can be used instead.
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from typing import Protocol


class Policy(Protocol):
    def choose(self, candidates: Sequence[int], top: int) -> int:
        """Return one of ``candidates`` (transition indices); ``top`` is how many leading
        candidates share the highest priority."""


class PriorityPolicy:
    """Highest priority first, then declaration order: the default, deterministic."""

    def choose(self, candidates: Sequence[int], top: int) -> int:
        return candidates[0]

    def __repr__(self) -> str:
        return "PriorityPolicy()"


class RandomPolicy:
    """Uniform among the enabled controllable transitions of the highest priority (seeded)."""

    def __init__(self, seed: int | None = 0):
        self.seed = seed
        self.rng = random.Random(seed)

    def choose(self, candidates: Sequence[int], top: int) -> int:
        return candidates[int(self.rng.random() * top)]

    def __repr__(self) -> str:
        return f"RandomPolicy(seed={self.seed!r})"
