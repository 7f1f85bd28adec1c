"""Inline SVG for notebooks: what a Group's `_repr_svg_` returns."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from mcaframe.render.errors import DotNotFoundError
from mcaframe.render.structure_graph import auto_depth, structure_graph
from mcaframe.render.writer import run_dot
from mcaframe.structure import Structure


def group_svg(structure: Structure | Mapping[str, Any], **options: Any) -> str:
    """SVG text of a structure (or its JSON form); options as for `structure_graph` (depth,
    group, ports...).

    Without `depth`, a large structure opens only as many group levels as stay readable inline
    (`auto_depth`); pass depth=None to open all. Raises DotNotFoundError when `dot` is missing
    (use `repr_svg` where None is the right answer).
    """
    if "depth" not in options:
        options["depth"] = auto_depth(structure, group=options.get("group"))
    graph = structure_graph(structure, **options)
    return run_dot(graph.source, "svg").decode("utf-8")


def repr_svg(structure: Structure | Mapping[str, Any], **options: Any) -> str | None:
    """`group_svg`, or None without `dot`: Jupyter then falls back to the text repr."""
    try:
        return group_svg(structure, **options)
    except DotNotFoundError:
        return None
