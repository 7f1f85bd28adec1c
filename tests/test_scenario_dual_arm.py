"""Scenario dual-arm: the dumbbell lifted by both arms, run by the planning level from the shipped
task nets/tasks/dual_arm.toml, and the same task without its sync points (`--no-sync`), where
it tilts; the task file checked and run on its own; the bar actions' object-level control."""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math

import pytest

from mcaframe.cli import main
from mcaframe.errors import ParameterError, TargetError
from mcaframe.groups.armar.tasks import catalogue
from mcaframe.groups.armar.tasks.arm import ArmTaskInterface
from mcaframe.groups.scenarios.common.run import Firing
from mcaframe.groups.scenarios.dual_arm import scenario as dual_arm
from mcaframe.groups.scenarios.dual_arm.verdict import releases, sync_waits
from mcaframe.groups.scenarios.dual_arm.world import build as build_world
from mcaframe.modules.world import Box, Dumbbell
from mcaframe.nets.tasks import task_file
from mcaframe.task import plan_task

STAND = Box("stand", x=0.5, y=0.0, z=0.4, half_x=0.15, half_y=0.3, half_z=0.4)
LIFT_RISE = 0.12  # the task's lift: the centre rises from 0.83 m to 0.95 m
PHASES = ("approach", "grasp", "lift", "raise")


def _cli(*args: str) -> tuple[int, dict]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(["run", "armar", *args, "--sim", "--json"])
    return code, json.loads(out.getvalue())


@pytest.fixture(scope="module")
def nominal():
    """The scenario through the command line, as a user runs it."""
    return _cli("--scenario", "dual-arm")


@pytest.fixture(scope="module")
def unsynchronised():
    return _cli("--scenario", "dual-arm", "--no-sync")


def test_the_task_file_is_sound():
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(["task", "check", str(task_file("dual_arm")), "--json"])
    report = json.loads(out.getvalue())
    assert code == 0
    assert report["live"] is True and report["safe"] is True and report["deadlocks"] == []
    assert {s["start"] for s in report["subtasks"]} == {f"sync.{p}.start" for p in PHASES}


def test_dumbbell_lifted_level_without_stretching_to_the_goal_height(nominal):
    code, result = nominal
    metrics = result["metrics"]
    assert code == 0 and result["success"], result["reason"]
    assert result["scenario"] == "dual-arm"
    assert metrics["task_state"] == "done" and metrics["subsystem_failures"] == []
    assert metrics["lifted"] is True and metrics["dropped"] is False
    assert metrics["sync"] is True
    assert metrics["max_stretch_mm"] <= 5.0
    assert metrics["max_tilt_deg"] <= 2.0
    assert metrics["height_error_m"] <= 0.01
    assert metrics["final_height_m"] == pytest.approx(1.10, abs=0.01)
    assert metrics["grasp_width_m"] == pytest.approx(0.30, abs=0.03)  # within capture radius
    assert metrics["lifted_for_s"] >= 4.0  # lift and raise, 2 s each


def test_the_faster_left_arm_waits_for_the_slower_right_one(nominal):
    _, result = nominal
    waits = result["metrics"]["sync_waits"]
    assert result["metrics"]["sync_points"] == len(PHASES) == len(waits)
    # free moves at half the speed limits: the left hand is held at the end of each one
    assert waits["approach"]["left"] > 100 and waits["approach"]["right"] == 0
    assert waits["grasp"]["left"] > 10 and waits["grasp"]["right"] == 0
    # carrying, both hands follow one object trajectory on one clock and arrive together
    for phase in ("lift", "raise"):
        assert waits[phase] == {"left": 0, "right": 0}


def test_each_phase_starts_only_after_both_arms_completed_the_last(nominal):
    names = nominal[1]["firings"]
    starts = [n for n in names if n.endswith(".start") or n == "task.finish"]
    assert starts == [f"sync.{p}.start" for p in PHASES] + ["task.finish"]
    for previous, phase in zip(PHASES, PHASES[1:], strict=False):
        before = names[:names.index(f"sync.{phase}.start")]
        assert {f"left_{previous}.completed", f"right_{previous}.completed"} <= set(before)


def test_the_task_file_runs_on_its_own_with_the_scenarios_verdict(nominal):
    code, result = _cli("--task", str(task_file("dual_arm")))
    assert code == 0 and result["success"], result["reason"]
    assert result["scenario"] == "dual_arm"  # a task run is named after its task
    assert result["metrics"]["sync_waits"] == nominal[1]["metrics"]["sync_waits"]
    assert result["metrics"]["max_tilt_deg"] == nominal[1]["metrics"]["max_tilt_deg"]


def test_without_sync_points_one_hand_lifts_its_end_alone_and_the_bar_tilts(unsynchronised):
    code, result = unsynchronised
    metrics = result["metrics"]
    assert code == 1 and result["success"] is False
    assert "tilted" in result["reason"]
    assert metrics["sync"] is False
    # the left hand lifted its end while the right one was still on its way: the bar pivots on
    # the end resting on the stand, by at least the lift's rise over the bar's length
    assert metrics["max_tilt_deg"] >= math.degrees(math.asin(LIFT_RISE / 0.30))
    names = result["firings"]
    assert names.index("left_lift.start") < names.index("right_grasp.start")
    assert not any(n.startswith("sync.") for n in names)
    # each arm went on at once, nobody waited at the points between phases
    for phase in PHASES[:-1]:
        assert metrics["sync_waits"][phase] == {"left": 0, "right": 0}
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
    with pytest.raises(TargetError, match="do not slip"):
        build_world(dual_arm.task(), slips=1)


def test_without_sync_removes_every_sync_point_and_nothing_else():
    synced = dual_arm.task()
    alone = dual_arm.without_sync(synced)
    assert [s.sync for s in alone.subtasks] == [None] * len(synced.subtasks)
    assert [(s.name, s.subsystems, s.action, s.parameters, s.after) for s in alone.subtasks] \
        == [(s.name, s.subsystems, s.action, s.parameters, s.after) for s in synced.subtasks]
    assert plan_task(alone, catalogue()).task_net.net.transitions


def test_sync_waits_count_cycles_from_each_arms_completion_to_its_release():
    period = 0.01
    task_net = plan_task(dual_arm.task(), catalogue()).task_net
    firings = [Firing(t * period, "tasks", name, None) for t, name in [
        (2, "sync.approach.start"), (10, "left_approach.completed"),
        (25, "right_approach.completed"), (25, "sync.grasp.start"),
        (40, "right_grasp.completed"), (43, "left_grasp.completed"), (43, "sync.lift.start")]]
    assert sync_waits(firings, releases(task_net), period) == {
        "approach": {"left": 15, "right": 0}, "grasp": {"left": 0, "right": 3}}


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



def _bar_interface(side: str, hand, other, *, gripped: bool = True) -> ArmTaskInterface:
    interface = ArmTaskInterface("interface", catalogue(), f"{side}_arm")
    for name, value in zip(("hand_x", "hand_y", "hand_z"), hand, strict=True):
        interface.si[interface.SI[name]] = value
    for name, value in zip(("other_hand_x", "other_hand_y", "other_hand_z"), other,
                           strict=True):
        interface.si[interface.SI[name]] = value
    interface.si[interface.SI["other_grip"]] = 1.0 if gripped else 0.0
    interface.skills.grip = 1.0 if gripped else 0.0
    interface.bar.width = 0.30
    return interface


def test_bar_control_corrects_the_object_only_with_a_bar_between_the_hands():
    left = _bar_interface("left", (0.5, 0.15, 1.0), (0.5, 0.05, 0.83))
    far = left.bar._object_control((0.5, 0.0, 1.0), left.skills.hand())
    assert far == pytest.approx([0.5, 0.15, 1.0])  # its place on the bar, uncorrected
    assert left.bar.grasp_width is None  # not fixed from hands that hold nothing between them
    assert _bar_interface("left", (0.5, 0.15, 1.0), (0.5, -0.15, 1.0),
                          gripped=False).bar.holding() is False


def test_bar_handles_lie_half_the_width_to_each_side():
    left = _bar_interface("left", (0, 0, 0), (0, 0, 0))
    right = _bar_interface("right", (0, 0, 0), (0, 0, 0))
    assert left.bar.handle((0.5, 0.0, 1.0), 0.30) == pytest.approx([0.5, 0.15, 1.0])
    assert right.bar.handle((0.5, 0.0, 1.0), 0.30) == pytest.approx([0.5, -0.15, 1.0])


def test_object_level_correction_levels_the_bar_and_recentres_it():
    level_l, level_r = (0.5, 0.15, 1.0), (0.5, -0.15, 1.0)
    for side, mine, other in (("left", level_l, level_r), ("right", level_r, level_l)):
        interface = _bar_interface(side, mine, other)
        interface.bar._object_control((0.5, 0.0, 1.0), mine)  # first call: grasp width
        assert interface.bar.grasp_width == pytest.approx(0.30)
    tilted_l, tilted_r = (0.5, 0.15, 1.01), (0.5, -0.15, 0.99)  # left 2 cm higher
    targets = []
    for side, mine, other in (("left", tilted_l, tilted_r), ("right", tilted_r, tilted_l)):
        interface = _bar_interface(side, mine, other)
        interface.bar.grasp_width = 0.30
        targets.append(interface.bar._object_control((0.5, 0.0, 1.0), mine))
    # half of the bar's error, times the gain 0.5, for each hand, in opposite directions
    assert targets[0] == pytest.approx([0.5, 0.15, 0.995])
    assert targets[1] == pytest.approx([0.5, -0.15, 1.005])
    sunk = _bar_interface("left", (0.5, 0.15, 0.98), (0.5, -0.15, 0.98))
    sunk.bar.grasp_width = 0.30  # both 2 cm low: raise the centre
    assert sunk.bar._object_control((0.5, 0.0, 1.0), sunk.skills.hand())[2] == \
        pytest.approx(1.01)
