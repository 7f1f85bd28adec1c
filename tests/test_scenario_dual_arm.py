"""Scenario dual-arm: the dumbbell lifted by both arms, synchronised by the coordination net, and
the same lift without the synchronisation transitions (`--no-sync`), where it tilts."""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math

import pytest

from mcaframe.cli import main
from mcaframe.errors import ParameterError
from mcaframe.groups.scenarios.common.run import Firing
from mcaframe.groups.scenarios.dual_arm import scenario as dual_arm
from mcaframe.groups.scenarios.dual_arm.task import DumbbellPlan, HandFromObject
from mcaframe.groups.scenarios.dual_arm.verdict import sync_waits
from mcaframe.modules.world import Box, Dumbbell
from mcaframe.nets import load_net
from mcaframe.nets.dual_arm import SEGMENTS
from mcaframe.petri import analyse

STAND = Box("stand", x=0.5, y=0.0, z=0.4, half_x=0.15, half_y=0.3, half_z=0.4)
LIFT_RISE = 0.12  # DumbbellPlan's default lift: the centre rises this much in 'lift'


@pytest.fixture(scope="module")
def nominal():
    return dual_arm.run(sim=True, seed=1, quiet=True)


@pytest.fixture(scope="module")
def unsynchronised():
    """The control experiment through the command line, as a user runs it."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(["run", "armar", "--scenario", "dual-arm", "--sim", "--json", "--no-sync"])
    return code, json.loads(out.getvalue())


def test_dumbbell_lifted_level_without_stretching_to_the_goal_height(nominal):
    metrics = nominal["metrics"]
    assert nominal["success"], nominal["reason"]
    assert metrics["lifted"] is True and metrics["dropped"] is False
    assert metrics["sync"] is True
    assert metrics["max_stretch_mm"] <= 5.0
    assert metrics["max_tilt_deg"] <= 2.0
    assert metrics["height_error_m"] <= 0.01
    assert metrics["final_height_m"] == pytest.approx(1.10, abs=0.01)
    assert metrics["grasp_width_m"] == pytest.approx(0.30, abs=0.03)  # within capture radius
    assert metrics["lifted_for_s"] >= 4.0  # lift + raise segments and the final hold


def test_the_faster_left_arm_waits_for_the_slower_right_one(nominal):
    waits = nominal["metrics"]["sync_waits"]
    assert nominal["metrics"]["sync_points"] == len(SEGMENTS) == len(waits)
    # free moves at half the speed limits: the left hand is held at the end of each one
    assert waits["approach"]["left"] > 100 and waits["approach"]["right"] == 0
    assert waits["grasp"]["left"] > 10 and waits["grasp"]["right"] == 0
    # carrying, both hands follow one object trajectory on one clock and arrive together
    for segment in ("lift", "raise"):
        assert waits[segment] == {"left": 0, "right": 0}


def test_each_segment_starts_only_after_both_arms_reported(nominal):
    names = nominal["firings"]
    assert [n for n in names if n.startswith("start_") or n == "finish"] == \
        [f"start_{s}" for s in SEGMENTS] + ["finish"]
    for k, segment in enumerate(SEGMENTS[1:], start=1):
        before = names[:names.index(f"start_{segment}")]
        assert before.count("left_sync") == before.count("right_sync") == k
    assert names.count("left_sync") == names.count("right_sync") == len(SEGMENTS)


def test_without_synchronisation_one_hand_lifts_its_end_alone_and_the_bar_tilts(unsynchronised):
    code, result = unsynchronised
    metrics = result["metrics"]
    assert code == 1 and result["success"] is False
    assert "tilted" in result["reason"]
    assert metrics["sync"] is False
    # the left hand lifted its end while the right one was still on its way: the bar pivots on
    # the end resting on the stand, by at least the lift's rise over the bar's length
    assert metrics["max_tilt_deg"] >= math.degrees(math.asin(LIFT_RISE / 0.30))
    names = result["firings"]
    assert names.index("left_start_lift") < names.index("right_start_grasp")
    assert not any(n in names for n in ("start_grasp", "start_lift", "start_raise"))
    # each arm went on at once, nobody waited at the points between segments
    for segment in SEGMENTS[:-1]:
        assert metrics["sync_waits"][segment] == {"left": 0, "right": 0}
    assert metrics["lifted"] is False  # the right hand closed where its handle no longer was


def test_mirror_image_arms_do_not_exercise_the_synchronisation():
    result = dual_arm.run(sim=True, seed=1, quiet=True, right_speed=1.0)
    waits = result["metrics"]["sync_waits"]
    assert all(cycles == 0 for point in waits.values() for cycles in point.values())
    assert result["metrics"]["max_tilt_deg"] <= 2.0
    assert result["success"] is False and "no arm waited" in result["reason"]


def test_scenario_flags():
    parser = argparse.ArgumentParser()
    dual_arm.run.add_arguments(parser)
    assert vars(parser.parse_args([])) == {"sync": True,
                                           "right_speed": dual_arm.RIGHT_SPEED}
    assert vars(parser.parse_args(["--no-sync", "--right-speed", "0.7"])) == \
        {"sync": False, "right_speed": 0.7}
    with pytest.raises(ParameterError, match="right_speed must lie in"):
        dual_arm.build(right_speed=0.0)


def test_sync_waits_count_cycles_from_each_arms_report_to_its_release():
    period = 0.01
    firings = [Firing(t * period, "net", name, None) for t, name in [
        (2, "start_approach"), (10, "left_sync"), (25, "right_sync"), (25, "start_grasp"),
        (40, "right_sync"), (43, "left_sync"), (43, "start_lift")]]
    assert sync_waits(firings, period) == {
        "approach": {"left": 15, "right": 0}, "grasp": {"left": 0, "right": 3}}
    alone = [Firing(t * period, "net", name, None) for t, name in [
        (2, "start_approach"), (10, "left_sync"), (10, "left_start_grasp"), (30, "right_sync"),
        (30, "right_start_grasp")]]
    assert sync_waits(alone, period) == {
        "approach": {"left": 0, "right": 0}}


def test_net_without_synchronisation_is_sound_and_lets_one_arm_run_ahead():
    net = load_net("dual_arm_no_sync")
    report = analyse(net).to_dict()
    assert report["deadlocks"] == [] and report["dead_transitions"] == []
    assert report["safe"] and report["live"] and report["reversible"]
    # apart from the go command and the end of the task no transition needs both arms ready
    joins = {t.name for t in net.transitions
             if {"left_arm_ready", "right_arm_ready"} <= {p for p, _ in t.inputs}}
    assert joins == {"start_approach", "finish"}
    state = net.new_state()
    state.post_event("go")
    state.post_event("left_sync")
    assert state.step() == "t_left_start_grasp"  # the right arm has not reported
    assert state.is_marked("left_arm_seg_grasp") and state.is_marked("left_arm_active")
    assert state.is_marked("right_arm_seg_approach") and state.is_marked("right_arm_active")


def test_both_nets_share_everything_but_the_synchronisation():
    synced, alone = load_net("dual_arm"), load_net("dual_arm_no_sync")
    assert {t.event for t in synced.transitions} == {t.event for t in alone.transitions}
    assert synced.groups == alone.groups


def test_one_hand_lifting_its_end_tilts_the_bar_about_the_other_end():
    bell = Dumbbell("dumbbell", STAND, width=0.3)
    left, right = bell.handle("left"), bell.handle("right")
    bell.si[:] = (*left, 1.0, *right, 0.0)
    bell.time.dt = 0.01
    bell.sense()
    assert bell.so[bell.SO.held_left] == 1.0 and bell.so[bell.SO.tilt_deg] == 0.0
    bell.si[2] = 0.83 + 0.18  # raise the left hand 18 cm: the right end slides on the stand
    bell.sense()
    assert bell.so[bell.SO.tilt_deg] == pytest.approx(math.degrees(math.asin(0.18 / 0.3)))
    reach = math.sqrt(0.3 ** 2 - 0.18 ** 2)
    assert bell.handle("right") == pytest.approx([0.5, 0.15 - reach, 0.83])
    assert bell.so[bell.SO.z] == pytest.approx(0.83 + 0.09)
    assert bell.so[bell.SO.lifted] == 0.0 and bell.so[bell.SO.dropped] == 0.0
    bell.si[2] = 0.83 + 0.31  # higher than the bar is long: it swings off the stand
    bell.sense()
    assert bell.so[bell.SO.dropped] == 1.0 and bell.so[bell.SO.held_left] == 0.0


def test_follower_corrects_the_object_only_with_a_bar_between_the_hands():
    plan = DumbbellPlan((0.5, 0.0, 0.83), 0.30, goal=(0.45, 0.0, 1.10))
    left = HandFromObject("left", "left", plan)
    far = left._object_control((0.5, 0.0, 1.0), (0.5, 0.15, 1.0), (0.5, 0.05, 0.83))
    assert far == pytest.approx(plan.hand("left", (0.5, 0.0, 1.0)))
    assert left.grasp_width is None  # not fixed from hands that hold nothing between them


def test_object_trajectory_has_the_nets_segments_and_derives_both_hands():
    plan = DumbbellPlan((0.5, 0.0, 0.83), 0.30, goal=(0.45, 0.0, 1.10))
    assert tuple(s.name for s in plan.segments) == SEGMENTS
    assert plan.segments[-1].end == (0.45, 0.0, 1.10)
    assert plan.hand("left", (0.5, 0.0, 1.0)) == pytest.approx([0.5, 0.15, 1.0])
    assert plan.hand("right", (0.5, 0.0, 1.0)) == pytest.approx([0.5, -0.15, 1.0])


def test_object_level_correction_levels_the_bar_and_recentres_it():
    plan = DumbbellPlan((0.5, 0.0, 0.83), 0.30, goal=(0.45, 0.0, 1.10))
    left = HandFromObject("left", "left", plan)
    right = HandFromObject("right", "right", plan)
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
