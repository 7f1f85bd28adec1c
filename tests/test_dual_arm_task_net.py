"""The planner's net of nets/tasks/dual_arm.toml has the reachability graph of the hand-written
dual-arm net it replaces (tests/data/nets/dual_arm.pnml), and without its sync points lets
one arm run ahead.

The graphs are compared as labelled transition systems: both are explored with the petri
package's explorer, their states paired from the initial markings by a simultaneous
breadth-first walk over corresponding transitions (`start_<phase>` = `sync.<phase>.start`,
`<side>_sync` = `<side>_<phase>.completed`, `finish` = `task.finish`), and every pair must
mark the corresponding places (`<arm>_ready`/`_active` = `<arm>.ready`/`.active`, `lifted` =
`task.done`). The walk is a bijection exactly when the graphs are isomorphic. Left out of the
comparison: the hand-written net's `restart` (an operator's event the scenario never raised: a
task runs once and ends in `task.done`), and the task net's abort path (failures, which the
hand-written net did not model; the planner verifies it separately).
"""

from __future__ import annotations

from collections import deque
from pathlib import Path

import pytest

from mcaframe.groups.armar.tasks import catalogue
from mcaframe.groups.scenarios.dual_arm.scenario import task, without_sync
from mcaframe.petri import Net
from mcaframe.petri.pnml import read_pnml
from mcaframe.petri.reachability import reachability_graph
from mcaframe.task import plan_task
from mcaframe.task.verify import analysis_net

HAND_WRITTEN = Path(__file__).parent / "data" / "nets" / "dual_arm.pnml"
ARMS = ("left_arm", "right_arm")
PHASES = ("approach", "grasp", "lift", "raise")


def hand_written_net() -> Net:
    net = read_pnml(HAND_WRITTEN)
    kept = [t for t in net.transitions if t.name != "restart"]
    return Net(net.name, net.places, kept, mode=net.mode, rule=net.rule)


def task_label(name: str) -> str:
    """The hand-written transition a task-net transition corresponds to."""
    if name.startswith("sync."):
        return f"start_{name.split('.')[1]}"
    if name.endswith(".completed"):
        return f"{name.split('_')[0]}_sync"
    return {"task.finish": "finish"}.get(name, name)


def labelled(graph, label) -> list[dict[str, int]]:
    """Per state: the successor under each (corresponding) transition label."""
    names = [label(t.name) for t in graph.net.transitions]
    out: list[dict[str, int]] = [{} for _ in range(graph.n_states)]
    for s, t, d in zip(graph.src.tolist(), graph.label.tolist(), graph.dst.tolist(),
                       strict=True):
        assert names[t] not in out[s], f"two '{names[t]}' successors: not deterministic"
        out[s][names[t]] = d
    return out


def marked(graph, state: int) -> set[str]:
    return set(graph.marking(state).marked)


def corresponding(hand: set[str], task: set[str]) -> bool:
    same_arms = all((f"{a}_ready" in hand) == (f"{a}.ready" in task)
                    and (f"{a}_active" in hand) == (f"{a}.active" in task) for a in ARMS)
    return same_arms and ("lifted" in hand) == ("task.done" in task)


def isomorphic(hand, gen) -> tuple[bool, str]:
    """Pair the states of both graphs (see the module docstring)."""
    hand_next, gen_next = labelled(hand, lambda n: n), labelled(gen, task_label)
    pair, back = {0: 0}, {0: 0}
    queue = deque([(0, 0)])
    while queue:
        h, g = queue.popleft()
        if not corresponding(marked(hand, h), marked(gen, g)):
            return False, f"states {h}/{g} mark different places"
        if set(hand_next[h]) != set(gen_next[g]):
            return False, f"states {h}/{g} enable {sorted(hand_next[h])} / {sorted(gen_next[g])}"
        for label, h2 in hand_next[h].items():
            g2 = gen_next[g][label]
            if pair.get(h2, g2) != g2 or back.get(g2, h2) != h2:
                return False, f"'{label}' from {h}/{g} leads to unpaired states"
            if h2 not in pair:
                pair[h2], back[g2] = g2, h2
                queue.append((h2, g2))
    if len(pair) != hand.n_states or len(back) != gen.n_states:
        return False, f"{len(pair)} pairs for {hand.n_states} / {gen.n_states} states"
    return True, ""


@pytest.fixture(scope="module")
def graphs():
    report = plan_task(task(), catalogue())
    gen = reachability_graph(analysis_net(report.task_net))
    return reachability_graph(hand_written_net()), gen


def test_the_task_net_has_the_hand_written_nets_reachability_graph(graphs):
    hand, gen = graphs
    assert hand.complete and gen.complete
    assert hand.n_states == gen.n_states == 18  # start, 4 phases x 4 arm states, the end
    assert hand.n_edges == gen.n_edges
    same, why = isomorphic(hand, gen)
    assert same, why


def test_the_comparison_tells_a_different_graph_apart(graphs):
    hand, _ = graphs
    alone = reachability_graph(analysis_net(plan_task(without_sync(task()), catalogue())
                                            .task_net))
    same, why = isomorphic(hand, alone)
    assert not same and "enable" in why


def test_without_sync_points_one_arm_runs_through_its_phases_alone():
    task_net = plan_task(without_sync(task()), catalogue()).task_net
    net = task_net.net
    # every start hands one arm its subtask: no transition starts both arms together
    assert len(task_net.starts) == 2 * len(PHASES)
    assert all(len(requests) == 1 for requests in task_net.starts.values())
    state = net.new_state()
    fired = []
    while (tid := state.step()) is not None:
        fired.append(tid)
    assert fired == ["left_approach.start", "right_approach.start"]
    for phase in PHASES[1:]:
        state.post_event("left_arm.done")
        assert state.step() == f"left_{phase}.start"  # the right arm is still in 'approach'
    assert state.is_marked("right_approach.running")
