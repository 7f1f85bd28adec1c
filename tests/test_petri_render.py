"""Drawing nets: circles with tokens, bars for transitions, enabled ones highlighted."""

from __future__ import annotations

import shutil

import graphviz
import pytest

from mcaframe.nets.table2 import table2_net
from mcaframe.petri.render import draw_net


def test_places_are_circles_with_tokens_and_transitions_bars():
    net = table2_net()
    graph = draw_net(net)
    assert isinstance(graph, graphviz.Digraph)
    source = graph.source
    assert source.count("shape=circle") == 6
    assert source.count("\u25cf") == 3  # m0: the three ready places hold a token
    assert source.count("shape=box") == 10
    assert source.count("fillcolor=forestgreen") == 7  # transitions 4-10 enabled at m0


def test_marking_changes_the_drawing():
    net = table2_net()
    graph = draw_net(net, net.marking(["A1", "B1", "C1"]))
    assert graph.source.count("fillcolor=forestgreen") == 3  # 1, 2, 3


@pytest.mark.skipif(shutil.which("dot") is None, reason="graphviz 'dot' not installed")
def test_jupyter_svg():
    net = table2_net()
    assert net._repr_svg_().lstrip().startswith("<?xml") or "<svg" in net._repr_svg_()
    state = net.new_state()
    state.post_event("start_a")
    assert "<svg" in state.marking._repr_svg_()


def test_jupyter_falls_back_to_text_without_dot(monkeypatch):
    monkeypatch.setenv("PATH", "")
    assert table2_net()._repr_svg_() is None
