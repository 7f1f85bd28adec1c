"""The dual-arm lift as three parts in lock-step (execution, coordination, world) gives the
verdict and metrics of one process with the same one-cycle boundaries, to the last digit: the
arms synchronised by the task net in the coordination part, their drivers in the execution part,
the dumbbell in the world part."""

from __future__ import annotations

from parts_launch import assert_every_part_ran, launch_scenario

from mcaframe.groups.armar.deployment import deployment
from mcaframe.groups.scenarios.dual_arm.scenario import run

DURATION = "4"  # the left arm at the first synchronisation point, waiting for the right


def test_dual_arm_as_parts_equals_one_process_with_the_boundaries():
    alone = run(sim=True, quiet=True, duration=float(DURATION), deployment=deployment())
    parts, stderr = launch_scenario("dual-arm", DURATION)
    assert list(parts) == list(alone)
    alone["metrics"].pop("wall_s"), parts["metrics"].pop("wall_s")  # measured, not computed
    assert "left_approach.completed" in alone["firings"]  # the left arm reached its sync point
    assert parts == alone
    assert_every_part_ran(stderr, 400)
