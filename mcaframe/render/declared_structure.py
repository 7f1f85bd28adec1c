"""A structure dict straight from a group's declarations, for groups that do not compile.

The group that refuses to compile (an algebraic loop, an input driven twice) is the one whose
picture helps most, so `mcaframe graph` falls back to describing the group as declared: the same
modules, edges and gates the plan would report, without what only compiling yields (buffer
offsets, execution levels, order). The plan's own `structure()` stays the reference; this
follows its format for the fields the renderer reads.
"""

from __future__ import annotations

from typing import Any

from mcaframe.render.structure_view import STRUCTURE_FORMAT, VECTORS

DEFAULT_CONTAINER = "main"


def declared_structure(group: Any) -> dict[str, Any]:
    """`plan.structure()`'s drawing-relevant fields, read from an uncompiled group."""
    containers: dict[int, str] = {}
    modules = []
    for node in group.walk():
        parent = node.parent if node is not group else None
        if node.container is not None:
            container = node.container
        elif parent is not None:
            container = containers[id(parent)]
        else:
            container = DEFAULT_CONTAINER
        containers[id(node)] = container
        doc = (node.doc if node.is_group else type(node).__doc__) or ""
        modules.append({
            "path": node.path,
            "name": node.name,
            "class": f"{type(node).__module__}.{type(node).__qualname__}",
            "kind": "group" if node.is_group else "module",
            "parent": parent.path if parent is not None else None,
            "container": container,
            "doc": doc.strip().splitlines()[0] if doc.strip() else "",
            "vectors": {v: list(node.element_names(v)) for v in VECTORS},
            "offsets": None,
            "parameters": node.parameters(),
            "levels": None,
        })
    groups = [node for node in group.walk() if node.is_group]
    return {
        "format": STRUCTURE_FORMAT,
        "root": group.path,
        "buffer_size": None,
        "modules": modules,
        "edges": [edge.to_dict() for node in groups for edge in node.edges],
        "gates": [gate.to_dict() for node in groups for gate in node.gates],
        "order": None,
        "containers": None,
        "compiled": False,
    }
