"""PNML import/export: round trips, foreign variants, malformed and hostile files."""

from __future__ import annotations

from importlib import resources

import pytest

from mcaframe.nets import available_nets, load_net
from mcaframe.nets.table2 import table2_net
from mcaframe.petri import NetBuilder, PetriError, PNMLError, analyse
from mcaframe.petri.pnml import read_pnml, write_pnml


def graph_of(net):
    """The reachability graph as comparable sets (markings and labelled edges by name)."""
    graph = analyse(net).graph
    names = [t.name for t in net.transitions]
    markings = [frozenset(graph.marking(s)) for s in range(graph.n_states)]
    edges = {(markings[s], names[t], markings[d])
             for s, t, d in zip(graph.src.tolist(), graph.label.tolist(), graph.dst.tolist(),
                                strict=True)}
    return set(markings), edges


def bindings(net):
    return ([(p.id, p.name, p.initial, p.capacity, p.group, p.doc) for p in net.places],
            [(t.id, t.name, t.event, t.guard.source if t.guard else None, t.priority, t.doc,
              sorted(t.inputs), sorted(t.outputs)) for t in net.transitions],
            net.mode, net.rule)


def test_round_trip_keeps_the_reachability_graph_and_bindings(tmp_path):
    net = table2_net()
    path = tmp_path / "t2.pnml"
    write_pnml(net, path)
    back = read_pnml(path)
    assert graph_of(back) == graph_of(net)
    assert bindings(back) == bindings(net)


def test_round_trip_of_a_pt_net_with_weights_capacity_guard_priority():
    net = (NetBuilder("cell", mode="pt")
           .place("parts", initial=4).place("box", capacity=6, group="packer")
           .transition("pack", {"parts": 2}, {"box": 3}, guard="belt > 0.5", priority=2)
           .transition("ship", {"box": 3}, [], event="truck")
           .build())
    back = read_pnml(write_pnml(net))
    assert bindings(back) == bindings(net)
    assert graph_of(back) == graph_of(net)


def test_shipped_table2_pnml_is_the_python_net():
    assert "table2" in available_nets()
    assert bindings(load_net("table2")) == bindings(table2_net())
    text = (resources.files("mcaframe.nets") / "table2.pnml").read_text()
    assert bindings(read_pnml(text)) == bindings(table2_net())
    assert "<toolspecific tool=\"mcaframe\"" in text and "<page" in text


NO_PAGE_VALUE = """<?xml version="1.0"?>
<pnml>
  <net id="n1" type="http://www.pnml.org/version-2009/grammar/ptnet">
    <name><value>foreign</value></name>
    <place id="p1"><name><value>start</value></name>
      <initialMarking><value>2</value></initialMarking></place>
    <place id="p2"/>
    <transition id="t1"><name><value>move</value></name></transition>
    <arc id="a1" source="p1" target="t1"><inscription><value>2</value></inscription></arc>
    <arc id="a2" source="t1" target="p2"/>
  </net>
</pnml>
"""


def test_import_without_page_and_with_value_labels():
    net = read_pnml(NO_PAGE_VALUE)
    assert net.name == "foreign" and net.mode == "pt"
    assert [(p.id, p.name, p.initial) for p in net.places] == [("p1", "start", 2), ("p2", "p2", 0)]
    assert net.transition("move").inputs == (("p1", 2),)
    state = net.new_state()
    state.fire("move")
    assert state.marking.tokens == (0, 1)


def test_nested_pages_are_flattened():
    text = """<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml"><net id="n">
      <page id="outer"><place id="a"><initialMarking><text>1</text></initialMarking></place>
        <page id="inner"><transition id="t"/><arc id="x" source="a" target="t"/></page>
      </page></net></pnml>"""
    net = read_pnml(text)
    assert [p.id for p in net.places] == ["a"] and net.transition("t").inputs == (("a", 1),)


@pytest.mark.parametrize("body, element, line, message", [
    ('<place id="p"/>\n<transition id="t"/>\n<arc id="bad" source="p" target="nowhere"/>',
     "bad", 6, "unknown node 'nowhere'"),
    ('<place id="p">\n<initialMarking><text>lots</text></initialMarking></place>',
     "p", 4, "initialMarking must be an integer"),
    ('<place id="p"/>\n<place id="p"/>', "p", 5, "id used twice"),
    ('<place id="p"/>\n<place id="q"/>\n<arc id="pp" source="p" target="q"/>', "pp", 6,
     "must join a place and a transition"),
])
def test_malformed_pnml_names_element_and_line(body, element, line, message):
    # line 1 declaration, 2 <pnml>, 3 <net>, body from line 4
    text = f'<?xml version="1.0"?>\n<pnml>\n<net id="n">\n{body}\n</net></pnml>'
    with pytest.raises(PNMLError) as caught:
        read_pnml(text, source="bad.pnml")
    assert caught.value.element == element
    assert caught.value.line == line
    assert message in str(caught.value)
    assert f"bad.pnml:{line}" in str(caught.value)


def test_not_well_formed_xml_gives_the_line():
    with pytest.raises(PNMLError, match=r"broken.pnml:3: not well-formed") as caught:
        read_pnml("<pnml>\n<net id='n'>\n<place id='p'></net>\n</pnml>", source="broken.pnml")
    assert caught.value.line == 3


def test_ce_structure_errors_point_at_the_element():
    text = """<pnml><net id="n">
      <toolspecific tool="mcaframe"><mode>ce</mode></toolspecific>
      <place id="p"><initialMarking><text>3</text></initialMarking></place>
    </net></pnml>"""
    with pytest.raises(PNMLError, match="at most one token") as caught:
        read_pnml(text)
    assert caught.value.element == "p" and caught.value.line == 3


BILLION_LAUGHS = """<?xml version="1.0"?>
<!DOCTYPE pnml [
  <!ENTITY lol "lol">
  <!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
  <!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
  <!ENTITY lol4 "&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;">
]>
<pnml><net id="n"><name><text>&lol4;</text></name></net></pnml>
"""

EXTERNAL_ENTITY = """<?xml version="1.0"?>
<!DOCTYPE pnml [<!ENTITY secret SYSTEM "file:///etc/passwd">]>
<pnml><net id="n"><name><text>&secret;</text></name></net></pnml>
"""


@pytest.mark.parametrize("text", [BILLION_LAUGHS, EXTERNAL_ENTITY])
def test_entities_are_refused(text):
    with pytest.raises(PNMLError, match="refused: the file contains a document type") as caught:
        read_pnml(text.encode())
    assert caught.value.line == 2


def test_undeclared_entity_is_refused():
    with pytest.raises(PNMLError, match="not well-formed"):
        read_pnml("<pnml><net id='n'><name><text>&boom;</text></name></net></pnml>")


def test_callable_guards_cannot_be_exported():
    net = (NetBuilder("g").place("a", initial=1)
           .transition("t", ["a"], [], guard=lambda values: True).build())
    with pytest.raises(PetriError, match="Python callable"):
        write_pnml(net)


def test_missing_file():
    with pytest.raises(PNMLError, match="cannot read file"):
        read_pnml("/nonexistent/net.pnml")
