"""Dual-arm dumbbell lift (seed paper, Section 5), run by the planning level: the shipped task
nets/tasks/dual_arm.toml in the ``dual-arm`` world (world.py), judged by verdict.py.

The task gives each arm its share of one object trajectory for the dumbbell's centre: approach
the handles from above, close both grippers on them, lift, raise to the goal height (ARMAR's
bar actions, groups/armar/tasks/bar.py). Each phase is a subtask per arm, and a sync point
per phase: the planner compiles it into a start transition that needs both arms' previous
phase done, so neither arm can run ahead. The right arm is the slower one (`--right-speed`),
so the left arm waits for it at the end of each free move (`sync_waits`).

`sync=False` (`--no-sync`) runs the same task with its sync points removed (`without_sync`):
each arm goes through the phases on its own, the left hand closes on its handle and lifts
while the right one is still on its way, and the dumbbell, pivoting on its other end, tilts.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

from mcaframe import Group
from mcaframe.errors import TargetError
from mcaframe.groups.scenarios.common.run import compile_group, run_scenario
from mcaframe.groups.scenarios.common.shares import combined_outcome, merge_facts, share
from mcaframe.groups.scenarios.dual_arm.verdict import SCENARIO, decide, facts, settings
from mcaframe.groups.scenarios.dual_arm.world import RIGHT_SPEED
from mcaframe.groups.scenarios.dual_arm.world import build as build_world
from mcaframe.nets.tasks import task_file
from mcaframe.parts import Deployment
from mcaframe.parts.runtime import PartSpec
from mcaframe.petri.pnml import write_pnml
from mcaframe.task import TaskSpec, read_task

DEFAULT_DURATION_S = 40.0
HOLD_S = 0.5  # the task done, the dumbbell is held this long before the verdict
TASK = "dual_arm"


def without_sync(task: TaskSpec) -> TaskSpec:
    """The same task with no synchronisation point: every subtask starts on its own as soon
    as what it comes after is done."""
    return task.with_subtasks([replace(s, sync=None) for s in task.subtasks],
                              name=f"{task.name}_no_sync")


def task(*, sync: bool = True) -> TaskSpec:
    """The scenario's task: the shipped dual_arm.toml, or (`sync=False`) it without sync
    points."""
    spec = read_task(task_file(TASK))
    return spec if sync else without_sync(spec)


def build(seed: int = 1, *, sync: bool = True, right_speed: float = RIGHT_SPEED):
    """The scenario's world with its task planned (see world.build)."""
    return build_world(task(sync=sync), seed, right_speed=right_speed)


def build_group() -> Group:
    """The scenario's group alone (a factory for `mcaframe replay FILE TARGET`)."""
    return build()[0]


def build_group_no_sync() -> Group:
    """The group of a `--no-sync` run, for replaying its log."""
    return build(sync=False)[0]


def run(sim: bool = True, record: str | None = None, duration: float | None = None,
        seed: int = 1, quiet: bool = False, *, sync: bool = True,
        right_speed: float = RIGHT_SPEED, deployment: Deployment | None = None,
        part: PartSpec | None = None) -> dict:
    """The dual-arm lift, synchronised (or, --no-sync, not) by the task's sync points, and
    its verdict: the run ends half a second after the task is done (the dumbbell held at the
    goal height), or after it aborted. With a `deployment` the part boundaries are one-cycle
    delays; with `part` too, this process runs that part only and returns its share of the
    verdict (`combine` makes the verdict of all parts' shares)."""
    if part is not None and deployment is None:
        raise TargetError("a part needs its deployment")
    spec = task(sync=sync)
    root, parts = build_world(spec, seed, right_speed=right_speed)
    plan = compile_group(root, deployment=deployment)
    runner = parts["runner"]
    ended_at: list[float] = []

    def done() -> bool | str:
        if runner.finished:
            ended_at[:] = ended_at or [runner.time.now]
            if runner.time.now - ended_at[0] >= HOLD_S:
                return "dumbbell held at the goal height" if runner.state == 1.0 \
                    else "task aborted"
        return False

    outcome = run_scenario(
        plan, nets=[runner], done=done, sim=sim, record=record, quiet=quiet,
        duration=duration if duration is not None else DEFAULT_DURATION_S,
        config={"scenario": SCENARIO, "task": spec.name, "seed": seed, "sync": sync,
                "right_speed": right_speed},
        net_pnml=write_pnml(parts["report"].task_net.net), part=part)
    setup = settings(parts, period=plan.partitions["main"].time.period) | {"name": SCENARIO}
    if part is not None:
        local = set(outcome.part["local"]) if outcome.part else set()
        return share(outcome, facts(parts, local.__contains__), **setup)
    return decide(outcome, facts(parts), **setup)


def combine(shares: list[dict], wall_s: float) -> dict:
    """The verdict of a deployed run from every part's share (`run(..., part=...)`)."""
    return decide(combined_outcome(shares, wall_s), merge_facts(shares), **shares[0]["options"])


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--no-sync", dest="sync", action="store_false",
                        help="run the task without its sync points: each arm goes through "
                             "the phases on its own")
    parser.add_argument("--right-speed", type=float, default=RIGHT_SPEED, metavar="FRACTION",
                        help="right hand's speed limits as a fraction of the left's "
                             f"(default {RIGHT_SPEED}; 1 makes the arms mirror images)")


run.add_arguments = _add_arguments  # type: ignore[attr-defined]
run.combine = combine  # type: ignore[attr-defined]
