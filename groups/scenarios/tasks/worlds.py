"""The worlds a task file can run in on ARMAR, by the name its `[task] world` field gives.

A world builds the room, the robot with its task interfaces and a TaskRunner for the planned
task, and judges the run. A scenario of the seed paper that runs as a task adds its world here,
so that `mcaframe run armar --task FILE` needs no option beyond the file."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from mcaframe.errors import TargetError
from mcaframe.task import TaskSpec

DEFAULT_WORLD = "fetch-and-place"


@dataclass(frozen=True)
class TaskWorld:
    """``build(spec, seed, *, slips, replanner) -> (root, parts)``; ``parts`` holds at least
    ``runner`` (the TaskRunner) and ``report`` (the planning report), and may hold ``done``
    (a predicate ending the run early, returning the reason: a repeating task never reaches
    ``task.done``) and ``duration_s`` (the default run length). ``judge(outcome, parts)``
    gives the scenarios' verdict dict. A world that runs as parts also gives
    ``facts(parts, runs_here)``: what the verdict reads from the modules of one part
    (`mcaframe.groups.scenarios.common.shares`)."""

    name: str
    doc: str
    build: Callable[..., tuple]
    judge: Callable[..., dict]
    facts: Callable[..., dict] | None = None


def _fetch_and_place() -> TaskWorld:
    from mcaframe.groups.scenarios.tasks.verdict import judge
    from mcaframe.groups.scenarios.tasks.world import build
    return TaskWorld(DEFAULT_WORLD, "the fetch-and-place room: a person offering a bottle, a "
                     "table behind two obstacles", build, judge)


def _person_tracking() -> TaskWorld:
    from mcaframe.groups.scenarios.person_tracking.verdict import facts, judge
    from mcaframe.groups.scenarios.person_tracking.world import build
    return TaskWorld("person-tracking", "the person-tracking room: a person walks out of the "
                     "head's range, behind a divider and round the robot's back, and calls",
                     build, judge, facts)


def _table2() -> TaskWorld:
    from mcaframe.groups.scenarios.table2.world import build, judge
    return TaskWorld("table2", "the seed paper's Table 2: subsystems A, B, C executing tasks "
                     "of random length", build, judge)


def _dual_arm() -> TaskWorld:
    from mcaframe.groups.scenarios.dual_arm.verdict import judge
    from mcaframe.groups.scenarios.dual_arm.world import build
    return TaskWorld("dual-arm", "a dumbbell on a low stand, lifted with both arms; the right "
                     "arm is the slower one", build, judge)


WORLDS: dict[str, Callable[[], TaskWorld]] = {
    DEFAULT_WORLD: _fetch_and_place,
    "person-tracking": _person_tracking,
    "table2": _table2,
    "dual-arm": _dual_arm,
}


def world_for(spec: TaskSpec) -> TaskWorld:
    """The world ``spec`` names (the default without a `world` field); TargetError naming the
    file and line and the known worlds otherwise."""
    name = spec.world or DEFAULT_WORLD
    if name not in WORLDS:
        known = ", ".join(sorted(WORLDS))
        raise TargetError(f"{spec.where(None, 'world')}: task '{spec.name}' names world "
                          f"'{name}', which ARMAR does not have (known: {known})")
    return WORLDS[name]()
