"""Structure graphs: draw a `Structure` (from a plan or a log) with graphviz.

`structure_graph` builds the `graphviz.Digraph`, `write_graph` writes it (.svg/.png/.pdf through
`dot`, or .dot), `group_svg`/`repr_svg` give inline SVG for notebooks. `parts_graph` draws a
deployed group with each part (`PartsLayout`, from a deployment or a log) the outermost cluster.
"""

from mcaframe.render.errors import DotFailedError, DotNotFoundError, RenderError
from mcaframe.render.parts_graph import parts_graph
from mcaframe.render.parts_layout import PartInfo, PartsLayout
from mcaframe.render.structure_graph import auto_depth, structure_graph
from mcaframe.render.svg import group_svg, repr_svg
from mcaframe.render.writer import find_dot, write_graph

__all__ = [
    "DotFailedError",
    "DotNotFoundError",
    "PartInfo",
    "PartsLayout",
    "RenderError",
    "auto_depth",
    "find_dot",
    "group_svg",
    "parts_graph",
    "repr_svg",
    "structure_graph",
    "write_graph",
]
