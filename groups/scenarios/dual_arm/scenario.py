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
from mcaframe.groups.scenarios.dual_arm.verdict import SCENARIO
from mcaframe.groups.scenarios.dual_arm.world import RIGHT_SPEED
from mcaframe.groups.scenarios.dual_arm.world import build as build_world
from mcaframe.nets.tasks import task_file
from mcaframe.task import TaskSpec, read_task

DEFAULT_DURATION_S = 40.0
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
        right_speed: float = RIGHT_SPEED) -> dict:
    """The dual-arm lift, synchronised (or, --no-sync, not) by the task's sync points, and
    its verdict."""
    from mcaframe.groups.scenarios.tasks.run import run_task
    result = run_task(task(sync=sync), sim=sim, record=record, seed=seed, quiet=quiet,
                      duration=duration if duration is not None else DEFAULT_DURATION_S,
                      world_options={"right_speed": right_speed})
    result["scenario"] = SCENARIO
    return result


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--no-sync", dest="sync", action="store_false",
                        help="run the task without its sync points: each arm goes through "
                             "the phases on its own")
    parser.add_argument("--right-speed", type=float, default=RIGHT_SPEED, metavar="FRACTION",
                        help="right hand's speed limits as a fraction of the left's "
                             f"(default {RIGHT_SPEED}; 1 makes the arms mirror images)")


run.add_arguments = _add_arguments  # type: ignore[attr-defined]
