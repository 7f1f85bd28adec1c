"""Shared inputs: a module reads its producers' sensor outputs in place where a copy would be
redundant.

A sensor input vector is shared (made a read-only view of the producing slots) when every
element is driven by a sense-pass link (so -> si, no delay, same container) from one contiguous
run of leaf sensor outputs whose producers write them in `sense()` (`Module.output_passes`).
Each producer then runs before the consumer in the sense pass and writes those outputs nowhere
else, so from the consumer's copy slot to the end of its control pass it reads exactly what a
copy would hold. A copy costs as much as a small module (0.14 µs per edge on 7 floats,
measured); Simulink and Drake share upstream outputs the same way.

A failed unit's `stop()` hooks run after the rest of its cycle (`Partition._recover`), so what
they write reaches consumers from the next cycle on, read in place or copied alike.

Controller inputs are always copied: a consumer reads them until its next control pass, across
the cycle boundary, where controller outputs also change outside `control()` (safe outputs of a
gated-off group, replay feeds, hooks), so only a copy keeps last cycle's command.

Every fully driven input vector is read-only to its module, shared or copied, so writing into an
input fails the same way whatever the wiring (unless sharing is off: then inputs stay writable,
for modules that use them as scratch). The shared inputs' own slots are refreshed at the end of
each cycle (`Partition`), so the buffer a recorder or a hand-over reads is complete at every
cycle boundary.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

from mcaframe.copies import Link
from mcaframe.layout import PlanLayout
from mcaframe.pass_check import output_pass


@dataclass(frozen=True)
class InputBinding:
    """A fully driven input vector: read-only, and read in place from `shared_from` (the first
    producing slot) when it is shared."""

    node: int
    vector: str
    width: int
    shared_from: int | None


@dataclass(frozen=True)
class InputSharing:
    links: tuple[Link, ...]  # the links whose destination reads its producer in place
    bindings: tuple[InputBinding, ...]
    shared: frozenset[Link] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "shared", frozenset(self.links))


def share_inputs(layout: PlanLayout, enabled: bool) -> InputSharing:
    """Decide which sensor inputs are read in place (and which inputs become read-only)."""
    driven: dict[tuple[int, str], list[Link]] = defaultdict(list)
    for link in layout.links:
        owner = layout.slot_owners[link.dst]
        if not layout.nodes[owner.node].is_group:
            driven[(owner.node, owner.vector)].append(link)
    if not enabled:
        return InputSharing((), ())
    shared: list[Link] = []
    bindings: list[InputBinding] = []
    for (index, vector), links in driven.items():
        width = layout.width(index, vector)
        if len(links) != width:
            continue  # partly driven: the module may write the rest itself
        links.sort(key=lambda lk: lk.dst)
        start = links[0].src
        shareable = vector == "si" and all(
            lk.phase == "sense" and lk.src == start + k
            and not (producer := layout.nodes[layout.node_of_slot(lk.src)]).is_group
            and layout.vector_of_slot(lk.src) == "so"
            and output_pass(producer, "so") == "sense"
            for k, lk in enumerate(links))
        if shareable:
            shared.extend(links)
        bindings.append(InputBinding(index, vector, width, start if shareable else None))
    return InputSharing(tuple(shared), tuple(bindings))
