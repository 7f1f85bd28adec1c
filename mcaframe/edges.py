"""Edges: element-by-element connections between port vectors, checked when they are made.

Sensor edges carry data up (so -> si), control edges carry commands down (co -> ci). Cross
edges (so -> ci, co -> si) and delay edges are explicit, because a sensor output wired into a
controller input by accident is a classic integration bug that the type of the edge catches.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from mcaframe.errors import StructureError

if TYPE_CHECKING:
    from mcaframe.module import Module

EDGE_KINDS = ("sensor", "control", "cross", "delay")

INPUT_VECTORS = ("si", "ci")
OUTPUT_VECTORS = ("so", "co")


@dataclass(frozen=True)
class Edge:
    """One declared edge; `pairs` lists (source element index, destination element index)."""

    kind: str
    owner: Module
    src: Module
    src_vector: str
    dst: Module
    dst_vector: str
    pairs: tuple[tuple[int, int], ...]
    index_range: tuple[int, int, int] | None = None
    export: bool = False

    def describe_end(self, end: str) -> str:
        module = self.src if end == "src" else self.dst
        vector = self.src_vector if end == "src" else self.dst_vector
        return f"{module.path}.{vector}"


def resolve_pairs(
    src: Module,
    src_vector: str,
    dst: Module,
    dst_vector: str,
    mapping: Mapping[str, str] | Sequence[str | tuple[str, str]] | None,
    src_start: int | None,
    count: int | None,
    dst_start: int | None,
) -> tuple[tuple[tuple[int, int], ...], tuple[int, int, int] | None]:
    """Turn the three ways of naming elements into index pairs, with errors naming both ends."""
    src_names = src.element_names(src_vector)
    dst_names = dst.element_names(dst_vector)
    ends = f"{src.path}.{src_vector} -> {dst.path}.{dst_vector}"
    ranged = src_start is not None or count is not None or dst_start is not None
    if ranged:
        if mapping is not None:
            raise StructureError(f"edge {ends}: give either element names or an index range")
        src_start = 0 if src_start is None else src_start
        dst_start = 0 if dst_start is None else dst_start
        if count is None:
            count = len(src_names) - src_start
        if count <= 0 or src_start < 0 or dst_start < 0:
            raise StructureError(
                f"edge {ends}: index range needs count > 0 and starts >= 0 "
                f"(got src_start={src_start}, count={count}, dst_start={dst_start})"
            )
        if src_start + count > len(src_names) or dst_start + count > len(dst_names):
            raise StructureError(
                f"edge {ends}: size mismatch: {count} elements from index {src_start} of "
                f"{src.path}.{src_vector} ({len(src_names)} elements) to index {dst_start} of "
                f"{dst.path}.{dst_vector} ({len(dst_names)} elements)"
            )
        ranged_pairs = tuple((src_start + k, dst_start + k) for k in range(count))
        return ranged_pairs, (src_start, count, dst_start)
    if mapping is None:
        common = [name for name in src_names if name in set(dst_names)]
        if not common:
            raise StructureError(
                f"edge {ends}: no element names in common; pass a mapping or an index range "
                f"(source has {', '.join(src_names) or 'no elements'}; destination has "
                f"{', '.join(dst_names) or 'no elements'})"
            )
        named = [(name, name) for name in common]
    elif isinstance(mapping, Mapping):
        named = list(mapping.items())
    else:
        named = []
        for item in mapping:
            pair = (item, item) if isinstance(item, str) else tuple(item)
            if len(pair) != 2:
                raise StructureError(f"edge {ends}: mapping entry {item!r} is neither an element "
                                     "name nor a (source, destination) pair")
            named.append((pair[0], pair[1]))
    pairs: list[tuple[int, int]] = []
    for src_name, dst_name in named:
        if src_name not in src_names:
            raise StructureError(
                f"edge {ends}: unknown element '{src_name}' in {src.path}.{src_vector} "
                f"(known: {', '.join(src_names) or 'none'})"
            )
        if dst_name not in dst_names:
            raise StructureError(
                f"edge {ends}: unknown element '{dst_name}' in {dst.path}.{dst_vector} "
                f"(known: {', '.join(dst_names) or 'none'})"
            )
        pairs.append((src_names.index(src_name), dst_names.index(dst_name)))
    if not pairs:
        raise StructureError(f"edge {ends}: the mapping is empty")
    return tuple(pairs), None
