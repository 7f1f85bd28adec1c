"""Structure + parts -> `graphviz.Digraph`: each part the outermost cluster, groups inside.

A deployed group runs as processes (`mcaframe.parts`), so the drawing puts every part around
what it runs: the cluster `part_<name>` is labelled with the part's name, rate and whether it
runs real time, and holds the groups of its modules, nested as in the structure. A group whose
modules run in several parts appears in each of them with the modules it has there.

Edges join the modules that exchange data: a group's exports are views into its modules'
vectors, so an edge through a group's interface is drawn from the module that writes the
elements to the modules that read them (element names kept in the label). An edge between two
parts is what travels over Zenoh: drawn dashed, thick and in the boundary colour, classed
`cross-part`, labelled with the parts, the one-cycle delay the boundary adds (in ms when the
consumer's rate is known) and the key the producer publishes on (`<prefix>/data/<module>`).
The same conventions as `structure_graph` otherwise: `rankdir=BT`, sensor edges laid out as
they flow, control edges reversed with `dir=back`, delay and cross edges without constraint.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import graphviz

from mcaframe.errors import StructureError
from mcaframe.render import labels, style
from mcaframe.render.errors import RenderError
from mcaframe.render.parts_layout import PartInfo, PartsLayout
from mcaframe.structure import EdgeInfo, ModuleInfo, Structure, as_structure

PART_COLOR = "#d9730d"  # orange: what crosses between processes
PART_FILL = "#fffaf2"
PART_EDGE_STYLE = {"color": PART_COLOR, "style": "dashed", "penwidth": "2.4"}
PART_LEGEND = ("cross-part", PART_COLOR, "╍╍▶", "crosses parts (Zenoh): one-cycle delay")
KEY_PREFIX = "…/data/"  # the run's key prefix is chosen at launch


@dataclass
class _Link:
    """Elements one leaf's output vector gives one leaf's input vector (through any groups)."""

    src: str
    src_vector: str
    dst: str
    dst_vector: str
    pairs: list[tuple[int, int]] = field(default_factory=list)
    delay: bool = False


def leaf_links(view: Structure) -> list[_Link]:
    """Every leaf -> leaf connection, followed through the groups' interfaces element by
    element, in the order of the structure's edges."""
    forward: dict[tuple[str, str, int], list[tuple[str, str, int, bool]]] = {}
    for edge in view.edges:
        for i, j in _index_pairs(view, edge):
            forward.setdefault((edge.src, edge.src_vector, i), []).append(
                (edge.dst, edge.dst_vector, j, edge.kind == "delay"))
    groups = {info.path for info in view.modules if info.is_group}
    found: dict[tuple[str, str, str, str], _Link] = {}
    for start in list(forward):
        src, vector, index = start
        if src in groups:
            continue
        todo = [((d, dv, j), dl) for d, dv, j, dl in forward[start]]
        seen: set[tuple[str, str, int]] = set()
        while todo:
            (node, dvector, j), delay = todo.pop(0)
            if (node, dvector, j) in seen:
                continue
            seen.add((node, dvector, j))
            if node in groups:
                todo.extend(((d, dv, k), delay or dl)
                            for d, dv, k, dl in forward.get((node, dvector, j), ()))
                continue
            key = (src, vector, node, dvector)
            link = found.setdefault(key, _Link(src, vector, node, dvector))
            link.pairs.append((index, j))
            link.delay = link.delay or delay
    return list(found.values())


def parts_graph(
    structure: Structure,
    parts: PartsLayout,
    *,
    depth: int | None = None,
    group: str | None = None,
    ports: bool = False,
    inactive: Iterable[str] = (),
    edge_labels: bool | None = None,
) -> graphviz.Digraph:
    """Draw `structure` with every part of `parts` as an outermost cluster.

    depth: levels of groups opened inside each part (None: all); deeper groups become one node
        per part. group: draw only this subtree. ports, inactive, edge_labels: as in
        `structure_graph`.
    """
    if depth is not None and depth < 0:
        raise RenderError(f"depth must be >= 0, got {depth}")
    view = as_structure(structure)
    return _PartsBuilder(view, parts, depth, group, ports, inactive, edge_labels).build()


class _PartsBuilder:
    def __init__(self, view: Structure, parts: PartsLayout, depth: int | None,
                 group: str | None, ports: bool, inactive: Iterable[str],
                 edge_labels: bool | None):
        self.view = view
        self.layout = parts
        self.depth = depth
        self.ports = ports
        try:
            self.top = view.resolve(group) if group else view.root
            self.inactive = {view.resolve(p) for p in inactive}
        except StructureError as error:
            raise RenderError(str(error)) from None
        self.leaves = [info.path for info in view.leaves_under(self.top)]
        missing = [p for p in self.leaves if p not in parts.part_of]
        if missing:
            raise RenderError(f"deployment '{parts.name}' names no part for "
                              f"{', '.join(missing[:4])}" + (" ..." if len(missing) > 4 else ""))
        self.level = {self.top: 0}
        for info in view.subtree(self.top):
            if info.path != self.top and info.parent is not None:
                self.level[info.path] = self.level[info.parent] + 1
        # per part: the drawn node of each of its leaves (itself, or a collapsed group)
        self.node_of: dict[str, str] = {leaf: self._node_id(leaf) for leaf in self.leaves}
        nodes = set(self.node_of.values())
        self.edge_labels = (len(nodes) <= style.AUTO_LABEL_NODE_LIMIT
                            if edge_labels is None else edge_labels)

    # --- where each leaf is drawn ---------------------------------------------------------
    def _chain(self, path: str) -> list[str]:
        """`path`'s ancestors from the drawn top down to `path` itself."""
        chain = []
        for info in self.view.ancestors(path):
            chain.append(info.path)
            if info.path == self.top:
                break
        return list(reversed(chain))

    def _collapsed_at(self, leaf: str) -> str | None:
        """The group drawn as one node in place of `leaf` (None: the leaf is drawn itself)."""
        if self.depth is None:
            return None
        for path in self._chain(leaf)[:-1]:
            if self.level[path] >= self.depth:
                return path
        return None

    def _node_id(self, leaf: str) -> str:
        collapsed = self._collapsed_at(leaf)
        return leaf if collapsed is None else f"{collapsed}@{self.layout.part_of[leaf]}"

    def _greyed(self, path: str) -> bool:
        return any(info.path in self.inactive for info in self.view.ancestors(path))

    # --- build ----------------------------------------------------------------------------
    def build(self) -> graphviz.Digraph:
        graph_attr = dict(style.GRAPH_ATTR)
        if len(set(self.node_of.values())) > style.AUTO_LABEL_NODE_LIMIT:
            graph_attr.update(style.LARGE_GRAPH_ATTR)
        graph = graphviz.Digraph(name=self.view.module(self.top).name, graph_attr=graph_attr,
                                 node_attr=dict(style.NODE_ATTR),
                                 edge_attr=dict(style.EDGE_ATTR))
        by_part: dict[str, list[str]] = {}
        for leaf in self.leaves:
            by_part.setdefault(self.layout.part_of[leaf], []).append(leaf)
        for part in self.layout.parts:
            if part.name in by_part:
                self._emit_part(graph, part, by_part.pop(part.name))
            elif part.record:
                self._emit_recorder(graph, part)
        for name, leaves in by_part.items():  # a part the layout does not describe
            self._emit_part(graph, PartInfo(name), leaves)
        present: set[str] = set()
        for link in leaf_links(self.view):
            for tail, head, attrs in self._edges(link):
                graph.edge(tail, head, **attrs)
                present.update(attrs["class"].split())
        present.update(self._gates(graph))
        if present:
            graph.attr(label=_legend(present), labelloc="b", labeljust="l")
        return graph

    def _emit_part(self, graph: graphviz.Digraph, part: PartInfo, leaves: list[str]) -> None:
        tree: dict[str, list[str]] = {}  # path -> children drawn in this part, in order
        for leaf in leaves:
            chain = self._chain(leaf)
            collapsed = self._collapsed_at(leaf)
            if collapsed is not None:
                chain = chain[:chain.index(collapsed) + 1]
            for parent, child in zip(chain, chain[1:], strict=False):
                kids = tree.setdefault(parent, [])
                if child not in kids:
                    kids.append(child)
        with graph.subgraph(name=f"cluster_part_{part.name}") as cluster:
            cluster.attr(label=_dot_escape(part_label(part)) + "\\l", labelloc="b",
                         style="rounded,filled,bold", fillcolor=PART_FILL, color=PART_COLOR,
                         penwidth="2", fontsize="13", tooltip=part.doc or f"part {part.name}",
                         **{"class": "part"})
            self._emit(cluster, part.name, self.top, tree, leaves)

    def _emit(self, graph: graphviz.Digraph, part: str, path: str,
              tree: dict[str, list[str]], leaves: list[str]) -> None:
        info = self.view.module(path)
        if not info.is_group or path not in tree:
            self._emit_node(graph, part, info, leaves)
            return
        greyed = self._greyed(path)
        with graph.subgraph(name=f"cluster_{part}:{path}") as cluster:
            fill = style.CLUSTER_FILLS[self.level[path] % len(style.CLUSTER_FILLS)]
            text = info.name + (f" · {info.short_class}" if info.short_class
                                and info.short_class != "Group" else "")
            share = len([leaf for leaf in leaves if self.view.is_within(leaf, path)])
            whole = len(self.view.leaves_under(path))
            if share != whole:
                text += f" ({share} of {whole} modules)"
            if path in self.inactive:
                text += " (inactive)"
            gated = [f"gated by {g.source}.co[{g.element}]" for g in self.view.gates
                     if g.group == path]
            cluster.attr(label="".join(_dot_escape(t) + "\\l" for t in [text, *gated]),
                         labelloc="b", tooltip=f"{path} ({info.class_path}) in part {part}",
                         style="rounded,filled" + (",dashed" if greyed else ""),
                         fillcolor=style.INACTIVE_FILL if greyed else fill,
                         color=style.INACTIVE_COLOR if greyed else "#7a7a7a",
                         fontcolor=style.INACTIVE_COLOR if greyed else "#000000")
            for child in reversed(tree[path]):  # BT: dot lays the statements out reversed
                self._emit(cluster, part, child, tree, leaves)

    def _emit_node(self, graph: graphviz.Digraph, part: str, info: ModuleInfo,
                   leaves: list[str]) -> None:
        subtitle = info.short_class or ("group" if info.is_group else "module")
        node = info.path
        if info.is_group:
            share = len([leaf for leaf in leaves if self.view.is_within(leaf, info.path)])
            whole = len(self.view.leaves_under(info.path))
            subtitle += f" · {share} module{'s' if share != 1 else ''}" + (
                f" of {whole}" if share != whole else "")
            node = f"{info.path}@{part}"  # ":" would be a port in an edge
        graph.node(node, label=labels.module_label(
            info, ports=self.ports and not info.is_group, inactive=self._greyed(info.path),
            subtitle=subtitle, collapsed=info.is_group,
            unconnected=self.view.unconnected_in(info.path),
            left_open={v: frozenset(e) for v, e in self.view.left_open_in(info.path).items()}),
            tooltip=f"{info.path} ({info.class_path}) in part {part}",
            **{"class": f"module part-{part}"})

    def _emit_recorder(self, graph: graphviz.Digraph, part: PartInfo) -> None:
        with graph.subgraph(name=f"cluster_part_{part.name}") as cluster:
            cluster.attr(label=_dot_escape(part_label(part)) + "\\l", labelloc="b",
                         style="rounded,filled,bold", fillcolor=PART_FILL, color=PART_COLOR,
                         penwidth="2", fontsize="13", **{"class": "part"})
            cluster.node(f"part_{part.name}#log", label="every module's messages → one MCAP",
                         shape="note", style="filled", fillcolor="#ffffff",
                         **{"class": "recorder"})

    # --- edges ----------------------------------------------------------------------------
    def _edges(self, link: _Link) -> list[tuple[str, str, dict[str, str]]]:
        if link.src not in self.node_of or link.dst not in self.node_of:
            return []
        tail, head = self.node_of[link.src], self.node_of[link.dst]
        if tail == head:
            return []
        src_part, dst_part = self.layout.part_of[link.src], self.layout.part_of[link.dst]
        crosses = src_part != dst_part
        sensor = link.src_vector == "so" and link.dst_vector == "si"
        control = link.src_vector == "co" and link.dst_vector == "ci"
        kind = "delay" if link.delay else "sensor" if sensor else "control" if control \
            else "cross"
        attrs = dict(style.EDGE_STYLE[kind])
        if kind == "delay":
            attrs["color"] = style.vector_color(link.dst_vector)
        classes = [kind]
        text = []
        if self.edge_labels:
            text.append(self._element_text(link))
        if kind == "delay":
            text.append(style.DELAY_MARK)
        if crosses:
            classes.append("cross-part")
            attrs.update(PART_EDGE_STYLE)
            text.append(self._boundary_text(link, src_part, dst_part))
        attrs["class"] = " ".join(classes)
        attrs["tooltip"] = (f"{kind}: {link.src}.{link.src_vector} -> {link.dst}."
                            f"{link.dst_vector}" + (f" (part {src_part} -> {dst_part})"
                                                    if crosses else ""))
        if any(text):
            attrs["label"] = "\n".join(t for t in text if t)
        reverse = control and not link.delay
        if kind in ("delay", "cross"):
            attrs["constraint"] = "false"
        exact = tail == link.src and head == link.dst
        if self.ports and exact:
            out = []
            for number, (i, j) in enumerate(link.pairs):
                element = dict(attrs)
                if number:
                    element.pop("label", None)
                out.append(self._oriented(tail, head, element, reverse,
                                          _element_port(link.src_vector, i),
                                          _element_port(link.dst_vector, j)))
            return out
        tail_port = f"{link.src_vector}:{'n' if link.src_vector in labels.TOP else 's'}" \
            if tail == link.src else None
        head_port = f"{link.dst_vector}:{'n' if link.dst_vector in labels.TOP else 's'}" \
            if head == link.dst else None
        return [self._oriented(tail, head, attrs, reverse, tail_port, head_port)]

    @staticmethod
    def _oriented(tail: str, head: str, attrs: dict[str, str], reverse: bool,
                  tail_port: str | None, head_port: str | None
                  ) -> tuple[str, str, dict[str, str]]:
        """Control flows down: written head -> tail with dir=back (see structure_graph)."""
        if reverse:
            attrs["dir"] = "back"
            if "arrowhead" in attrs:
                attrs["arrowtail"] = attrs.pop("arrowhead")
            tail, head, tail_port, head_port = head, tail, head_port, tail_port
        if tail_port:
            attrs["tailport"] = tail_port
        if head_port:
            attrs["headport"] = head_port
        return tail, head, attrs

    def _element_text(self, link: _Link) -> str:
        src = self.view.module(link.src).vectors[link.src_vector]
        dst = self.view.module(link.dst).vectors[link.dst_vector]
        names = [(src[i], dst[j]) for i, j in link.pairs]
        if len(names) <= 2:
            return ", ".join(s if s == d else f"{s}→{d}" for s, d in names)
        return f"{len(names)} elements"

    def _boundary_text(self, link: _Link, src_part: str, dst_part: str) -> str:
        consumer = self._part_info(dst_part)
        delay = f"1 cycle = {1e3 / consumer.rate_hz:g} ms" if consumer.rate_hz else "1 cycle"
        relative = link.src[len(self.view.root) + 1:] if link.src.startswith(
            self.view.root + "/") else link.src
        return f"{src_part}→{dst_part} · {delay}\n{KEY_PREFIX}{relative}"

    def _part_info(self, name: str) -> PartInfo:
        return next((p for p in self.layout.parts if p.name == name), PartInfo(name))

    def _gates(self, graph: graphviz.Digraph) -> set[str]:
        """A gate to the gated group's share in each part (to its cluster's border)."""
        present: set[str] = set()
        for gate in self.view.gates:
            if gate.source not in self.node_of or gate.group not in self.level:
                continue
            source_part = self.layout.part_of[gate.source]
            for part in self.layout.parts:
                inside = [leaf for leaf in self.leaves if self.layout.part_of[leaf] == part.name
                          and self.view.is_within(leaf, gate.group)]
                if not inside:
                    continue
                anchor = self.node_of[inside[0]]
                if anchor == self.node_of[gate.source]:
                    continue
                attrs = dict(style.EDGE_STYLE["gate"])
                attrs.update({"class": "gate", "label": f"gate {gate.element}",
                              "tooltip": f"{gate.source}.co[{gate.element}] gates {gate.group}"
                                         f" in part {part.name}", "dir": "back"})
                attrs["arrowtail"] = attrs.pop("arrowhead")
                collapsed = self._collapsed_at(inside[0])
                if collapsed is None or self.level[collapsed] > self.level[gate.group]:
                    attrs["ltail"] = f"cluster_{part.name}:{gate.group}"  # the group is open
                if part.name != source_part:
                    attrs["class"] += " cross-part"
                    attrs.update({"color": PART_COLOR, "style": "dashed,bold"})
                    attrs["label"] += f"\n{source_part}→{part.name} · 1 cycle"
                graph.edge(anchor, self.node_of[gate.source], **attrs)
                present.update(attrs["class"].split())
        return present


def part_label(part: PartInfo) -> str:
    """`part execution · 1000 Hz · real time` (what the part's cluster says first)."""
    bits = [f"part {part.name}"]
    if part.rate_hz:
        bits.append(f"{part.rate_hz:g} Hz")
    bits.append("records the run" if part.record else
                "real time" if part.realtime else "not real time")
    return " · ".join(bits)


def _index_pairs(view: Structure, edge: EdgeInfo) -> list[tuple[int, int]]:
    src = view.module(edge.src).vectors[edge.src_vector]
    dst = view.module(edge.dst).vectors[edge.dst_vector]
    if edge.pairs:
        return [(src.index(s), dst.index(d)) for s, d in edge.pairs]
    span = edge.index_range
    if span is not None:
        return [(span.src_start + k, span.dst_start + k) for k in range(span.count)]
    return []


def _element_port(vector: str, index: int) -> str:
    return f"{labels.element_port(vector, index)}:{'w' if vector in ('ci', 'co') else 'e'}"


def _legend(present: set[str]) -> str:
    from html import escape

    entries = [entry for entry in (*style.LEGEND, PART_LEGEND) if entry[0] in present]
    cells = [f'<TD ALIGN="LEFT"><FONT POINT-SIZE="9"><FONT COLOR="{color}">{escape(sample)}'
             f"</FONT> {escape(text)}</FONT></TD>" for _, color, sample, text in entries]
    rows = "".join(f"<TR>{''.join(cells[i:i + 3])}</TR>" for i in range(0, len(cells), 3))
    return f'<<TABLE BORDER="0" CELLSPACING="2">{rows}</TABLE>>'


def _dot_escape(text: str) -> str:
    return text.replace("\\", "\\\\")
