"""An immutable marking (token count per place) that knows its net, for display and lookups.

The engine itself keeps markings as bit sets (safe nets) or tuples (P/T nets); a `Marking` is
made on demand, so it can be a dict key, compared, printed and drawn in Jupyter.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

from mcaframe.petri.tokens import OMEGA

if TYPE_CHECKING:
    from mcaframe.petri.net import Net

__all__ = ["OMEGA", "Marking"]


class Marking:
    __slots__ = ("net", "tokens")

    def __init__(self, net: Net, tokens: tuple[int, ...]):
        self.net = net
        self.tokens = tuple(tokens)

    @classmethod
    def from_bits(cls, net: Net, bits: int) -> Marking:
        return cls(net, tuple((bits >> i) & 1 for i in range(len(net.places))))

    @property
    def bits(self) -> int:
        """The bit set of marked places (only meaningful for safe markings)."""
        return sum(1 << i for i, n in enumerate(self.tokens) if n)

    @property
    def marked(self) -> tuple[str, ...]:
        """Names of the places holding at least one token, in declaration order."""
        return tuple(p.name for p, n in zip(self.net.places, self.tokens, strict=True) if n)

    def __getitem__(self, place: str) -> int:
        return self.tokens[self.net.place_index(place)]

    def __iter__(self) -> Iterator[tuple[str, int]]:
        return iter(zip((p.name for p in self.net.places), self.tokens, strict=True))

    def as_dict(self) -> dict[str, int | str]:
        """{place name: tokens} for every place; ω is written as "omega"."""
        return {name: ("omega" if n == OMEGA else n) for name, n in self}

    def __eq__(self, other) -> bool:
        return (isinstance(other, Marking) and other.net is self.net
                and other.tokens == self.tokens)

    def __hash__(self) -> int:
        return hash(self.tokens)

    def __repr__(self) -> str:
        if self.net.mode == "ce":
            return f"Marking({', '.join(self.marked)})"
        parts = [f"{name}={'ω' if n == OMEGA else n}" for name, n in self if n]
        return f"Marking({', '.join(parts)})"

    def _repr_svg_(self) -> str | None:
        from mcaframe.petri.render import svg_or_none
        return svg_or_none(self.net, self)
