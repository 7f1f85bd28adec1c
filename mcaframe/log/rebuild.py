"""Rebuild the recorded graph: from a TARGET, or from the class paths stored in the log.

Rebuilding from the log works for module classes that can be constructed as
`cls(name, sensor_inputs=..., ..., **parameters)` or `cls(name, **parameters)` and then have the
recorded element names; a class that needs other constructor arguments (joint lists, a bus)
cannot be rebuilt from the structure alone, and the error says which module and why, so the user
can pass a TARGET (`package.module:factory`) instead. The current code of each class is used:
that is the point of `replay --check` (re-test a changed controller against an old run). A
module's `__removed__` (name -> what replaced it) turns a class that is gone into that message.
"""

from __future__ import annotations

import importlib
import json
from typing import Any

from mcaframe.errors import MissingDependencyError
from mcaframe.log.errors import ReplayError
from mcaframe.ports import VECTORS
from mcaframe.structure import ModuleInfo, Structure

_KEYWORDS = {"si": "sensor_inputs", "so": "sensor_outputs", "ci": "controller_inputs",
             "co": "controller_outputs"}


def _import_class(path: str, module_path: str):
    module_name, _, qualname = path.rpartition(".")
    if not module_name or module_name == "__main__":
        raise ReplayError(
            f"cannot rebuild '{module_path}': its class '{path}' was defined in a script "
            "(__main__), which cannot be imported again; give a TARGET (package.module:factory)")
    import_error: ImportError | None = None
    try:
        obj: Any = importlib.import_module(module_name)
    except MissingDependencyError:
        raise  # names the extra to install: more to the point than "cannot be imported"
    except ImportError as error:
        # nested qualnames (Outer.Inner): import the longest importable prefix
        import_error = error
        parts = path.split(".")
        for cut in range(len(parts) - 1, 0, -1):
            try:
                obj = importlib.import_module(".".join(parts[:cut]))
                qualname = ".".join(parts[cut:])
                break
            except ImportError:
                continue
        else:
            raise ReplayError(f"cannot rebuild '{module_path}': class '{path}' cannot be "
                              f"imported ({error}); give a TARGET") from None
    for part in qualname.split("."):
        if import_error is not None and not hasattr(obj, part):
            # no nested class either: the module itself is what is missing (say why)
            raise ReplayError(f"cannot rebuild '{module_path}': class '{path}' cannot be "
                              f"imported ({import_error}); give a TARGET")
        removed = getattr(obj, "__removed__", None)
        if isinstance(removed, dict) and part in removed and not hasattr(obj, part):
            raise ReplayError(f"cannot rebuild '{module_path}': class '{path}' is gone: "
                              f"{removed[part]}")
        if "<locals>" in part or not hasattr(obj, part):
            raise ReplayError(f"cannot rebuild '{module_path}': class '{path}' is not reachable "
                              "by import (defined inside a function?); give a TARGET")
        obj = getattr(obj, part)
    return obj


def _construct_leaf(info: ModuleInfo):
    cls = _import_class(info.class_path, info.path)
    params = info.parameter_values()
    names = {v: list(info.vectors[v]) for v in VECTORS}
    attempts = [
        ("cls(name, sensor_inputs=..., ..., **parameters)",
         lambda: cls(info.name, **{_KEYWORDS[v]: names[v] for v in VECTORS}, **params)),
        ("cls(name, **parameters)", lambda: cls(info.name, **params)),
    ]
    failures = []
    for description, build in attempts:
        try:
            module = build()
        except Exception as error:  # noqa: BLE001 - each attempt's failure is reported
            failures.append(f"{description}: {type(error).__name__}: {error}")
            continue
        got = {v: list(module.element_names(v)) for v in VECTORS}
        if got == names:
            return module
        failures.append(f"{description}: built element names {json.dumps(got)} differ from "
                        f"the recorded {json.dumps(names)}")
    raise ReplayError(f"cannot rebuild '{info.path}' (class {info.class_path}) from the log: "
                      + "; ".join(failures) + ". Give a TARGET (package.module:factory) that "
                      "builds the graph")


def _stand_in(info: ModuleInfo):
    """A module that only carries the recorded element names: replay writes its vectors from
    the log and never calls it, so its real class (and constructor arguments) is not needed."""
    from mcaframe.log.played import PlayedModule

    module = PlayedModule(info.name, **{_KEYWORDS[v]: list(info.vectors[v]) for v in VECTORS})
    module.recorded_class = info.class_path
    return module


def rebuild_from_structure(structure: Structure, live: set[str] | None = None):
    """A fresh Group equal to the recorded one (same paths, elements, edges, parameters).

    With `live` given, only those leaves are built from their classes; every other leaf is a
    stand-in with the recorded element names (replay plays it from the log)."""
    from mcaframe.group import Group

    modules: dict[str, Any] = {}
    for info in structure.modules:
        node: Any
        if info.is_group:
            # a group's behaviour is its structure: a plain Group rebuilds any group class
            node = Group(info.name, doc=info.doc)
        elif live is not None and info.path not in live:
            node = _stand_in(info)
        else:
            node = _construct_leaf(info)
        parent = structure.parent(info.path) if info.path != structure.root else None
        parent_container = parent.container if parent is not None else "main"
        if info.container != parent_container:
            node.container = info.container
        if parent is not None:
            modules[parent.path].add(node)
        modules[info.path] = node
    root = modules[structure.root]
    edges = structure.edges
    # exports create group elements that other edges use: inner groups' exports first
    exports = sorted((e for e in edges if e.export), key=lambda e: -e.owner.count("/"))
    for edge in exports + [e for e in edges if not e.export]:
        owner = modules[edge.owner]
        src, dst = modules[edge.src], modules[edge.dst]
        pairs = edge.pairs
        if edge.export:
            if src is owner:  # input export: group element -> inner element
                owner.export(edge.src_vector, dst, names=[d for _, d in pairs],
                             rename={d: s for s, d in pairs})
            else:
                owner.export(edge.dst_vector, src, names=[s for s, _ in pairs],
                             rename={s: d for s, d in pairs})
            continue
        mapping = dict(pairs)
        if edge.kind == "sensor":
            owner.sensor_edge(src, dst, mapping)
        elif edge.kind == "control":
            owner.control_edge(src, dst, mapping)
        elif edge.kind == "cross":
            owner.cross_edge(src, edge.src_vector, dst, edge.dst_vector, mapping)
        else:  # "delay": a Structure holds no other kind
            owner.delay_edge(src, edge.src_vector, dst, edge.dst_vector, mapping)
    for gate in structure.gates:
        target, source = modules[gate.group], modules[gate.source]
        owner = target.parent
        while owner is not None and not (gate.source + "/").startswith(owner.path + "/"):
            owner = owner.parent
        if owner is None:
            raise ReplayError(f"cannot place the gate of '{gate.group}' (source "
                              f"'{gate.source}' shares no group with it)")
        owner.gate(target, source, gate.element)
    for entry in structure.left_open:  # what the recorded groups left open, and why
        modules[entry.declared_by].leave_open(entry.ref.vector, modules[entry.ref.path],
                                              [entry.ref.element], why=entry.why)
    return root


def build_graph(structure: Structure, target: str | None = None,
                live: set[str] | None = None):
    """The Group to replay into: TARGET if given, else rebuilt from the structure (only the
    `live` leaves from their classes, if given)."""
    if target:
        from mcaframe.targets import resolve_target

        group = resolve_target(target)
        if group.path != structure.root:
            raise ReplayError(f"TARGET '{target}' builds root '{group.path}', the log's root is "
                              f"'{structure.root}'")
        return group
    return rebuild_from_structure(structure, live)
