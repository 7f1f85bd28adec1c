"""Where a graph's content comes from: a group built by code, or an MCAP log recorded by mcaframe.

Both end as the same thing, a `Structure` plus (for a log at a time T) the inactive groups and
the net marking, so the drawing cannot depend on which one it came from.
"""

from __future__ import annotations

import logging
import sys
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import graphviz

from mcaframe.describe import declared_structure
from mcaframe.errors import StructureError
from mcaframe.render.errors import RenderError
from mcaframe.render.log_state import coordination_module, log_state, marking_at
from mcaframe.render.parts_layout import PartsLayout
from mcaframe.structure import Structure

LOG_SUFFIXES = (".mcap",)
MCAP_MAGIC = b"\x89MCAP0\r\n"


@dataclass
class GraphSource:
    """What `mcaframe graph` draws: the structure, and the run state at a moment if known."""

    name: str
    structure: Structure
    inactive: frozenset[str] = frozenset()
    origin: str = ""
    # (module path, Net, Marking or None), loaded only when a net is drawn: a log's PNML is not
    # parsed (and need not be parseable) to draw its structure
    load_nets: Callable[[], list[tuple[str, Any, Any]]] = field(default=lambda: [])
    # which part ran each module (a deployed group, or a log of a deployed run): drawn as the
    # outermost clusters
    parts: PartsLayout | None = None

    def net_graph(self, group: str | None = None) -> graphviz.Digraph:
        """The coordination net inside `group` (default: the whole target) with its marking."""
        nets = self.load_nets()
        if group:
            root = self.structure.root
            prefix = group if group == root or group.startswith(root + "/") else (
                f"{root}/{group.strip('/')}")
            nets = [n for n in nets if n[0] == prefix or n[0].startswith(prefix + "/")]
        where = f"{self.origin or self.name}" + (f" (group {group})" if group else "")
        if not nets:
            raise RenderError(f"{where}: no coordination net to draw")
        if len(nets) > 1:
            paths = ", ".join(path for path, _, _ in nets)
            raise RenderError(
                f"{where}: several coordination nets ({paths}); choose one with --group PATH"
            )
        _, net, marking = nets[0]
        return _petri_draw_net()(net, marking)


def is_log_target(target: str) -> bool:
    """A .mcap name, or any existing file that starts like an MCAP file (not a target name)."""
    path = Path(target)
    if path.suffix.lower() in LOG_SUFFIXES:
        return True
    try:
        with path.open("rb") as file:
            return file.read(len(MCAP_MAGIC)) == MCAP_MAGIC
    except OSError:
        return False


def load_source(target: str, *, at: float | None = None,
                deployment: str | None = None) -> GraphSource:
    """Resolve TARGET (registered name, `package.module:factory` or .mcap log) to a GraphSource.

    `deployment`: draw a group deployed in parts, by the deployment in that file ("": the one
    the target registers). A log of a deployed run says its parts itself."""
    if is_log_target(target):
        if deployment is not None:
            raise RenderError(f"{target}: a log says which part ran each module itself; "
                              "--deployment is for a group TARGET")
        return _from_log(Path(target), at)
    if at is not None:
        raise RenderError(f"--at {at:g} needs a log TARGET (a .mcap file), not {target!r}")
    group = _resolve_target(target)
    source = source_from_group(group, origin=target)
    if deployment is not None:
        source.parts = _deployed(target, group, deployment or None)
    return source


def _deployed(target: str, group: Any, path: str | None) -> PartsLayout:
    """The parts of `group` by the deployment file `path` (None: the target's own)."""
    from mcaframe.parts.launch import find_deployment

    return PartsLayout.from_deployment(find_deployment(target, path), group)


def source_from_group(group: Any, *, origin: str = "") -> GraphSource:
    """Describe `group` as compiled (not strict: a half-wired group can still be drawn), without
    disturbing a plan of it that is running.

    A group that does not compile is drawn as declared, after one note saying why.
    """
    try:
        with _quiet_plan_warnings():  # unconnected inputs: the drawing marks them itself
            structure = group.structure(strict=False)
    except StructureError as error:
        print(f"mcaframe: note: {group.path} does not compile, drawing it as declared: {error}",
              file=sys.stderr)
        structure = declared_structure(group)
    return GraphSource(
        name=structure.root,
        structure=structure,
        load_nets=lambda: _nets_of(group),
        origin=origin or structure.root,
    )


@contextmanager
def _quiet_plan_warnings():
    plan_log = logging.getLogger("mcaframe.plan")
    level = plan_log.level
    plan_log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        plan_log.setLevel(level)


def _resolve_target(target: str) -> Any:
    from mcaframe.targets import resolve_target

    return resolve_target(target)


def _nets_of(group: Any) -> list[tuple[str, Any, Any]]:
    """Every coordination net inside the group, with its module's current marking."""
    from mcaframe.petri import Marking, Net

    found = []
    for module in group.walk():
        net = getattr(module, "net", None)
        if isinstance(net, Net):
            marking = getattr(module, "marking", None)
            found.append((module.path, net, marking if isinstance(marking, Marking) else None))
    return found


def _from_log(path: Path, at: float | None) -> GraphSource:
    if not path.is_file():
        raise RenderError(f"no such log file: {path}")
    from mcaframe.log import open_log

    with open_log(str(path), warn=False, relative=True) as log:
        structure = log.structure
        source = GraphSource(name=structure.root, structure=structure, origin=str(path),
                             parts=PartsLayout.from_config(log.config, source=str(path)))
        if at is not None:
            source.inactive = log_state(log, structure, at).inactive
        nets = log.nets
    if nets:
        source.load_nets = lambda: [_net_from_log(path, pnml, structure, at, module or None)
                                    for module, pnml in nets.items()]
    return source


def _net_from_log(
    path: Path, pnml: str, structure: Structure, at: float | None,
    module: str | None = None,
) -> tuple[str, Any, Any]:
    """A net stored in a log, in its initial marking or (with --at) the marking then; `module`
    is the path of the module that ran it, when the log names it."""
    from mcaframe.log import open_log
    from mcaframe.petri.pnml import read_pnml

    net = read_pnml(pnml, source=f"{path} (net attachment {module or 'given'})")
    module = module or coordination_module(structure, net)
    if at is None:
        return module or "", net, None
    if module is None:
        raise RenderError(
            f"{path}: no coordination module recorded the marking of net '{net.name}' "
            "(no module has an m_<place> sensor output for each of its places)"
        )
    with open_log(str(path), warn=False, relative=True) as log:
        tokens = marking_at(log, structure, module, net, at)
    if tokens is None:
        raise RenderError(f"{path}: the marking of net '{net.name}' is not recorded by {at:g} s")
    return module, net, net.marking(tokens)


def _petri_draw_net():
    try:
        from mcaframe.petri.render import draw_net
    except ImportError as error:
        raise RenderError(
            f"drawing nets needs mcaframe.petri.render, which this installation lacks ({error})"
        ) from None
    return draw_net

