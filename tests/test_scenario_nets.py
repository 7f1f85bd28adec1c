"""The scenario nets: built in Python, shipped as PNML too; deadlock-free, safe, live."""

from __future__ import annotations

import importlib
from importlib import resources

import pytest

from mcaframe.nets import available_nets, load_net
from mcaframe.petri import analyse
from mcaframe.petri.pnml import read_pnml

SCENARIO_NETS = ("dual_arm",)  # fetch-and-place and person-tracking: tasks (nets/tasks)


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


@pytest.mark.parametrize("name, states", [("dual_arm", 18)])
def test_scenario_nets_are_deadlock_free_safe_live_and_reversible(name, states):
    report = analyse(load_net(name)).to_dict()
    assert report["deadlocks"] == []
    assert report["safe"] is True
    assert report["live"] is True
    assert report["reversible"] is True
    assert report["dead_transitions"] == []
    assert report["states"] == states


def test_dual_arm_net_waits_for_both_arms_at_each_synchronisation_point():
    state = load_net("dual_arm").new_state()
    state.post_event("go")
    assert state.is_marked("seg_approach")
    state.post_event("left_sync")
    assert state.step() is None  # left is at its point, right is not: nothing may start
    assert state.is_marked("left_arm_ready") and state.is_marked("right_arm_active")
    assert state.post_event("left_sync") is None  # the left arm cannot report twice
    state.post_event("right_sync")
    assert state.step() == "t_start_grasp"
    assert state.is_marked("left_arm_active") and state.is_marked("right_arm_active")
