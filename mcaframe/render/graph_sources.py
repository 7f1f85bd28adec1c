"""Where a graph's content comes from: a group built by code, or an MCAP log recorded by mcaframe.

Both end as the same thing, a structure dict plus (for a log at a time T) the inactive groups and
the net marking, so the drawing cannot depend on which one it came from.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import graphviz

from mcaframe.render.errors import RenderError
from mcaframe.render.log_state import log_state

LOG_SUFFIXES = (".mcap",)


@dataclass
class GraphSource:
    """What `mcaframe graph` draws: the structure, and the run state at a moment if known."""

    name: str
    structure: Mapping[str, Any]
    inactive: frozenset[str] = frozenset()
    origin: str = ""
    # (Net, Marking or None) pairs, loaded only when a net is drawn: a log's PNML is not parsed
    # (and need not be parseable) to draw its structure
    load_nets: Callable[[], list[tuple[Any, Any]]] = field(default=lambda: [])

    def net_graph(self) -> graphviz.Digraph:
        """The coordination net(s) with marking, drawn by mcaframe.petri.render."""
        nets = self.load_nets()
        if not nets:
            raise RenderError(f"{self.origin or self.name}: no coordination net to draw")
        draw_net = _petri_draw_net()
        if len(nets) == 1:
            net, marking = nets[0]
            return draw_net(net, marking)
        combined = graphviz.Digraph(name=f"{self.name}_nets", graph_attr={"compound": "true"})
        for number, (net, marking) in enumerate(nets):
            single = draw_net(net, marking)
            with combined.subgraph(name=f"cluster_net{number}") as cluster:
                cluster.attr(label=getattr(net, "name", f"net {number}"))
                cluster.body.extend(single.body)
        return combined


def is_log_target(target: str) -> bool:
    path = Path(target)
    return path.suffix.lower() in LOG_SUFFIXES or (":" not in target and path.is_file())


def load_source(target: str, *, at: float | None = None) -> GraphSource:
    """Resolve TARGET (registered name, `package.module:factory` or .mcap log) to a GraphSource."""
    if is_log_target(target):
        return _from_log(Path(target), at)
    if at is not None:
        raise RenderError(f"--at {at:g} needs a log TARGET (a .mcap file), not {target!r}")
    return source_from_group(_resolve_target(target), origin=target)


def source_from_group(group: Any, *, origin: str = "") -> GraphSource:
    """Compile `group` (not strict: a half-wired group can still be drawn) and describe it."""
    plan = group.compile(strict=False)
    structure = plan.structure()
    return GraphSource(
        name=structure["root"],
        structure=structure,
        load_nets=lambda: _nets_of(group),
        origin=origin or structure["root"],
    )


def _resolve_target(target: str) -> Any:
    from mcaframe.targets import resolve_target

    return resolve_target(target)


def _nets_of(group: Any) -> list[tuple[Any, Any]]:
    """Every coordination net inside the group, with its current marking when it has one."""
    try:
        from mcaframe.petri.net import Net
    except ImportError:
        return []
    found = []
    for module in group.walk():
        net = getattr(module, "net", None)
        if isinstance(net, Net):
            state = getattr(module, "state", None)
            marking = getattr(state, "marking", None)
            found.append((net, marking))
    return found


def _from_log(path: Path, at: float | None) -> GraphSource:
    if not path.is_file():
        raise RenderError(f"no such log file: {path}")
    from mcaframe.log import open_log

    with open_log(str(path), warn=False) as log:
        structure = log.structure
        source = GraphSource(name=structure["root"], structure=structure, origin=str(path))
        markings: dict[str, Any] = {}
        if at is not None:
            state = log_state(log, structure, at)
            source.inactive = state.inactive
            markings = state.markings
        pnml = log.net_pnml
    if pnml:
        source.load_nets = lambda: _nets_from_pnml(pnml, markings, origin=str(path))
    return source


def _nets_from_pnml(pnml: str, markings: Mapping[str, Any], origin: str) -> list[tuple[Any, Any]]:
    """The net stored in a log, with the marking logged for it (if --at asked for one)."""
    try:
        from mcaframe.petri.pnml import read_pnml
    except ImportError:
        raise RenderError(
            f"{origin}: the log holds a net (PNML) but this installation cannot read PNML "
            "(mcaframe.petri.pnml.read_pnml is missing)"
        ) from None
    net = read_pnml(pnml)
    if not markings:
        return [(net, None)]
    if len(markings) > 1:
        raise RenderError(f"{origin}: markings of several nets logged ({', '.join(markings)}); "
                          "the log stores one net")
    (logged,) = markings.values()
    return [(net, net.marking(logged))]


def _petri_draw_net():
    try:
        from mcaframe.petri.render import draw_net
    except ImportError as error:
        raise RenderError(
            f"drawing nets needs mcaframe.petri.render, which this installation lacks ({error})"
        ) from None
    return draw_net

