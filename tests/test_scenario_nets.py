"""The shipped hand-written net (the paper's Table 2; the other experiments are tasks): built in
Python, shipped as PNML too; deadlock-free, safe, live."""

from __future__ import annotations

import importlib
from importlib import resources

import pytest

from mcaframe.nets import available_nets, load_net
from mcaframe.petri import analyse
from mcaframe.petri.pnml import read_pnml

SCENARIO_NETS = ("table2",)  # fetch-and-place, person-tracking, dual-arm: tasks (nets/tasks)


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


@pytest.mark.parametrize("name, states", [("table2", 8)])
def test_scenario_nets_are_deadlock_free_safe_live_and_reversible(name, states):
    report = analyse(load_net(name)).to_dict()
    assert report["deadlocks"] == []
    assert report["safe"] is True
    assert report["live"] is True
    assert report["reversible"] is True
    assert report["dead_transitions"] == []
    assert report["states"] == states


