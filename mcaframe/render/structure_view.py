"""Read-only index over a structure dict (`plan.structure()` or the copy stored in a log).

The renderer never touches live modules: it draws the JSON-able description only, which is why a
log alone can be drawn exactly like the code that produced it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from mcaframe.render.errors import RenderError

STRUCTURE_FORMAT = "mcaframe.structure/1"
VECTORS = ("si", "so", "ci", "co")


@dataclass(frozen=True)
class ModuleInfo:
    """One node of the structure tree (a group or a leaf module)."""

    path: str
    name: str
    class_name: str
    is_group: bool
    parent: str | None
    container: str
    doc: str
    vectors: dict[str, tuple[str, ...]]
    children: list[str] = field(default_factory=list, compare=False)

    @property
    def short_class(self) -> str:
        return self.class_name.rsplit(".", 1)[-1]


class StructureView:
    """Modules by path, the group tree, and helpers to walk subtrees."""

    def __init__(self, structure: Mapping[str, Any]):
        if not isinstance(structure, Mapping):
            raise RenderError(f"structure must be a dict, got {type(structure).__name__}")
        fmt = structure.get("format")
        if fmt != STRUCTURE_FORMAT:
            raise RenderError(
                f"structure format is {fmt!r}; this renderer reads {STRUCTURE_FORMAT!r}"
            )
        self.raw = structure
        self.root: str = structure["root"]
        self.modules: dict[str, ModuleInfo] = {}
        for number, entry in enumerate(structure.get("modules", [])):
            info = _module_info(entry, number)
            self.modules[info.path] = info
        if self.root not in self.modules:
            raise RenderError(f"structure root {self.root!r} is not among its modules")
        for info in self.modules.values():
            if info.parent is None:
                continue
            parent = self.modules.get(info.parent)
            if parent is None:
                raise RenderError(f"module {info.path!r} names unknown parent {info.parent!r}")
            parent.children.append(info.path)
        # inputs no edge drives (they read 0): path -> vector -> element names
        self.unconnected: dict[str, dict[str, set[str]]] = {}
        for entry in structure.get("unconnected") or ():
            path, vector, element = entry.rsplit(".", 2)
            self.unconnected.setdefault(path, {}).setdefault(vector, set()).add(element)
        self.edges: list[Mapping[str, Any]] = list(structure.get("edges", []))
        self.gates: list[Mapping[str, Any]] = list(structure.get("gates", []))
        for number, edge in enumerate(self.edges):
            for end in ("src", "dst"):
                if edge.get(end) not in self.modules:
                    raise RenderError(
                        f"edge #{number} ({edge.get('src')} -> {edge.get('dst')}): "
                        f"{end} {edge.get(end)!r} is not a module of {self.root!r}"
                    )

    def resolve_group(self, path: str) -> str:
        """Accept a full path ('robot/arm') or one relative to the root ('arm')."""
        candidates = [path, f"{self.root}/{path.strip('/')}"]
        for candidate in candidates:
            if candidate in self.modules:
                return candidate
        groups = sorted(p for p, m in self.modules.items() if m.is_group)
        raise RenderError(
            f"no module {path!r} in structure {self.root!r}; groups are: {', '.join(groups)}"
        )

    def subtree(self, path: str) -> list[str]:
        """Every path at or below `path`, depth first (the order modules were added)."""
        out: list[str] = []
        stack = [path]
        while stack:
            current = stack.pop()
            out.append(current)
            stack.extend(reversed(self.modules[current].children))
        return out

    def leaf_count(self, path: str) -> int:
        return sum(1 for p in self.subtree(path) if not self.modules[p].is_group)

    def ancestors(self, path: str) -> Iterable[str]:
        """`path` itself, then its parent, up to the root."""
        current: str | None = path
        while current is not None:
            yield current
            current = self.modules[current].parent


def _module_info(entry: Mapping[str, Any], number: int) -> ModuleInfo:
    try:
        path = entry["path"]
        vectors = {v: tuple(entry.get("vectors", {}).get(v, ())) for v in VECTORS}
        return ModuleInfo(
            path=path,
            name=entry.get("name", path.rsplit("/", 1)[-1]),
            class_name=entry.get("class", ""),
            is_group=entry.get("kind") == "group",
            parent=entry.get("parent"),
            container=entry.get("container") or "main",
            doc=entry.get("doc") or "",
            vectors=vectors,
        )
    except (KeyError, TypeError, AttributeError) as error:
        raise RenderError(f"structure module #{number} is malformed: {error!r}") from error
