"""Which part ran each module, as a drawing needs it: from a deployment or from a log's config.

A deployed group (`mcaframe.parts`) runs as several processes; the drawing of it shows each part
as the outermost cluster. This is the part of the story the renderer needs, independent of
`mcaframe.parts` (which needs a live group): the parts in deployment order with what their
cluster label says (rate, real time), and the part of every module.

In a log, the recorder's config holds `parts` (module path -> part) and, since the parts view
exists, `deployment` (`PartsLayout.to_config()`: the parts' names, rates and flags).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from mcaframe.render.errors import RenderError


@dataclass(frozen=True)
class PartInfo:
    """One part as its cluster label shows it."""

    name: str
    rate_hz: float | None = None
    realtime: bool = False
    record: bool = False
    stale_after_s: float | None = None
    doc: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "rate_hz": self.rate_hz, "realtime": self.realtime,
                "record": self.record, "stale_after_s": self.stale_after_s, "doc": self.doc}


@dataclass(frozen=True)
class PartsLayout:
    """The parts of a deployment (in its order) and the part that runs each leaf module."""

    name: str
    parts: tuple[PartInfo, ...]
    part_of: Mapping[str, str] = field(default_factory=dict)

    def part(self, name: str) -> PartInfo:
        for part in self.parts:
            if part.name == name:
                return part
        raise RenderError(f"deployment '{self.name}' has no part '{name}'")

    def to_config(self) -> dict[str, Any]:
        """What a recorder's config keeps under `deployment` (JSON)."""
        return {"name": self.name, "parts": [p.to_dict() for p in self.parts]}

    @classmethod
    def from_deployment(cls, deployment: Any, root: Any) -> PartsLayout:
        """From a `mcaframe.parts.Deployment` and the group it deploys (DeploymentError if it
        does not fit the group)."""
        assignment = deployment.assign(root)
        leaves = {leaf.path for leaf in root.walk() if not leaf.is_group}
        part_of = {path: str(part) for path, part in assignment.part_of_path.items()
                   if path in leaves}
        return cls(deployment.name, tuple(part_info(p) for p in deployment.parts), part_of)

    @classmethod
    def from_config(cls, config: Mapping[str, Any], *, source: str = "log") -> PartsLayout | None:
        """From a log's config; None when the run was not deployed (no `parts`)."""
        part_of = config.get("parts")
        if not part_of:
            return None
        if not isinstance(part_of, Mapping) or not all(
                isinstance(k, str) and isinstance(v, str) for k, v in part_of.items()):
            raise RenderError(f"{source}: config 'parts' is not a map of module path to part")
        described = config.get("deployment") or {}
        parts: list[PartInfo] = []
        if isinstance(described, Mapping):
            for entry in described.get("parts") or ():
                if not isinstance(entry, Mapping) or not isinstance(entry.get("name"), str):
                    raise RenderError(f"{source}: config 'deployment' has a part without a name")
                parts.append(PartInfo(
                    entry["name"], _number(entry.get("rate_hz")), bool(entry.get("realtime")),
                    bool(entry.get("record")), _number(entry.get("stale_after_s")),
                    str(entry.get("doc") or "")))
        known = {p.name for p in parts}
        for name in part_of.values():  # an older log names its parts only through the modules
            if name not in known:
                known.add(name)
                parts.append(PartInfo(name))
        name = described.get("name", "") if isinstance(described, Mapping) else ""
        return cls(str(name or "deployment"), tuple(parts), dict(part_of))


def part_info(part: Any) -> PartInfo:
    """A `mcaframe.parts.Part` as the drawing sees it."""
    return PartInfo(part.name, part.rate_hz, bool(part.realtime), bool(part.record),
                    part.stale_after_s, part.doc)


def _number(value: Any) -> float | None:
    return float(value) if isinstance(value, int | float) and not isinstance(value, bool) \
        else None
