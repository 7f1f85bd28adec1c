"""Person tracking, run by the task planner, as three parts in lock-step (execution,
coordination, world) gives the verdict and metrics of one process with the same one-cycle
boundaries: the task runner and the person-following actions in the coordination part, the
drivers in the execution part, the person, cameras and microphones in the world part."""

from __future__ import annotations

import json

from parts_launch import assert_every_part_ran, launch_scenario

from mcaframe.groups.armar.deployment import deployment
from mcaframe.groups.scenarios.person_tracking.scenario import run

DURATION = "3"  # the head and arms follow the person, the platform stands


def test_person_tracking_as_parts_equals_one_process_with_the_boundaries():
    alone = run(sim=True, quiet=True, duration=float(DURATION), deployment=deployment())
    parts, stderr = launch_scenario("person-tracking", DURATION)
    assert list(parts) == list(alone)
    alone["metrics"].pop("wall_s"), parts["metrics"].pop("wall_s")  # measured, not computed
    assert alone["firings"] == ["sync.follow.start"]  # the task started across parts
    assert alone["metrics"]["gaze_samples"] > 100
    # compared as JSON: the sound-only errors are NaN (nobody spoke unseen yet), never ==
    assert json.dumps(parts, sort_keys=True) == json.dumps(alone, sort_keys=True)
    assert_every_part_ran(stderr, 300)
