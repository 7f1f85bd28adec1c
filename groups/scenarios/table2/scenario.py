"""The seed paper's Table 2 experiment (scenario "table2"), run through the planner.

The experiment is the task file ``nets/tasks/table2.toml``: three subsystems A, B and C get new
tasks for one, two or all three of them at once (the synchronisation points), each only when
all are ready, in a cycle that hands out all seven of the paper's requests once per round. The
planner checks it against the Table 2 catalogue, compiles it into the ready/active net and
verifies it before anything runs; the task runner gates the subsystems by that net and each
subsystem's `WorkInterface` works on tasks of random length while active (world.py). The run
ends once every start and completion has fired and all subsystems are ready again. Pass
criteria: all of them fired at least once (the paper's transitions 1-10, counted in
``transition_counts``); no group ran its control pass while the net had it not active.
"""

from __future__ import annotations

from mcaframe import Group
from mcaframe.groups.scenarios.table2.world import build
from mcaframe.groups.scenarios.tasks.run import run_task
from mcaframe.nets.tasks import task_file
from mcaframe.task import read_task

SCENARIO = "table2"


def build_group(seed: int = 1) -> Group:
    """The scenario's group alone (a factory for `mcaframe replay FILE TARGET`)."""
    return build(read_task(task_file(SCENARIO)), seed)[0]


def run(sim: bool = True, record: str | None = None, duration: float | None = None,
        seed: int = 1, quiet: bool = False) -> dict:
    """The paper's Table 2 experiment, the task nets/tasks/table2.toml run by the planner."""
    return run_task(task_file(SCENARIO), sim=sim, record=record, duration=duration, seed=seed,
                    quiet=quiet)
