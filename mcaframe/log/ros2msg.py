"""ros2msg schema text -> dotted float64 field names (how a foreign port topic is decoded)."""

from __future__ import annotations

import re

_PRIMITIVE_FLOAT = "float64"


def flatten_ros2msg(schema_name: str, text: str) -> list[str] | None:
    """Dotted field names if the schema is float64 fields only (nested allowed), else None."""
    sections = re.split(r"^={3,}\s*$", text, flags=re.MULTILINE)
    types: dict[str, list[tuple[str, str]]] = {}
    top = None
    for index, section in enumerate(sections):
        lines = [ln.split("#")[0].strip() for ln in section.strip().splitlines()]
        name = schema_name if index == 0 else None
        fields = []
        for line in lines:
            if not line:
                continue
            if line.startswith("MSG:"):
                name = line.split()[1]
                continue
            parts = line.split()
            if len(parts) < 2 or "=" in line:
                continue  # constants carry no data
            fields.append((parts[0], parts[1]))
        if name is not None:
            types[name] = fields
            short = name.split("/")[0] + "/" + name.split("/")[-1]
            types[short] = fields
            if index == 0:
                top = name

    def flat(type_name: str, depth: int) -> list[str] | None:
        if depth > 32 or type_name not in types:
            return None
        out = []
        for ftype, fname in types[type_name]:
            if ftype == _PRIMITIVE_FLOAT:
                out.append(fname)
                continue
            inner = flat(ftype if "/" in ftype else _resolve(ftype, type_name), depth + 1)
            if inner is None:
                return None
            out += [f"{fname}.{n}" for n in inner]
        return out

    def _resolve(ftype: str, parent: str) -> str:
        return parent.split("/")[0] + "/" + ftype

    return flat(top, 0) if top else None
