"""The compiled net: Figure 3 per subsystem, readable deterministic names, one transition per
synchronisation point, guards for events; and verification of generated tasks, where the
explored normal flow agrees with the full net (abort path included)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from task_samples import CATALOGUE

from mcaframe.petri.reachability import reachability_graph
from mcaframe.task import SubtaskSpec, TaskBuilder, TaskSpec, compile_task, plan_task, verify
from mcaframe.task.compile import Progress
from mcaframe.task.spec import FailurePolicy


def sample():
    return (TaskBuilder("s")
            .subtask("x", "a", "wait", when="go")
            .subtask("y", "b", "wait", sync="p", after="x")
            .subtask("z", "c", "wait", sync="p", after="x")
            .subtask("w", ["a", "b"], "lift", after=["y", "z"], on_failure="retry 1")
            .build())


def test_names_are_readable_and_compiling_twice_gives_the_same_net():
    first, second = compile_task(sample(), CATALOGUE), compile_task(sample(), CATALOGUE)
    places = [p.id for p in first.net.places]
    assert places[:6] == ["a.ready", "a.active", "b.ready", "b.active", "c.ready", "c.active"]
    assert {"x.pending", "x.running", "x.done", "w.a.running", "w.a.held", "w.ok",
            "w.failing", "w.retries_left_0", "w.retries_left_1"} <= set(places)
    transitions = [t.id for t in first.net.transitions]
    assert transitions[:3] == ["x.start", "sync.p.start", "w.start"]
    assert places == [p.id for p in second.net.places]
    assert transitions == [t.id for t in second.net.transitions]
    assert first.net.groups == {"a": "a.active", "b": "b.active", "c": "c.active"}


def test_a_synchronisation_point_is_one_transition_starting_both():
    tn = compile_task(sample(), CATALOGUE)
    start = tn.net.transition("sync.p.start")
    assert {"y.running", "z.running", "b.active", "c.active"} <= {p for p, _ in start.outputs}
    assert {"x.done", "b.ready", "c.ready"} <= {p for p, _ in start.inputs}
    assert [r.subsystem for r in tn.starts["sync.p.start"]] == ["b", "c"]
    assert tn.start_of["y"] == tn.start_of["z"] == "sync.p.start"


def test_an_event_is_a_guard_on_the_start():
    tn = compile_task(sample(), CATALOGUE)
    assert tn.net.transition("x.start").guard.source == "go__x > 0.5"  # latched per start
    assert tn.net.transition("x.completed").event == "a.done"
    assert tn.net.transition("w.a.failed").event == "a.failed"


def test_each_subsystem_is_ready_active_or_held_in_every_reachable_state():
    tn = compile_task(sample(), CATALOGUE)
    graph = reachability_graph(tn.net)
    index = {p.id: i for i, p in enumerate(tn.net.places)}
    for sub in ("a", "b", "c"):
        ids = [index[f"{sub}.ready"], index[f"{sub}.active"]] + [
            index[p.held[sub]] for p in tn.places.values() if sub in p.held]
        counts = np.array([sum((graph.bits(s) >> i) & 1 for i in ids)
                           for s in range(graph.n_states)])
        assert set(counts.tolist()) == {1}, sub


def test_a_net_compiled_from_progress_starts_where_the_task_is():
    progress = Progress({"x": "done", "y": "running", "z": "running", "w": "pending"},
                        {"y": {"b": "running"}, "z": {"c": "running"}}, {"w": 0})
    tn = compile_task(sample(), CATALOGUE, progress)
    marked = set(tn.net.initial_marking.marked)
    assert {"x.done", "y.running", "b.active", "z.running", "c.active", "a.ready",
            "w.pending", "w.retries_left_0"} <= marked
    assert tn.progress(frozenset(marked)) == progress
    assert verify(tn).ok


def test_repeating_task_is_live_from_every_state():
    task = TaskBuilder("r", repeat=True).subtask("x", "a", "wait").subtask(
        "y", "b", "wait", after="x", on_failure="retry 1").build()
    report = plan_task(task, CATALOGUE)
    assert report.live and "task.restart" in [t.id for t in report.task_net.net.transitions]


@st.composite
def tasks(draw):
    n = draw(st.integers(1, 5))
    subtasks = []
    for i in range(n):
        kind = draw(st.sampled_from(["one", "one", "two", "drive"]))
        after = tuple(sorted(draw(st.sets(st.sampled_from([f"s{k}" for k in range(i)]),
                                          max_size=2)))) if i else ()
        policy = draw(st.sampled_from([FailurePolicy(declared=False), FailurePolicy(1),
                                       FailurePolicy(2)]))
        if kind == "two":
            subtasks.append(SubtaskSpec(f"s{i}", ("a", "b"), "lift", after=after,
                                        on_failure=policy))
        elif kind == "drive":
            subtasks.append(SubtaskSpec(f"s{i}", ("c",), "drive_to", {"goal": "home"},
                                        after=after, on_failure=policy))
        else:
            sub = draw(st.sampled_from(["a", "b", "c"]))
            subtasks.append(SubtaskSpec(f"s{i}", (sub,), "wait", after=after,
                                        on_failure=policy))
    if draw(st.booleans()) and subtasks[0].subsystems == ("a",):
        first = subtasks[0]
        subtasks[0] = SubtaskSpec(first.name, first.subsystems, "wait", after=first.after,
                                  on_failure=FailurePolicy(0, "alternative", "spare"))
        subtasks.append(SubtaskSpec("spare", ("b",), "wait"))
    return TaskSpec("generated", tuple(subtasks), repeat=draw(st.booleans()))


@settings(max_examples=40, deadline=None)
@given(tasks())
def test_generated_tasks_are_sound_and_the_abort_path_needs_no_exploring(task):
    tn = compile_task(task, CATALOGUE)
    reduced, full = verify(tn), verify(tn, full=True)
    assert reduced.problems == [] and full.problems == []
    assert reduced.live is full.live is True and reduced.safe is full.safe is True
    assert reduced.states <= full.states
    # in the full net every abort ends in the safe state: all subsystems ready
    index = {p.id: i for i, p in enumerate(tn.net.places)}
    graph = full.graph
    for s in range(graph.n_states):
        bits = graph.bits(s)
        if (bits >> index["task.aborted"]) & 1:
            assert all((bits >> index[f"{x}.ready"]) & 1 for x in tn.subsystems)
