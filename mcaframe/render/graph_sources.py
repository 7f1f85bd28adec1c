"""Where a graph's content comes from: a group built by code, or an MCAP log recorded by mcaframe.

Both end as the same thing, a structure dict plus (for a log at a time T) the inactive groups and
the net marking, so the drawing cannot depend on which one it came from.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import graphviz

from mcaframe.render.errors import RenderError

LOG_SUFFIXES = (".mcap",)


@dataclass
class GraphSource:
    """What `mcaframe graph` draws: the structure, and the run state at a moment if known."""

    name: str
    structure: Mapping[str, Any]
    inactive: frozenset[str] = frozenset()
    nets: list[tuple[Any, Any]] = field(default_factory=list)  # (Net, Marking or None)
    origin: str = ""

    def net_graph(self) -> graphviz.Digraph:
        """The coordination net(s) with marking, drawn by mcaframe.petri.render."""
        if not self.nets:
            raise RenderError(f"{self.origin or self.name}: no coordination net to draw")
        draw_net = _petri_draw_net()
        if len(self.nets) == 1:
            net, marking = self.nets[0]
            return draw_net(net, marking)
        combined = graphviz.Digraph(name=f"{self.name}_nets", graph_attr={"compound": "true"})
        for number, (net, marking) in enumerate(self.nets):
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
        nets=_nets_of(group),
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
    import mcaframe.log as log

    if not hasattr(log, "read_structure"):
        raise RenderError(
            f"{path}: this installation cannot read logs (mcaframe.log.read_structure is missing)"
        )
    structure = log.read_structure(path)
    source = GraphSource(name=structure["root"], structure=structure, origin=str(path))
    state = _log_state(log, path, at)
    source.inactive = state.get("inactive", frozenset())
    source.nets = state.get("nets", [])
    return source


def _log_state(log: Any, path: Path, at: float | None) -> dict[str, Any]:
    """Inactive groups and net marking from the log at `at` seconds (none asked: nothing)."""
    if at is None:
        return {}
    raise RenderError(f"{path}: --at is not supported by this installation's log reader")


def _petri_draw_net():
    try:
        from mcaframe.petri.render import draw_net
    except ImportError as error:
        raise RenderError(
            f"drawing nets needs mcaframe.petri.render, which this installation lacks ({error})"
        ) from None
    return draw_net

