"""Structure graphs: draw a `Structure` (from a plan or a log) with graphviz.

`structure_graph` builds the `graphviz.Digraph`, `write_graph` writes it (.svg/.png/.pdf through
`dot`, or .dot), `group_svg`/`repr_svg` give inline SVG for notebooks.
"""

from mcaframe.render.errors import DotFailedError, DotNotFoundError, RenderError
from mcaframe.render.structure_graph import auto_depth, structure_graph
from mcaframe.render.svg import group_svg, repr_svg
from mcaframe.render.writer import find_dot, write_graph

__all__ = [
    "DotFailedError",
    "DotNotFoundError",
    "RenderError",
    "auto_depth",
    "find_dot",
    "group_svg",
    "repr_svg",
    "structure_graph",
    "write_graph",
]
