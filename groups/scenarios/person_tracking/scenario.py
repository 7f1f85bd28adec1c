"""Visual and acoustic person tracking (seed paper, Section 5), run by the task planner.

A person stands in front of the robot gesturing and talking, walks to the robot's left beyond
the head's pan range, behind a room divider (out of the cameras' sight), round to the robot's
back, and calls. The task (nets/tasks/person_tracking.toml, a repeating task) says what each
subsystem does: while the person is seen, the head follows their head (`follow_person`), both
arms mimic their hands (`mimic_person`) and the platform turns after them beyond the head's
range (`turn_after_person`); lost, every subsystem is ready again until the microphones hear
the voice, the platform turns the cameras to it until they see the person (`turn_to_voice`),
and the tracking starts again. The planner compiles it into a verified coordination net and
the TaskRunner runs it in the person-tracking world (`world.py`).

Verdict (`verdict.py`): gaze error <= 5 deg at the 95th percentile while the person is
visible; visual reacquisition within 3 s after the person speaks while lost; mimicked hand
position error <= 10 cm at the 95th percentile (arms judged after a settling time once they
became active); over the cycles where both senses have the person, the fused bearing's
95th-percentile error at most 1.1 x the better sense's; a fused estimate in every cycle of
the run; the platform turned after the person and the task went round lost -> heard ->
reacquired.

The hand-written net this replaces (four markings: lost, tracking, turning, orienting) is not
kept as a fixture, because the generated net's reachability graph is not isomorphic to it
under any mapping of places: turning after the person is a mode of the platform's
`turn_after_person` action (the platform is active, standing, while the head alone can follow)
rather than a marking of its own; the four subsystems of the follow complete one by one on
their own done events, giving markings between "tracking" and "lost" that one transition
skipped; a repeating task's round ends in an explicit restart; and every subtask has a
failure path into the safe abort, which the hand-written net lacked.
"""

from __future__ import annotations

from mcaframe import Group
from mcaframe.groups.scenarios.common.shares import combined_outcome, merge_facts
from mcaframe.groups.scenarios.person_tracking.script import person_script
from mcaframe.groups.scenarios.person_tracking.verdict import decide
from mcaframe.nets.tasks import task_file
from mcaframe.parts import Deployment
from mcaframe.parts.runtime import PartSpec
from mcaframe.task import read_task

DEFAULT_DURATION_S = 60.0
TASK = "person_tracking"

__all__ = ["DEFAULT_DURATION_S", "TASK", "build", "build_group", "combine", "person_script",
           "run"]


def build(seed: int = 1, *, driver_options: dict | None = None):
    """The scenario's world group, with the shipped task planned and verified, and its parts
    by role."""
    from mcaframe.groups.scenarios.person_tracking.world import build as build_world

    return build_world(read_task(task_file(TASK)), seed, driver_options=driver_options)


def build_group() -> Group:
    """The scenario's group alone (a factory for `mcaframe replay FILE TARGET`)."""
    return build()[0]


def run(sim: bool = True, record: str | None = None, duration: float | None = None,
        seed: int = 1, quiet: bool = False, *, deployment: Deployment | None = None,
        part: PartSpec | None = None) -> dict:
    """Run person tracking through the task planner and return its verdict. With a
    `deployment` the part boundaries are one-cycle delays; with `part` too, this process runs
    that part only and returns its share of the verdict (`combine` makes the verdict of all
    parts' shares)."""
    from mcaframe.groups.scenarios.tasks.run import run_task

    return run_task(task_file(TASK), sim=sim, record=record, seed=seed, quiet=quiet,
                    duration=duration if duration is not None else DEFAULT_DURATION_S,
                    deployment=deployment, part=part)


def combine(shares: list[dict], wall_s: float) -> dict:
    """The verdict of a deployed run from every part's share (`run(..., part=...)`)."""
    return decide(combined_outcome(shares, wall_s), merge_facts(shares))


run.combine = combine  # type: ignore[attr-defined]
