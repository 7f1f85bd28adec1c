"""The scenario nets: built in Python, shipped as PNML too; deadlock-free, safe, live."""

from __future__ import annotations

import importlib
from importlib import resources

import pytest

from mcaframe.nets import available_nets, load_net
from mcaframe.petri import analyse
from mcaframe.petri.pnml import read_pnml

SCENARIO_NETS = ("person_tracking",)  # fetch-and-place, dual-arm: tasks (nets/tasks)


def _shape(net):
    return (net.mode, net.rule,
            [(p.id, p.initial, p.group) for p in net.places],
            [(t.id, t.name, t.event, sorted(t.inputs), sorted(t.outputs))
             for t in net.transitions])


@pytest.mark.parametrize("name", SCENARIO_NETS)
def test_pnml_file_and_python_are_the_same_net(name):
    assert name in available_nets()
    from_file = read_pnml((resources.files("mcaframe.nets") / f"{name}.pnml").read_bytes())
    from_python = importlib.import_module(f"mcaframe.nets.{name}").build()
    assert _shape(from_file) == _shape(from_python)


@pytest.mark.parametrize("name, states", [("person_tracking", 4)])
def test_scenario_nets_are_deadlock_free_safe_live_and_reversible(name, states):
    report = analyse(load_net(name)).to_dict()
    assert report["deadlocks"] == []
    assert report["safe"] is True
    assert report["live"] is True
    assert report["reversible"] is True
    assert report["dead_transitions"] == []
    assert report["states"] == states


def test_person_tracking_voice_only_counts_while_lost():
    state = load_net("person_tracking").new_state()
    state.post_event("person_seen")
    assert state.post_event("voice_heard") is None  # tracking: nothing to reorient
    state.post_event("person_lost")
    assert state.post_event("voice_heard") == "t6"
    assert state.is_marked("platform_active") and not state.is_marked("head_active")
    assert state.post_event("person_seen") == "t7"
    assert state.is_marked("tracking") and state.is_marked("platform_ready")
