"""Scenario dual-arm: the dumbbell lifted by both arms, synchronised by the coordination net."""

from __future__ import annotations

import pytest

from mcaframe.groups import scenario_dual_arm
from mcaframe.nets.dual_arm import SEGMENTS

SYNC_ORDER = [name for segment in SEGMENTS
              for name in (f"start_{segment}", "left_sync", "right_sync")] + ["finish"]


@pytest.fixture(scope="module")
def nominal():
    return scenario_dual_arm.run(sim=True, seed=1, quiet=True)


def test_dumbbell_lifted_level_without_stretching_to_the_goal_height(nominal):
    metrics = nominal["metrics"]
    assert nominal["success"], nominal["reason"]
    assert metrics["lifted"] is True and metrics["dropped"] is False
    assert metrics["max_stretch_mm"] <= 5.0
    assert metrics["max_tilt_deg"] <= 2.0
    assert metrics["height_error_m"] <= 0.01
    assert metrics["final_height_m"] == pytest.approx(1.10, abs=0.01)
    assert metrics["grasp_width_m"] == pytest.approx(0.30, abs=0.03)  # within capture radius
    assert metrics["lifted_for_s"] >= 4.0  # lift + raise segments and the final hold


def test_both_arms_reach_every_synchronisation_point_within_two_cycles(nominal):
    metrics = nominal["metrics"]
    assert metrics["sync_points"] == 4
    assert max(metrics["sync_spread_cycles"]) <= 2
    names = nominal["firings"]
    assert [n for n in names if n.startswith("start_") or n == "finish"] == \
        [f"start_{s}" for s in SEGMENTS] + ["finish"]
    assert sorted(names) == sorted(SYNC_ORDER)


def test_object_trajectory_has_the_nets_segments_and_derives_both_hands():
    plan = scenario_dual_arm.DumbbellPlan((0.5, 0.0, 0.83), 0.30, goal=(0.45, 0.0, 1.10))
    assert tuple(s.name for s in plan.segments) == SEGMENTS
    assert plan.segments[-1].end == (0.45, 0.0, 1.10)
    assert plan.hand("left", (0.5, 0.0, 1.0)) == pytest.approx([0.5, 0.15, 1.0])
    assert plan.hand("right", (0.5, 0.0, 1.0)) == pytest.approx([0.5, -0.15, 1.0])


def test_object_level_correction_levels_the_bar_and_recentres_it():
    plan = scenario_dual_arm.DumbbellPlan((0.5, 0.0, 0.83), 0.30, goal=(0.45, 0.0, 1.10))
    left = scenario_dual_arm.HandFromObject("left", "left", plan)
    right = scenario_dual_arm.HandFromObject("right", "right", plan)
    level_l, level_r = (0.5, 0.15, 1.0), (0.5, -0.15, 1.0)
    for follower, mine, other in ((left, level_l, level_r), (right, level_r, level_l)):
        follower._object_control((0.5, 0.0, 1.0), mine, other)  # first call: grasp width
        assert follower.grasp_width == pytest.approx(0.30)
    tilted_l, tilted_r = (0.5, 0.15, 1.01), (0.5, -0.15, 0.99)  # left 2 cm higher
    target_l = left._object_control((0.5, 0.0, 1.0), tilted_l, tilted_r)
    target_r = right._object_control((0.5, 0.0, 1.0), tilted_r, tilted_l)
    # half of the bar's error, times the gain 0.5, for each hand, in opposite directions
    assert target_l == pytest.approx([0.5, 0.15, 0.995])
    assert target_r == pytest.approx([0.5, -0.15, 1.005])
    sunk_l, sunk_r = (0.5, 0.15, 0.98), (0.5, -0.15, 0.98)  # both 2 cm low: raise the centre
    assert left._object_control((0.5, 0.0, 1.0), sunk_l, sunk_r)[2] == pytest.approx(1.01)


def test_a_slow_arm_makes_the_other_wait_at_the_synchronisation_point():
    result = scenario_dual_arm.run(sim=True, seed=1, quiet=True, slow_right=0.15)
    metrics = result["metrics"]
    # the left hand is held at the end of 'approach' until the slow right hand arrives
    assert metrics["sync_waits"]["approach"]["first"] == "left"
    assert metrics["sync_waits"]["approach"]["cycles"] > 100
    names = result["firings"]
    for segment in SEGMENTS[1:]:  # each segment starts only after both arms reported
        start = names.index(f"start_{segment}")
        before = names[:start]
        assert before.count("left_sync") == before.count("right_sync") == \
            SEGMENTS.index(segment)
    # the lift itself stays synchronised: both hands track the same object trajectory
    assert metrics["max_tilt_deg"] <= 2.0 and metrics["max_stretch_mm"] <= 5.0
    assert metrics["height_error_m"] <= 0.01
    assert result["success"] is False and "cycles apart" in result["reason"]
