"""Dual-arm dumbbell lift (seed paper, Section 5): an object-level controller for the centre of
a lightweight dumbbell lifted by both arms, synchronised by the coordination net.

The object trajectory (`DumbbellPlan`) is a chain of segments for the dumbbell's centre:
approach the handles from above, close both grippers on them, lift, raise to the goal height.
Each arm's hand trajectory is derived from it (centre plus half the grasp width along the bar)
by a `HandFromObject` follower, which runs a segment on a clock started when the net starts
that segment and holds its arm while the net does. The end of each segment is a
synchronisation point: the follower reports it, the net gates that arm back to ready, and
starts the next segment for both arms together once both have arrived (nets/dual_arm.py), so
neither arm can run ahead.

The arms are not alike: the right arm is the slower one (`right_speed`, by default half the
left arm's hand speed, acceleration and joint-speed limits, as for an arm with slower drives
or a heavy tool on its wrist), so its free moves take longer and the left arm waits for it at
the synchronisation points. `sync=False` (`--no-sync`) runs the same controller on the net
without the synchronisation transitions: each arm goes through the segments on its own, the
left hand closes on its handle and lifts while the right one is still on its way, and the
dumbbell, pivoting on its other end, tilts.

Verdict: hand-to-hand distance within 5 mm of the grasp width while both hands carry it;
dumbbell tilt <= 2 deg from the first grip to the end; goal height reached within 1 cm; both
arms passed every synchronisation point, and at least one of them waited for the other there
(`sync_waits`: cycles each arm was held at each point), so the run exercised the
synchronisation rather than arms that happen to run in step.
"""

from __future__ import annotations

import argparse

from mcaframe import Group
from mcaframe.coordination import CoordinationModule, place_element
from mcaframe.errors import ParameterError, TargetError
from mcaframe.groups.armar import TASK_GROUPS, build_robot
from mcaframe.groups.scenarios.common.open_inputs import (
    NO_RESTART,
    leave_disables_open,
    leave_idle,
    leave_orientation_open,
    leave_wrenches_open,
)
from mcaframe.groups.scenarios.common.run import compile_group, run_scenario
from mcaframe.groups.scenarios.common.shares import combined_outcome, merge_facts, share
from mcaframe.groups.scenarios.common.trigger import Trigger
from mcaframe.groups.scenarios.dual_arm.task import SIDES, DumbbellPlan, HandFromObject
from mcaframe.groups.scenarios.dual_arm.verdict import (
    SCENARIO,
    LiftMonitor,
    decide,
    facts,
    settings,
)
from mcaframe.modules.world import Dumbbell, dumbbell_scene, scene_map
from mcaframe.nets import load_net
from mcaframe.nets.dual_arm import GROUPS, SEGMENTS, segment_place
from mcaframe.parts import Deployment
from mcaframe.parts.runtime import PartSpec
from mcaframe.petri.pnml import write_pnml

DEFAULT_DURATION_S = 40.0
# the left arm's hand limits; the right arm's are these times `right_speed`
HAND_LIMITS = {"v_max": 0.4, "a_max": 0.5, "joint_speed": 1.5}
RIGHT_SPEED = 0.5
RIGHT_SPEED_RANGE = (0.05, 2.0)


def build(seed: int = 1, *, sync: bool = True, right_speed: float = RIGHT_SPEED,
          driver_options: dict | None = None):
    """The scenario group and its parts. `right_speed` scales the right hand's speed,
    acceleration and joint-speed limits against the left's; `sync=False` coordinates the arms
    by the net without synchronisation transitions (`dual_arm_no_sync`)."""
    low, high = RIGHT_SPEED_RANGE
    if not low <= right_speed <= high:
        raise ParameterError(f"scenario {SCENARIO}: right_speed must lie in [{low}, {high}] "
                             f"(a fraction of the left arm's hand limits), got {right_speed}")
    scene = dumbbell_scene()
    stand = scene.table
    root = Group("dual_arm", doc="lift a dumbbell with both arms, synchronised by the net")
    world_map = scene_map(scene)
    robot = root.add(build_robot(known_map=world_map, world_map=world_map,
                                 driver_options=driver_options))
    dumbbell = root.add(Dumbbell("dumbbell", stand))
    centre = (stand.x, stand.y, stand.top + 0.03)
    plan = DumbbellPlan(centre, dumbbell.width, goal=(stand.x - 0.05, 0.0, 1.10))
    monitor = root.add(LiftMonitor("monitor"))
    net = load_net("dual_arm" if sync else "dual_arm_no_sync")
    coordination = root.add(CoordinationModule("coordination", net))
    start = root.add(Trigger("planner", "go", delay=0.2))
    root.cross_edge(start, "co", coordination, "si", {"go": "go"})
    groups, followers = {}, {}
    for side, arm in zip(SIDES, GROUPS, strict=True):
        group = root.add(Group(f"{side}_object", doc=f"{side} hand trajectory from the object's"))
        follower = group.add(HandFromObject("follower", side, plan))
        group.export("si", follower)
        group.export("co", follower)
        groups[side], followers[side] = group, follower
        owner = None if sync else arm
        root.sensor_edge(coordination, group, {place_element(segment_place(s, owner)): f"seg_{s}"
                                               for s in SEGMENTS})
        other = "right_arm" if side == "left" else "left_arm"
        root.sensor_edge(robot, group, {f"{arm}_{e}": e
                                        for e in ("status", "hand_x", "hand_y", "hand_z")}
                         | {f"{other}_hand_{a}": f"other_{a}" for a in "xyz"})
        root.control_edge(group, robot, {f"{arm}_target_{a}": f"{arm}_target_{a}"
                                         for a in ("x", "y", "z", "orient", "mode")})
        root.cross_edge(group, "co", coordination, "si", {"sync": f"{side}_sync"})
        root.cross_edge(group, "co", dumbbell, "si", {"grip": f"{side}_grip"})
        root.sensor_edge(robot, dumbbell, {f"{arm}_hand_{a}": f"{side}_tcp_{a}" for a in "xyz"})
        root.sensor_edge(dumbbell, robot, {"mass_per_hand": f"{arm}_payload_mass"})
        coordination.bind(root, arm, robot.find(TASK_GROUPS[arm]))
        root.gate(group, coordination, coordination.activation_element(arm))
        hand = robot.find(f"{arm}/task/hand")
        scale = right_speed if side == "right" else 1.0
        for name, value in HAND_LIMITS.items():
            hand.set_parameter(name, value * scale)
        hand.set_parameter("track_iterations", 2)
    root.cross_edge(groups["left"], "co", groups["right"], "si", {"grip": "other_grip"})
    root.cross_edge(groups["right"], "co", groups["left"], "si", {"grip": "other_grip"})
    root.sensor_edge(dumbbell, monitor, {e: e for e in LiftMonitor.sensor_inputs})
    leave_idle(root, robot, ("head", "torso", "platform"),
               why="only the arms move the dumbbell: head, torso and platform hold still "
               "(gaze_mode 0, move 0, goal_mode 0)")
    leave_orientation_open(root, robot, GROUPS)
    leave_disables_open(root, robot, GROUPS)
    leave_wrenches_open(root, robot)
    root.leave_open("si", coordination, ["restart"], why=NO_RESTART)
    return root, {"robot": robot, "dumbbell": dumbbell, "plan": plan, "monitor": monitor,
                  "coordination": coordination, "followers": followers, "net": net}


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
    """The dual-arm lift, synchronised (or, --no-sync, not) by the net, and its verdict. With
    a `deployment` the part boundaries are one-cycle delays; with `part` too, this process runs
    that part only and returns its share of the verdict (`combine` makes the verdict of all
    parts' shares)."""
    if part is not None and deployment is None:
        raise TargetError("a part needs its deployment")
    options = None  # the boards step in lock with the bus on either clock
    root, parts = build(seed, sync=sync, right_speed=right_speed, driver_options=options)
    plan = compile_group(root, deployment=deployment)
    coordination = parts["coordination"]
    lifted_at: list[float] = []

    def done() -> bool | str:
        if coordination.net_state.is_marked("lifted"):
            lifted_at[:] = lifted_at or [coordination.time.now]
            if coordination.time.now - lifted_at[0] >= 0.5:  # hold it, then judge
                return "dumbbell held at the goal height"
        return False

    outcome = run_scenario(
        plan, nets=[coordination], done=done, sim=sim, record=record, quiet=quiet,
        duration=duration if duration is not None else DEFAULT_DURATION_S,
        config={"scenario": SCENARIO, "seed": seed, "sync": sync, "right_speed": right_speed},
        net_pnml=write_pnml(parts["net"]), part=part)
    setup = settings(parts, period=plan.partitions["main"].time.period)
    if part is not None:
        local = set(outcome.part["local"]) if outcome.part else set()
        return share(outcome, facts(parts, local.__contains__), **setup)
    return decide(outcome, facts(parts), **setup)


def combine(shares: list[dict], wall_s: float) -> dict:
    """The verdict of a deployed run from every part's share (`run(..., part=...)`)."""
    return decide(combined_outcome(shares, wall_s), merge_facts(shares), **shares[0]["options"])


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--no-sync", dest="sync", action="store_false",
                        help="coordinate without the synchronisation transitions: each arm "
                             "runs through the segments on its own")
    parser.add_argument("--right-speed", type=float, default=RIGHT_SPEED, metavar="FRACTION",
                        help="right hand's speed limits as a fraction of the left's "
                             f"(default {RIGHT_SPEED}; 1 makes the arms mirror images)")


run.add_arguments = _add_arguments
run.combine = combine
