"""PNML (ISO/IEC 15909-2) import and export of place/transition nets.

Our bindings (C/E mode and rule, a place's group, a transition's event, guard and priority)
travel in ``<toolspecific tool="mcaframe">`` elements, which other tools keep and ignore.
Import also accepts what other tools commonly write: no ``<page>`` (nodes directly in ``<net>``),
nested pages, ``<value>`` instead of ``<text>``, reference places/transitions.

Parsing is safe by construction: the file is read with expat, and any document type
declaration, entity declaration or external entity reference is refused before it can expand
(so "billion laughs" and external-entity files fail with a clear error). Every error names the
file, the line and the element id.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from xml.parsers import expat

from mcaframe.petri.errors import NetStructureError, PetriError, PNMLError
from mcaframe.petri.net import MAX_TOKENS, Net, Place, Transition

PNML_NAMESPACE = "http://www.pnml.org/version-2009/grammar/pnml"
PTNET_TYPE = "http://www.pnml.org/version-2009/grammar/ptnet"
TOOL = "mcaframe"
TOOL_VERSION = "1"
_MAX_DIGITS = 40  # longer numbers are refused before conversion, and not echoed in full


@dataclass
class _Node:
    tag: str
    attrs: dict[str, str]
    line: int
    children: list[_Node] = field(default_factory=list)
    text: str = ""

    def child(self, tag: str) -> _Node | None:
        for c in self.children:
            if c.tag == tag:
                return c
        return None

    def all(self, tag: str) -> list[_Node]:
        return [c for c in self.children if c.tag == tag]


class _Refused(Exception):
    def __init__(self, what: str, line: int):
        self.what, self.line = what, line


class _TooDeep(Exception):
    def __init__(self, node: _Node):
        self.node = node


MAX_DEPTH = 256
"""Deepest element nesting read; real files nest a handful of levels (pages in pages a few more),
and a hostile file of 200,000 nested pages is refused with its line instead of exhausting the
stack."""


def _parse_xml(data: bytes, source: str) -> _Node:
    parser = expat.ParserCreate(namespace_separator=" ")
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    root: list[_Node] = []
    stack: list[_Node] = []

    def refuse(what):
        def handler(*_args):
            raise _Refused(what, parser.CurrentLineNumber)
        return handler

    def start(name, attrs):
        node = _Node(name.rsplit(" ", 1)[-1], {k.rsplit(" ", 1)[-1]: v for k, v in attrs.items()},
                     parser.CurrentLineNumber)
        if len(stack) >= MAX_DEPTH:
            raise _TooDeep(node)
        if stack:
            stack[-1].children.append(node)
        else:
            root.append(node)
        stack.append(node)

    def end(_name):
        stack.pop()

    def chars(text):
        if stack:
            stack[-1].text += text

    parser.StartDoctypeDeclHandler = refuse("a document type declaration (DTD)")
    parser.EntityDeclHandler = refuse("an entity declaration")
    parser.ExternalEntityRefHandler = refuse("an external entity reference")
    parser.SkippedEntityHandler = refuse("an entity reference")
    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = chars
    try:
        parser.Parse(data, True)
    except _TooDeep as deep:
        raise PNMLError(f"<{deep.node.tag}> nested more than {MAX_DEPTH} elements deep; PNML "
                        "needs a handful of levels", source=source,
                        element=deep.node.attrs.get("id"), line=deep.node.line) from None
    except _Refused as refused:
        raise PNMLError(f"refused: the file contains {refused.what}; PNML needs none and "
                        "entities are not expanded for safety", source=source,
                        line=refused.line) from None
    except expat.ExpatError as error:
        raise PNMLError(f"not well-formed XML: {expat.errors.messages[error.code]}",
                        source=source, line=error.lineno) from None
    if not root:
        raise PNMLError("empty document", source=source)
    return root[0]


def _label(node: _Node, tag: str) -> str | None:
    """Text of a PNML label (``<tag><text>..</text></tag>``, or ``<value>`` as some tools write,
    or bare text)."""
    label = node.child(tag)
    if label is None:
        return None
    for inner in ("text", "value"):
        found = label.child(inner)
        if found is not None:
            return found.text.strip()
    return label.text.strip()


def _tool(node: _Node) -> _Node | None:
    for t in node.all("toolspecific"):
        if t.attrs.get("tool") == TOOL:
            return t
    return None


def _tool_value(tool: _Node | None, tag: str) -> str | None:
    if tool is None:
        return None
    found = tool.child(tag)
    return None if found is None else found.text.strip()


def _int(text: str | None, what: str, node: _Node, source: str, default: int) -> int:
    if text is None or text == "":
        return default
    if len(text) > _MAX_DIGITS:
        raise PNMLError(f"{what} has {len(text)} characters, more than any count allows "
                        f"(at most {MAX_TOKENS})", source=source, element=node.attrs.get("id"),
                        line=node.line)
    try:
        return int(text)
    except ValueError:
        raise PNMLError(f"{what} must be an integer, got {text!r}", source=source,
                        element=node.attrs.get("id"), line=node.line) from None


def read_pnml(path_or_text: str | Path | bytes, *, net_id: str | None = None,
              mode: str | None = None, source: str | None = None) -> Net:
    """Read a net from a PNML file path, or from PNML text/bytes.

    ``mode`` overrides the net's mode; otherwise it is the mcaframe toolspecific ``<mode>``,
    or "pt" for files written by other tools."""
    if isinstance(path_or_text, bytes):
        data, source = path_or_text, source or "<pnml>"
    elif isinstance(path_or_text, Path) or not str(path_or_text).lstrip().startswith("<"):
        path = Path(path_or_text)
        try:
            data = path.read_bytes()
        except OSError as error:
            raise PNMLError(f"cannot read file: {error.strerror}", source=str(path)) from None
        source = source or str(path)
    else:
        data, source = str(path_or_text).encode("utf-8"), source or "<pnml>"
    root = _parse_xml(data, source)
    if root.tag != "pnml":
        raise PNMLError(f"root element is <{root.tag}>, expected <pnml>", source=source,
                        line=root.line)
    nets = root.all("net")
    if not nets:
        raise PNMLError("no <net> element", source=source, line=root.line)
    if net_id is not None:
        nets = [n for n in nets if n.attrs.get("id") == net_id]
        if not nets:
            raise PNMLError(f"no net with id '{net_id}'", source=source, line=root.line)
    return _build(nets[0], source, mode)


def _collect(container: _Node, found: dict[str, list[_Node]]) -> None:
    """Nodes of the wanted kinds in document order, through nested pages (no recursion)."""
    pending = [iter(container.children)]
    while pending:
        child = next(pending[-1], None)
        if child is None:
            pending.pop()
        elif child.tag in found:
            found[child.tag].append(child)
        elif child.tag == "page":
            pending.append(iter(child.children))


def _build(net_node: _Node, source: str, mode_override: str | None) -> Net:
    net_tool = _tool(net_node)
    name = _label(net_node, "name") or net_node.attrs.get("id") or Path(source).stem
    mode = mode_override or _tool_value(net_tool, "mode") or "pt"
    rule = _tool_value(net_tool, "rule") or "side-condition"
    doc = _tool_value(net_tool, "doc") or ""
    found: dict[str, list[_Node]] = {k: [] for k in (
        "place", "transition", "arc", "referencePlace", "referenceTransition")}
    _collect(net_node, found)

    seen: dict[str, _Node] = {}

    def identify(node: _Node) -> str:
        node_id = node.attrs.get("id")
        if not node_id:
            raise PNMLError(f"<{node.tag}> without an id", source=source, line=node.line)
        if node_id in seen:
            raise PNMLError(f"id used twice (first at line {seen[node_id].line})",
                            source=source, element=node_id, line=node.line)
        seen[node_id] = node
        return node_id

    places: dict[str, dict] = {}
    for node in found["place"]:
        pid = identify(node)
        tool = _tool(node)
        capacity = _tool_value(tool, "capacity")
        places[pid] = dict(
            id=pid, name=_label(node, "name") or pid,
            initial=_int(_label(node, "initialMarking"), "initialMarking", node, source, 0),
            capacity=None if capacity is None else _int(capacity, "capacity", node, source, 0),
            group=_tool_value(tool, "group") or None, doc=_tool_value(tool, "doc") or "",
            node=node)
    transitions: dict[str, dict] = {}
    for node in found["transition"]:
        tid = identify(node)
        tool = _tool(node)
        transitions[tid] = dict(
            id=tid, name=_label(node, "name") or tid, event=_tool_value(tool, "event") or None,
            guard=_tool_value(tool, "guard") or None,
            priority=_int(_tool_value(tool, "priority"), "priority", node, source, 0),
            doc=_tool_value(tool, "doc") or "", inputs={}, outputs={}, node=node)
    alias: dict[str, str] = {}
    for kind in ("referencePlace", "referenceTransition"):
        for node in found[kind]:
            rid = identify(node)
            ref = node.attrs.get("ref")
            if not ref:
                raise PNMLError(f"<{kind}> without a ref", source=source, element=rid,
                                line=node.line)
            alias[rid] = ref

    def resolve(node_id: str) -> str:
        hops = 0
        while node_id in alias and hops < 100:
            node_id, hops = alias[node_id], hops + 1
        return node_id

    # Disambiguate names other tools may repeat: a repeated name falls back to the id.
    for table in (places, transitions):
        counts: dict[str, int] = {}
        for entry in table.values():
            counts[entry["name"]] = counts.get(entry["name"], 0) + 1
        for entry in table.values():
            if counts[entry["name"]] > 1:
                entry["name"] = entry["id"]

    for node in found["arc"]:
        aid = identify(node)
        src, dst = node.attrs.get("source"), node.attrs.get("target")
        if not src or not dst:
            raise PNMLError("arc needs both source and target", source=source, element=aid,
                            line=node.line)
        src, dst = resolve(src), resolve(dst)
        weight = _int(_label(node, "inscription"), "inscription", node, source, 1)
        if not 1 <= weight <= MAX_TOKENS:
            raise PNMLError(f"inscription must be from 1 to {MAX_TOKENS}, got {weight}",
                            source=source, element=aid, line=node.line)
        if src in places and dst in transitions:
            arcs, place = transitions[dst]["inputs"], src
        elif src in transitions and dst in places:
            arcs, place = transitions[src]["outputs"], dst
        else:
            def what(x):
                return ("place" if x in places else "transition" if x in transitions
                        else "unknown node")
            raise PNMLError(f"arc from {what(src)} '{src}' to {what(dst)} '{dst}' must join a "
                            "place and a transition", source=source, element=aid,
                            line=node.line)
        arcs[place] = arcs.get(place, 0) + weight

    built_places, built_transitions = [], []
    try:
        for entry in places.values():
            node = entry.pop("node")
            try:
                built_places.append(Place(**entry))
            except NetStructureError as error:
                raise PNMLError(str(error), source=source, element=entry["id"],
                                line=node.line) from None
        for entry in transitions.values():
            node = entry.pop("node")
            try:
                built_transitions.append(Transition(**entry))
            except PetriError as error:
                raise PNMLError(str(error), source=source, element=entry["id"],
                                line=node.line) from None
        return Net(name, built_places, built_transitions, mode=mode, rule=rule, doc=doc)
    except NetStructureError as error:
        line, element = net_node.line, net_node.attrs.get("id")
        match = re.search(r"(?:place|transition) '([^']+)'", str(error))
        if match and match.group(1) in seen:
            element, line = match.group(1), seen[match.group(1)].line
        raise PNMLError(str(error), source=source, element=element, line=line) from None


def _xml_id(text: str) -> str:
    cleaned = re.sub(r"[^A-Za-z0-9_.-]", "_", text)
    return cleaned if re.match(r"[A-Za-z_]", cleaned) else f"n_{cleaned}"


def _add_label(parent: ET.Element, tag: str, value: str) -> None:
    ET.SubElement(ET.SubElement(parent, tag), "text").text = value


def _add_tool(parent: ET.Element, values: dict[str, object]) -> None:
    present = {k: v for k, v in values.items() if v not in (None, "")}
    if not present:
        return
    tool = ET.SubElement(parent, "toolspecific", tool=TOOL, version=TOOL_VERSION)
    for key, value in present.items():
        ET.SubElement(tool, key).text = str(value)


def write_pnml(net: Net, path: str | Path | None = None) -> str:
    """The net as PNML text (one page); written to ``path`` too when given."""
    root = ET.Element("pnml", xmlns=PNML_NAMESPACE)
    net_el = ET.SubElement(root, "net", id=_xml_id(net.name), type=PTNET_TYPE)
    _add_label(net_el, "name", net.name)
    _add_tool(net_el, {"mode": net.mode, "rule": net.rule, "doc": net.doc})
    page = ET.SubElement(net_el, "page", id="page0")
    for p in net.places:
        el = ET.SubElement(page, "place", id=p.id)
        _add_label(el, "name", p.name)
        if p.initial:
            _add_label(el, "initialMarking", str(p.initial))
        _add_tool(el, {"group": p.group, "capacity": None if net.mode == "ce" else p.capacity,
                       "doc": p.doc})
    for t in net.transitions:
        el = ET.SubElement(page, "transition", id=t.id)
        _add_label(el, "name", t.name)
        guard = None
        if t.guard is not None:
            if not t.guard.is_expression:
                raise PetriError(f"net '{net.name}': transition '{t.id}' has a Python callable "
                                 "as guard; only expression guards can be written to PNML")
            guard = t.guard.source
        _add_tool(el, {"event": t.event, "guard": guard,
                       "priority": t.priority or None, "doc": t.doc})
    number = 0
    for t in net.transitions:
        for arcs, outgoing in ((t.inputs, False), (t.outputs, True)):
            for place, weight in arcs:
                number += 1
                src, dst = (t.id, place) if outgoing else (place, t.id)
                el = ET.SubElement(page, "arc", id=f"arc{number}", source=src, target=dst)
                if weight != 1:
                    _add_label(el, "inscription", str(weight))
    ET.indent(root)
    text = '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
    if path is not None:
        Path(path).write_text(text, encoding="utf-8")
    return text
