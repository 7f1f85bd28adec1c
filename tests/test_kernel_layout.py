"""The compiled layout is frozen and indexed by node number; the run state holds what changes."""

from __future__ import annotations

import dataclasses

import pytest
from kernel_blocks import Constant, Relay, Scale

from mcaframe import Group
from mcaframe.errors import StructureError


def chain():
    root = Group("root")
    arm = root.add(Group("arm"))
    source = arm.add(Constant("source", {"x": 3.0}))
    double = arm.add(Scale("double"))
    triple = root.add(Scale("triple", gain=3.0))
    relay = root.add(Relay("relay"))
    arm.sensor_edge(source, double)
    arm.export("so", double)
    root.sensor_edge(arm, triple)
    return root, source, double, triple, relay


def test_layout_is_frozen_and_indexed_by_node_number():
    root, source, double, triple, relay = chain()
    plan = root.compile()
    layout = plan.layout
    with pytest.raises(dataclasses.FrozenInstanceError):
        layout.links = ()
    assert [layout.nodes[i].path for i in layout.leaves] == [
        "root/arm/source", "root/arm/double", "root/triple", "root/relay"]
    numbers = {m.path: layout.index(m) for m in (source, double, triple)}
    assert layout.levels["sense"][numbers["root/arm/source"]] == 0
    assert layout.levels["sense"][numbers["root/arm/double"]] == 1
    assert layout.levels["sense"][numbers["root/triple"]] == 2
    assert list(layout.order["sense"][:3]) == [numbers[p] for p in (
        "root/arm/source", "root/arm/double", "root/triple")]
    slot = plan.slot(triple, "so", "x")
    assert layout.describe_slot(slot) == "root/triple.so.x"
    assert layout.nodes[layout.unit[numbers["root/arm/double"]]].path == "root/arm"
    levels = plan.structure().modules[numbers["root/triple"]].levels
    assert (levels.sense, levels.control) == (2, 0)
    with pytest.raises(StructureError, match="not part of the plan"):
        layout.index(Scale("stranger"))


def test_the_run_state_changes_and_the_layout_does_not():
    root, source, double, triple, relay = chain()
    plan = root.compile()
    links_before = plan.layout.links
    plan.start()
    plan.cycle()
    assert plan.buffer is plan.run.buffer and triple.so[0] == 3.0 * 2.0 * 3.0
    version = plan.run.version
    plan.set_active("root/arm", False)
    assert plan.run.version > version and not plan.is_active("root/arm")
    plan.reset()
    assert plan.is_active("root/arm") and not plan.buffer.any()
    assert plan.layout.links is links_before


def test_override_sources_names_what_it_refuses():
    root, source, double, triple, relay = chain()
    plan = root.compile()
    with pytest.raises(StructureError, match="'root/arm' is a group"):
        plan.override_sources([root.find("root/arm")], {})
    with pytest.raises(StructureError, match="no partition elsewhere"):
        plan.override_sources([source], {"elsewhere": lambda: None})


def test_an_overridden_source_is_played_not_run():
    root, source, double, triple, relay = chain()
    plan = root.compile()
    played = []

    def playback():
        source.so[0] = 10.0 + len(played)
        played.append(True)

    plan.override_sources([source], {"main": playback})
    plan.start()
    plan.cycle()
    assert double.so[0] == 20.0 and triple.so[0] == 60.0  # the played value, not 3.0
    plan.cycle()
    assert double.so[0] == 22.0 and plan.overridden_sources == ["root/arm/source"]
    assert "sense" not in vars(source)
