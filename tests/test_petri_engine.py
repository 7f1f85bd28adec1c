"""Firing rules, events, policies, guards and the bit-set fast path of the net engine."""

from __future__ import annotations

import dataclasses
import itertools
import logging

import pytest

from mcaframe.nets.table2 import table2_net
from mcaframe.petri import (
    GuardError,
    Net,
    NetBuilder,
    NetStructureError,
    NotEnabledError,
    PetriError,
    Place,
    PriorityPolicy,
    RandomPolicy,
    Transition,
)


def names(state):
    return [state.net.transition(t).name for t in state.enabled()]


def test_side_condition_rule_enables_the_paper_transitions():
    state = table2_net().new_state()
    assert names(state) == ["4", "5", "6", "7", "8", "9", "10"]
    state.fire("7")
    assert state.marking.marked == ("A1", "B1", "C2")
    assert names(state) == ["1", "2"]
    with pytest.raises(NotEnabledError, match="transition '4' is not enabled"):
        state.fire("4")


def test_side_condition_blocks_a_transition_whose_new_output_is_marked():
    net = (NetBuilder("contact")
           .place("a", initial=1).place("b", initial=1)
           .transition("t", ["a"], ["b"]).build())
    assert net.new_state().enabled() == ()


def test_literal_rule_blocks_every_transition_that_keeps_a_place_it_reads():
    # "all output places empty", read word for word: 4-9 keep a ready place (B2/C2, A2/C2,
    # A2/B2 ...) in their post-set, which must then be both marked and empty.
    net = table2_net(rule="literal")
    for bits in itertools.product((0, 1), repeat=6):
        marked = [p.id for p, on in zip(net.places, bits, strict=True) if on]
        state = net.new_state(marking=net.marking(marked))
        for number in ("4", "5", "6", "7", "8", "9"):
            assert not state.is_enabled(number)
    # Transition 10 (post-set A1, B1, C1, disjoint from its pre-set) is not blocked.
    assert names(net.new_state()) == ["10"]


def test_pt_weights_and_capacities():
    net = (NetBuilder("counting", mode="pt")
           .place("parts", initial=5).place("box", capacity=4)
           .transition("pack", {"parts": 2}, {"box": 2}).build())
    state = net.new_state()
    state.fire("pack")
    state.fire("pack")
    assert state.marking.tokens == (1, 4)
    assert state.enabled() == ()  # one part left and the box is full
    assert not net.bitmask


def test_ce_nets_refuse_counting():
    with pytest.raises(NetStructureError, match="arc weight 2"):
        Net("bad", [Place("p", initial=1)], [Transition("t", {"p": 2})])
    with pytest.raises(NetStructureError, match="at most one token"):
        Net("bad", [Place("p", initial=2)], [])
    with pytest.raises(NetStructureError, match="unknown place 'q'"):
        Net("bad", [Place("p")], [Transition("t", ["q"])])
    with pytest.raises(NetStructureError, match="id 'x' used by a place and a transition"):
        Net("bad", [Place("x")], [Transition("x")])


def test_net_structure_is_immutable():
    net = table2_net()
    with pytest.raises(dataclasses.FrozenInstanceError):
        net.name = "other"
    with pytest.raises(dataclasses.FrozenInstanceError):
        net.places[0].initial = 1
    moved = net.with_initial(["A1", "B2", "C2"])
    assert moved.initial_marking.marked == ("A1", "B2", "C2")
    assert net.initial_marking.marked == ("A2", "B2", "C2")


def test_events_fire_bound_transitions_and_unmatched_events_are_dropped(caplog):
    state = table2_net().new_state()
    assert state.post_event("start_ab") == "t7"
    with caplog.at_level(logging.WARNING, logger="mcaframe.petri"):
        assert state.post_event("c_done") is None
    assert state.missed_events == {"c_done": 1}
    assert "c_done" in caplog.text
    assert state.post_event("a_done") == "t1"
    assert state.post_event("b_done") == "t2"
    assert state.marking.marked == ("A2", "B2", "C2")  # the dropped c_done did not linger
    with pytest.raises(PetriError, match="no transition is bound to event 'nope'"):
        state.post_event("nope")


def test_event_bound_transitions_are_not_chosen_by_the_policy():
    state = table2_net(events=True).new_state()
    assert state.step() is None
    assert table2_net(events=False).new_state().step() == "t4"


def test_priority_policy_prefers_priority_then_declaration_order():
    net = (NetBuilder("choice")
           .place("p", initial=1).place("x").place("y").place("z")
           .transition("first", ["p"], ["x"])
           .transition("second", ["p"], ["y"], priority=2)
           .transition("third", ["p"], ["z"], priority=2)
           .build())
    state = net.new_state(policy=PriorityPolicy())
    assert state.step() == "second"


def test_random_policy_draws_only_among_the_top_priority():
    net = (NetBuilder("choice")
           .place("p", initial=1).place("x").place("y").place("z")
           .transition("low", ["p"], ["x"])
           .transition("a", ["p"], ["y"], priority=1)
           .transition("b", ["p"], ["z"], priority=1)
           .transition("back_y", ["y"], ["p"], priority=1)
           .transition("back_z", ["z"], ["p"], priority=1)
           .build())
    state = net.new_state(policy=RandomPolicy(3))
    chosen = set()
    for _ in range(200):
        chosen.add(state.step())
    assert chosen == {"a", "b", "back_y", "back_z"}


def test_fast_run_matches_step_by_step_for_the_same_seed():
    net = table2_net(events=False)
    fast = net.new_state(policy=RandomPolicy(11))
    slow = net.new_state(policy=RandomPolicy(11))
    trace = []
    slow.add_listener(lambda f: trace.append(f.index))
    for length in (1, 2, 57, 1000):
        assert fast.run(length) == length
        for _ in range(length):
            slow.step()
        assert fast.marking == slow.marking
        assert fast.last_fired == slow.last_fired == trace[-1]
        assert fast.firings == slow.firings
    assert set(trace) == set(range(10))  # the random walk visits every transition


def test_run_stops_in_a_deadlock():
    net = NetBuilder("once").place("a", initial=1).place("b").transition("t", ["a"], ["b"]).build()
    state = net.new_state(seed=1)
    assert state.run(10) == 1
    assert state.marking.marked == ("b",)
    assert state.last_fired == 0


def test_guards_read_conditions():
    net = (NetBuilder("guarded")
           .place("idle", initial=1).place("busy")
           .transition("go", ["idle"], ["busy"], guard="ready > 0.5 and not blocked")
           .build())
    state = net.new_state()
    assert net.conditions == ("ready", "blocked")
    assert state.step() is None
    state.conditions["ready"] = 1.0
    assert state.step() == "go"


@pytest.mark.parametrize("text", ["__import__('os')", "x.real > 0", "open('f')", "[1][0]",
                                  "lambda: 1"])
def test_guard_expressions_cannot_run_code(text):
    with pytest.raises(GuardError, match="not allowed|not an expression"):
        Transition("t", guard=text)


def test_listener_receives_firings_with_events():
    state = table2_net().new_state()
    seen = []
    state.add_listener(seen.append)
    state.post_event("start_c")
    state.fire("3")
    assert [(f.name, f.event, f.marking.marked) for f in seen] == [
        ("6", "start_c", ("A2", "B2", "C1")), ("3", None, ("A2", "B2", "C2"))]


def test_pt_net_with_unit_capacities_runs_on_bits():
    net = (NetBuilder("unit", mode="pt")
           .place("a", initial=1, capacity=1).place("b", capacity=1)
           .transition("t", ["a"], ["b"]).transition("u", ["b"], ["a"]).build())
    assert net.bitmask
    state = net.new_state(seed=0)
    assert state.run(5) == 5
    assert state.marking.marked == ("b",)
