"""Deployments: which subtrees of a group run in which part (process, computer).

A part selects modules by path pattern and by class. A path pattern is matched against the end
of a module's path, segment by segment (`armar/*/driver` matches
`fetch_and_place/armar/right_arm/driver`); `*` matches within one segment, `**` any number of
segments; a pattern naming a group takes every module below it. A class pattern is matched
against the module's class path (`mcaframe.modules.world.*`). One part may be `rest = true`: it
takes every module no other part names. A path pattern that matches nothing is an error (a
typo would otherwise move a module silently), a class pattern that matches nothing is not (a
deployment serves several scenarios of one robot), and a module two parts name is an error
naming both patterns.

In TOML (`load_deployment`):

    [deployment]
    name = "armar"
    target = "armar"     # what `mcaframe part NAME --deployment FILE` builds

    [parts.execution]
    modules = ["armar/*/driver", "armar/*/servo"]
    rate_hz = 1000
    realtime = true

    [parts.coordination]
    rest = true

    [parts.recorder]
    record = true        # a part with no modules that records the whole run
"""

from __future__ import annotations

import difflib
import fnmatch
import re
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mcaframe.group import Group
from mcaframe.parts.errors import DeploymentError

if TYPE_CHECKING:
    from mcaframe.module import Module

DEFAULT_STALE_AFTER_S = 0.1
_NAME_CHARS = set("abcdefghijklmnopqrstuvwxyz0123456789_")
_PART_KEYS = {"modules", "classes", "rest", "rate_hz", "realtime", "record", "stale_after_ms",
              "doc", "cpus"}


@dataclass(frozen=True)
class Part:
    """One part: its modules (path and class patterns), its rate on the real clock, whether it
    asks for real-time scheduling, how old an input from another part may get before it counts
    as stale, and whether it is the part that records the run."""

    name: str
    modules: tuple[str, ...] = ()
    classes: tuple[str, ...] = ()
    rest: bool = False
    rate_hz: float | None = None
    realtime: bool = False
    record: bool = False
    stale_after_s: float = DEFAULT_STALE_AFTER_S
    doc: str = ""
    cpus: tuple[int, ...] | None = None  # the CPUs this part's process may run on (all threads)
    where: Mapping[str, str] = field(default_factory=dict, compare=False, repr=False)
    """Pattern -> "file:line" for patterns read from a file (error messages)."""

    def __post_init__(self) -> None:
        source = self.where.get("[part]", "")
        if not self.name or not set(self.name) <= _NAME_CHARS or self.name[0].isdigit():
            raise DeploymentError(f"part name {self.name!r} must be lowercase letters, digits "
                                  "and underscores, starting with a letter", source=source)
        object.__setattr__(self, "modules", tuple(self.modules))
        object.__setattr__(self, "classes", tuple(self.classes))
        for pattern in (*self.modules, *self.classes):
            if not isinstance(pattern, str) or not pattern.strip("/"):
                raise DeploymentError(f"part '{self.name}': pattern {pattern!r} is not a "
                                      "non-empty string", source=self.where.get(str(pattern),
                                                                                source))
        if self.rate_hz is not None and not self.rate_hz > 0:
            raise DeploymentError(f"part '{self.name}': rate_hz must be > 0 (got "
                                  f"{self.rate_hz!r})", source=source)
        if not self.stale_after_s > 0:
            raise DeploymentError(f"part '{self.name}': stale_after must be > 0 (got "
                                  f"{self.stale_after_s!r} s)", source=source)
        if self.cpus is not None:
            cpus = tuple(sorted(self.cpus)) if isinstance(self.cpus, list | tuple | set |
                                                          frozenset) else ()
            if not cpus or not all(isinstance(c, int) and not isinstance(c, bool) and c >= 0
                                   for c in cpus):
                raise DeploymentError(f"part '{self.name}': cpus must be a non-empty list of "
                                      f"CPU numbers >= 0 (got {self.cpus!r})", source=source)
            object.__setattr__(self, "cpus", cpus)
        if self.record and (self.modules or self.classes or self.rest):
            raise DeploymentError(f"part '{self.name}' records the run: it runs no modules "
                                  "(drop modules/classes/rest)", source=source)

    def source_of(self, pattern: str) -> str:
        return self.where.get(pattern, self.where.get("[part]", ""))


@dataclass(frozen=True)
class Assignment:
    """The part of every node of one group: leaves by the deployment, groups by their leaves
    (a group whose leaves run in several parts is in none: `None`)."""

    deployment: Deployment
    root: str
    part_of_path: Mapping[str, str | None]

    def part(self, path: str) -> str | None:
        try:
            return self.part_of_path[path]
        except KeyError:
            raise DeploymentError(f"'{path}' is not a module of '{self.root}'") from None

    def modules_of(self, part: str) -> list[str]:
        return [p for p, name in self.part_of_path.items() if name == part]

    def log_config(self, leaves: Iterable[str]) -> dict[str, Any]:
        """What a log's config says of the deployment: the part of every module (`parts`, for
        the leaf paths `leaves`) and the parts themselves (`deployment`); `mcaframe graph LOG`
        draws the parts from it."""
        return {"parts": {path: self.part(path) for path in leaves},
                "deployment": self.deployment.describe()}

    @property
    def parts(self) -> list[str]:
        """The deployment's parts that run modules of this group, in deployment order."""
        used = set(self.part_of_path.values())
        return [p.name for p in self.deployment.parts if p.name in used]


@dataclass(frozen=True)
class Deployment:
    """Parts by name; `assign(group)` checks it against a group and says where each module
    runs."""

    name: str
    parts: tuple[Part, ...]
    source: str = ""
    target: str | None = None  # the TARGET it deploys (`mcaframe part` needs no --target)

    def __post_init__(self) -> None:
        object.__setattr__(self, "parts", tuple(self.parts))
        seen: dict[str, Part] = {}
        for part in self.parts:
            if part.name in seen:
                raise DeploymentError(f"deployment '{self.name}': part '{part.name}' is "
                                      "declared twice", source=part.source_of("[part]"))
            seen[part.name] = part
        rests = [p for p in self.parts if p.rest]
        if len(rests) > 1:
            raise DeploymentError(f"deployment '{self.name}': only one part may take the rest "
                                  f"(rest = true: {', '.join(p.name for p in rests)})",
                                  source=rests[1].source_of("[part]"))
        if not any(p.modules or p.classes or p.rest for p in self.parts):
            raise DeploymentError(f"deployment '{self.name}' has no part that runs modules",
                                  source=self.source)

    def part(self, name: str) -> Part:
        for part in self.parts:
            if part.name == name:
                return part
        raise DeploymentError(f"deployment '{self.name}' has no part '{name}' (parts: "
                              f"{', '.join(p.name for p in self.parts)})", source=self.source)

    def describe(self) -> dict[str, Any]:
        """The parts as a log's config keeps them (`deployment`): what `mcaframe graph LOG`
        labels each part's cluster with."""
        return {"name": self.name, "parts": [
            {"name": p.name, "rate_hz": p.rate_hz, "realtime": p.realtime, "record": p.record,
             "stale_after_s": p.stale_after_s, "doc": p.doc} for p in self.parts]}

    @property
    def recorder(self) -> Part | None:
        return next((p for p in self.parts if p.record), None)

    def assign(self, root: Group) -> Assignment:
        """Where each module of `root` runs; DeploymentError for a path pattern matching
        nothing, a module two parts name, or modules no part takes."""
        nodes = list(root.walk())
        leaves = [n for n in nodes if not n.is_group]
        chosen: dict[str, tuple[str, str]] = {}  # leaf path -> (part, pattern)
        for part in self.parts:
            for pattern in part.modules:
                matched = [leaf for leaf in leaves if any(
                    _path_matches(pattern, node.path) for node in _self_and_groups(leaf))]
                if not matched:
                    raise DeploymentError(
                        f"part '{part.name}': path '{pattern}' names no module of "
                        f"'{root.path}'{_suggest(pattern, nodes)}",
                        source=part.source_of(pattern))
                self._take(part, pattern, matched, chosen)
            for pattern in part.classes:
                matched = [leaf for leaf in leaves
                           if fnmatch.fnmatchcase(_class_path(leaf), pattern)]
                self._take(part, pattern, matched, chosen)
        rest = next((p for p in self.parts if p.rest), None)
        missing = [leaf.path for leaf in leaves if leaf.path not in chosen]
        if missing and rest is None:
            shown = ", ".join(missing[:6]) + (f" (+{len(missing) - 6} more)"
                                              if len(missing) > 6 else "")
            raise DeploymentError(f"deployment '{self.name}': no part runs {shown}; name them "
                                  "in a part or give one part rest = true", source=self.source)
        part_of: dict[str, str | None] = {}
        for leaf in leaves:
            part_of[leaf.path] = chosen[leaf.path][0] if leaf.path in chosen \
                else rest.name  # type: ignore[union-attr]  # missing is empty without rest
        for node in reversed(nodes):
            if isinstance(node, Group):
                below = {part_of[n.path] for n in node.walk() if not n.is_group}
                part_of[node.path] = below.pop() if len(below) == 1 else None
        ordered = {n.path: part_of[n.path] for n in nodes}
        return Assignment(self, root.path, ordered)

    def _take(self, part: Part, pattern: str, matched: Iterable[Module],
              chosen: dict[str, tuple[str, str]]) -> None:
        for leaf in matched:
            earlier = chosen.get(leaf.path)
            if earlier is not None and earlier[0] != part.name:
                first = self.part(earlier[0])
                raise DeploymentError(
                    f"module '{leaf.path}' is in two parts: '{earlier[0]}' (pattern "
                    f"'{earlier[1]}'{_at(first.source_of(earlier[1]))}) and '{part.name}' "
                    f"(pattern '{pattern}')", source=part.source_of(pattern))
            chosen[leaf.path] = (part.name, pattern)


def _at(source: str) -> str:
    return f", {source}" if source else ""


def _self_and_groups(module: Module):
    node: Module | None = module
    while node is not None:
        yield node
        node = node.parent


def _class_path(module: Module) -> str:
    cls = type(module)
    return f"{cls.__module__}.{cls.__qualname__}"


def _path_matches(pattern: str, path: str) -> bool:
    """`pattern` matches the end of `path`, segment by segment (`**`: any number)."""
    want = [s for s in pattern.strip("/").split("/") if s]
    have = path.split("/")
    return any(_segments(want, have[start:]) for start in range(len(have)))


def _segments(want: Sequence[str], have: Sequence[str]) -> bool:
    if not want:
        return not have
    if want[0] == "**":
        return any(_segments(want[1:], have[k:]) for k in range(len(have) + 1))
    return bool(have) and fnmatch.fnmatchcase(have[0], want[0]) and _segments(want[1:],
                                                                               have[1:])


def _suggest(pattern: str, nodes: Sequence[Module]) -> str:
    last = pattern.strip("/").split("/")[-1]
    names = difflib.get_close_matches(last, sorted({n.name for n in nodes}), n=3, cutoff=0.6)
    close = [n.path for n in nodes if n.name in names][:3]
    return f" (modules named like it: {', '.join(close)})" if close else ""


# -- TOML --------------------------------------------------------------------------------------
def load_deployment(path: str | Path) -> Deployment:
    """Read a deployment file; every error names the file and line."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise DeploymentError(f"cannot read the deployment: {error.strerror}",
                              source=str(path)) from None
    return parse_deployment(text, str(path))


def parse_deployment(text: str, source: str = "<deployment>") -> Deployment:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        text_of = str(error.args[0] if error.args else error)
        found = re.search(r"\(at line (\d+), column \d+\)", text_of)
        line = getattr(error, "lineno", None) or (int(found.group(1)) if found else None)
        where = f"{source}:{line}" if line else source
        raise DeploymentError(f"not valid TOML: {text_of}", source=where) from None
    lines = text.splitlines()
    top = set(data) - {"deployment", "parts"}
    if top:
        key = sorted(top)[0]
        raise DeploymentError(f"unknown table or key '{key}' (known: deployment, parts)",
                              source=_line_of(lines, source, key))
    header = data.get("deployment", {})
    if not isinstance(header, dict):
        raise DeploymentError("'deployment' must be a table", source=_line_of(lines, source,
                                                                              "deployment"))
    unknown = set(header) - {"name", "doc", "target"}
    if unknown:
        key = sorted(unknown)[0]
        raise DeploymentError(f"[deployment]: unknown key '{key}' (known: name, doc, target)",
                              source=_line_of(lines, source, key))
    name = header.get("name", Path(source).stem)
    target = header.get("target")
    if target is not None and not isinstance(target, str):
        raise DeploymentError("[deployment]: target must be a string",
                              source=_line_of(lines, source, "target"))
    parts_table = data.get("parts")
    if not isinstance(parts_table, dict) or not parts_table:
        raise DeploymentError("no [parts.NAME] tables: a deployment needs at least one part",
                              source=source)
    parts = [_part(part_name, entry, lines, source) for part_name, entry in parts_table.items()]
    return Deployment(str(name), tuple(parts), source=source, target=target)


def _part(name: str, entry: Any, lines: list[str], source: str) -> Part:
    start = _header_line(lines, name)
    here = f"{source}:{start + 1}" if start is not None else source
    if not isinstance(entry, dict):
        raise DeploymentError(f"parts.{name} must be a table", source=here)
    unknown = set(entry) - _PART_KEYS
    if unknown:
        key = sorted(unknown)[0]
        raise DeploymentError(f"part '{name}': unknown key '{key}' (known: "
                              f"{', '.join(sorted(_PART_KEYS))})",
                              source=_line_of(lines, source, key, start))
    where = {"[part]": here}
    for key in ("modules", "classes"):
        value = entry.get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise DeploymentError(f"part '{name}': {key} must be a list of strings",
                                  source=_line_of(lines, source, key, start))
        for pattern in value:
            where[pattern] = _line_of(lines, source, f'"{pattern}"', start)
    for key, kind in (("rest", bool), ("realtime", bool), ("record", bool), ("doc", str)):
        if key in entry and not isinstance(entry[key], kind):
            raise DeploymentError(f"part '{name}': {key} must be a {kind.__name__}",
                                  source=_line_of(lines, source, key, start))
    for key in ("rate_hz", "stale_after_ms"):
        if key in entry and (isinstance(entry[key], bool)
                             or not isinstance(entry[key], int | float)):
            raise DeploymentError(f"part '{name}': {key} must be a number",
                                  source=_line_of(lines, source, key, start))
    if "cpus" in entry and not (isinstance(entry["cpus"], list) and entry["cpus"] and all(
            isinstance(c, int) and not isinstance(c, bool) and c >= 0 for c in entry["cpus"])):
        raise DeploymentError(f"part '{name}': cpus must be a non-empty list of CPU numbers "
                              f">= 0 (got {entry['cpus']!r})",
                              source=_line_of(lines, source, "cpus", start))
    stale_ms = entry.get("stale_after_ms", DEFAULT_STALE_AFTER_S * 1e3)
    try:
        return Part(name, modules=tuple(entry.get("modules", ())),
                    classes=tuple(entry.get("classes", ())), rest=entry.get("rest", False),
                    rate_hz=float(entry["rate_hz"]) if "rate_hz" in entry else None,
                    realtime=entry.get("realtime", False), record=entry.get("record", False),
                    stale_after_s=float(stale_ms) / 1e3, doc=entry.get("doc", ""),
                    cpus=entry.get("cpus"), where=where)
    except DeploymentError as error:
        if error.source:
            raise
        raise DeploymentError(error.problem, source=here) from None


def _header_line(lines: list[str], name: str) -> int | None:
    for number, line in enumerate(lines):
        if line.strip().replace(" ", "") in (f"[parts.{name}]", f'[parts."{name}"]'):
            return number
    return None


def _line_of(lines: list[str], source: str, needle: str, start: int | None = None) -> str:
    """`source:line` of the first line at or after `start` that holds `needle`."""
    for number in range(start or 0, len(lines)):
        if needle in lines[number]:
            return f"{source}:{number + 1}"
    return source
