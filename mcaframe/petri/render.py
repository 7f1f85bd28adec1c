"""Draw a net with graphviz: places as circles holding their tokens, transitions as bars.

Used by Jupyter (`Net._repr_svg_`, `Marking._repr_svg_`), by `mcaframe net show` and by the
structure renderer. Transitions enabled in the drawn marking are filled green so a reader sees
at once what can happen next; event names and guards are written under the bar.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import graphviz

from mcaframe.petri.tokens import OMEGA

if TYPE_CHECKING:  # drawing needs no engine module at run time: they import this one
    from mcaframe.petri.marking import Marking
    from mcaframe.petri.net import Net

_DOT = "\u25cf"


def _tokens_label(count: int) -> str:
    if count == OMEGA:
        return "\u03c9"
    if count == 0:
        return ""
    if count <= 3:
        return _DOT * count
    return str(count)


def draw_net(net: Net, marking: Marking | None = None, *, rankdir: str = "LR",
             name: str | None = None) -> graphviz.Digraph:
    """A graphviz Digraph of ``net`` in ``marking`` (default: its initial marking)."""
    if marking is None:
        marking = net.initial_marking
    graph = graphviz.Digraph(name or f"net_{net.name}", graph_attr={
        "rankdir": rankdir, "label": f"{net.name} ({net.mode.upper()})", "labelloc": "t",
        "fontname": "Helvetica", "nodesep": "0.3"})
    graph.attr("node", fontname="Helvetica", fontsize="11")
    graph.attr("edge", arrowsize="0.7")
    for i, p in enumerate(net.places):
        count = marking.tokens[i]
        label = p.name + (f"\n[{p.group}]" if p.group else "")
        graph.node(f"p_{i}", _tokens_label(count), shape="circle", width="0.45",
                   fixedsize="true", xlabel=label, tooltip=p.doc or p.name, fontsize="14")
    enabled = _enabled_in(net, marking)
    for j, t in enumerate(net.transitions):
        lines = [t.name]
        if t.event:
            lines.append(f"on {t.event}")
        if t.guard is not None:
            lines.append(f"[{t.guard.source}]")
        graph.node(f"t_{j}", "", shape="box", style="filled", width="0.12", height="0.5",
                   fillcolor="forestgreen" if j in enabled else "black", xlabel="\n".join(lines),
                   tooltip=t.doc or t.name)
        outputs = dict(t.outputs)
        for place, weight in t.inputs:
            label = str(weight) if weight != 1 else ""
            if outputs.get(place) == weight:  # read arc: one double-headed edge, less clutter
                del outputs[place]
                graph.edge(f"p_{net.place_index(place)}", f"t_{j}", label=label, dir="both")
            else:
                graph.edge(f"p_{net.place_index(place)}", f"t_{j}", label=label)
        for place, weight in outputs.items():
            graph.edge(f"t_{j}", f"p_{net.place_index(place)}",
                       label=str(weight) if weight != 1 else "")
    return graph


def svg_or_none(net: Net, marking: Marking | None = None) -> str | None:
    """SVG for Jupyter's ``_repr_svg_``; None (so Jupyter shows the text repr) without dot."""
    try:
        return draw_net(net, marking)._repr_image_svg_xml()
    except graphviz.ExecutableNotFound:
        return None


def _enabled_in(net: Net, marking: Marking) -> set[int]:
    if any(n == OMEGA for n in marking.tokens):
        return set()
    try:
        state = net.new_state(marking=marking)
    except Exception:  # a marking the engine refuses is still drawable
        return set()
    return {j for j in range(len(net.transitions)) if state.is_enabled(j, check_guard=False)}
