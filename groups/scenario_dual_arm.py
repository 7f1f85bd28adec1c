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
import math
from dataclasses import dataclass

from mcaframe import Group, Module, Parameter
from mcaframe.coordination import CoordinationModule, place_element
from mcaframe.errors import ParameterError
from mcaframe.groups.armar import TASK_GROUPS, build_robot
from mcaframe.groups.scenario_common import compile_group, run_scenario, verdict
from mcaframe.groups.scenario_tasks import Trigger
from mcaframe.modules.motion.min_jerk import MinJerkSegment
from mcaframe.modules.world import Dumbbell, dumbbell_scene, scene_map
from mcaframe.nets import load_net
from mcaframe.nets.dual_arm import GROUPS, SEGMENTS, segment_place
from mcaframe.petri.pnml import write_pnml

SCENARIO = "dual-arm"
DEFAULT_DURATION_S = 40.0
SIDES = ("left", "right")
STRETCH_LIMIT_M = 0.005
TILT_LIMIT_DEG = 2.0
HEIGHT_TOLERANCE_M = 0.01
REACHED, UNREACHABLE = 3, -1  # HandStatus
# the left arm's hand limits; the right arm's are these times `right_speed`
HAND_LIMITS = {"v_max": 0.4, "a_max": 0.5, "joint_speed": 1.5}
RIGHT_SPEED = 0.5
RIGHT_SPEED_RANGE = (0.05, 2.0)


@dataclass(frozen=True)
class Segment:
    """One piece of the object trajectory: the centre from `start` to `end`. `move` segments
    are point-to-point moves of each hand (the controller plans them); `track` segments are
    min-jerk object motions of `duration` s that both hands track cycle by cycle."""

    name: str
    kind: str  # "move" or "track"
    start: tuple[float, float, float]
    end: tuple[float, float, float]
    duration: float = 0.0
    grip: bool = False  # close the grippers at the end of this segment


class DumbbellPlan:
    """The object trajectory and how each hand follows it."""

    def __init__(self, centre: tuple[float, float, float], width: float,
                 goal: tuple[float, float, float], *, clearance: float = 0.10,
                 lift: float = 0.12, track_time: float = 2.0):
        x, y, z = centre
        above = (x, y, z + clearance)
        lifted = (x + 0.5 * (goal[0] - x), y, z + lift)
        self.width = width
        self.goal = goal
        self.segments = (
            Segment("approach", "move", above, above),
            Segment("grasp", "move", above, centre, grip=True),
            Segment("lift", "track", centre, lifted, track_time),
            Segment("raise", "track", lifted, goal, track_time),
        )

    def hand(self, side: str, centre) -> list[float]:
        """A hand's grasp point for the object centre (the bar lies along the world y axis)."""
        half = 0.5 * self.width if side == "left" else -0.5 * self.width
        return [centre[0], centre[1] + half, centre[2]]


class HandFromObject(Module):
    """One arm's hand target from the object trajectory, and its synchronisation points.

    While both grippers are closed this is the object-level controller's share for one
    hand: the hand's place on the desired object pose, plus a correction of the measured object
    centre (midpoint of both measured hands) towards the desired centre, plus half the
    correction of the measured bar (vector between the hands) towards the bar at the
    grasp and level along the world y axis (which corrects stretch and tilt together). Both
    followers compute the same corrections from the same measurements, so the object, not each
    hand, is what is controlled.

    Until both grippers have closed with the hands a bar's width apart (the other hand not there
    yet, which the synchronisation points rule out) it follows its share of the object
    trajectory without correction: there is no object between the hands to control.

    Runs in a group gated by the same net flag as the arm's task group, so it is held whenever
    the net holds the arm at a synchronisation point. Its inputs `seg_<segment>` are the net's
    marking of the segment places this arm follows.
    """

    close_time = Parameter(0.4, range=(0.0, 5.0), doc="time the gripper takes to close (s)")
    sync_tolerance = Parameter(0.005, range=(1e-4, 0.1),
                               doc="hand within this distance of the segment end counts (m)")
    centre_gain = Parameter(0.5, range=(0.0, 0.95),
                            doc="share of the object-centre error corrected each cycle")
    width_gain = Parameter(0.5, range=(0.0, 0.95),
                           doc="share of the bar's error (length and level) corrected each cycle")
    bar_tolerance = Parameter(0.03, range=(0.001, 0.2),
                              doc="both grippers closed with the hands this close to the bar's "
                                  "width apart count as holding the bar (m)")

    def __init__(self, name: str, side: str, plan: DumbbellPlan, **parameters):
        self.side = side
        self.plan = plan
        prefix = f"{side}_arm_target_"
        outputs = tuple(prefix + a for a in ("x", "y", "z", "orient", "mode"))
        super().__init__(
            name,
            sensor_inputs=tuple(f"seg_{s}" for s in SEGMENTS) + (
                "status", "hand_x", "hand_y", "hand_z", "other_x", "other_y", "other_z",
                "other_grip"),
            controller_outputs=outputs + ("sync", "grip", "progress", "segment"),
            **parameters)
        self.reset()

    def reset(self) -> None:
        self.marked = -1  # the segment the net marks, seen in sense()
        self.started = 0.0  # when the net started it
        self.segment = -1  # the segment control() follows
        self.elapsed = 0.0
        self.gripped = 0.0
        self.closing = 0.0
        self.issued = 0.0
        self.grasp_width: float | None = None
        self.motion: MinJerkSegment | None = None

    def sense(self) -> None:
        # sense() runs even while the net holds the arm, so both followers see the cycle in
        # which the net starts a segment and run it on one clock. (The arm that arrived last
        # is still active in that cycle, the one that waited is released a cycle later:
        # counting each follower's own control cycles would put the hands a cycle apart.)
        k = next((i for i in range(len(SEGMENTS)) if self.si[i] > 0.5), -1)
        if k != self.marked:
            self.marked = k
            self.started = self.time.now

    def control(self) -> None:
        si, co = self.si, self.co
        k = self.marked
        if k != self.segment:
            self.segment = k
            self.closing = 0.0
            self.issued = self.time.now
            seg = self.plan.segments[k] if k >= 0 else None
            self.motion = MinJerkSegment(seg.start, seg.end, seg.duration) \
                if seg is not None and seg.kind == "track" else None
            co[self.CO.sync] = 0.0
        if k < 0:
            return
        seg = self.plan.segments[k]
        self.elapsed = self.time.now - self.started + self.time.dt
        n = len(SEGMENTS)
        status = si[n]
        hand = (si[n + 1], si[n + 2], si[n + 3])
        other = (si[n + 4], si[n + 5], si[n + 6])
        both_closed = self.gripped > 0.5 and si[n + 7] > 0.5
        if seg.kind == "move":
            target = self.plan.hand(self.side, seg.end)
            mode = 1.0
            fresh = self.time.now - self.issued > 2.5 * self.time.period
            arrived = fresh and status == REACHED
            progress = 1.0 if arrived else 0.0
        else:
            t = min(self.elapsed, seg.duration)
            centre, _, _ = self.motion.sample(t)
            target = self._object_control(centre, hand, other) if both_closed \
                else self.plan.hand(self.side, centre)
            mode = 2.0
            progress = t / seg.duration if seg.duration > 0 else 1.0
            final = self.plan.hand(self.side, seg.end)
            arrived = progress >= 1.0 and math.dist(hand, final) <= self.sync_tolerance
        if arrived and seg.grip:
            self.gripped = 1.0
            self.closing += self.time.dt
            arrived = self.closing >= self.close_time
        co[:5] = (*target, 0.0, mode)
        co[self.CO.sync] = 1.0 if arrived else 0.0
        co[self.CO.grip] = self.gripped
        co[self.CO.progress] = progress
        co[self.CO.segment] = float(k)

    def _object_control(self, centre, hand, other) -> list[float]:
        span = [h - o for h, o in zip(hand, other, strict=True)]  # from the other hand to mine
        place = self.plan.hand(self.side, centre)
        if self.grasp_width is None:
            length = math.sqrt(sum(v * v for v in span))
            if abs(length - self.plan.width) > self.bar_tolerance:
                return place  # the hands are not a bar's width apart: no bar between them
            self.grasp_width = length
        sign = 1.0 if self.side == "left" else -1.0
        wanted_span = [0.0, sign * self.grasp_width, 0.0]  # the bar level, along the world y
        measured = [(h + o) / 2.0 for h, o in zip(hand, other, strict=True)]
        return [p + self.centre_gain * (c - m) + self.width_gain * 0.5 * (w - v)
                for p, c, m, w, v in zip(place, centre, measured, wanted_span, span, strict=True)]


class LiftMonitor(Module):
    """Measures the lift: worst tilt from the first grip on (one hand lifting its end alone
    tilts the bar too), worst stretch while both hands carry it."""

    sensor_inputs = ("held_left", "held_right", "lifted", "dropped", "stretch", "tilt_deg", "z")

    def __init__(self, name: str, **parameters):
        super().__init__(name, sensor_outputs=("max_stretch", "max_tilt_deg", "lifted_for"),
                         **parameters)
        self.reset()

    def reset(self) -> None:
        self.max_stretch = 0.0
        self.max_tilt = 0.0
        self.lifted_for = 0.0

    def sense(self) -> None:
        held_left, held_right, lifted, _, stretch, tilt, _ = self.si
        if held_left > 0.5 or held_right > 0.5:
            self.max_tilt = max(self.max_tilt, float(tilt))
        if lifted > 0.5:
            self.max_stretch = max(self.max_stretch, abs(float(stretch)))
            self.lifted_for += self.time.dt
        self.so[:] = (self.max_stretch, self.max_tilt, self.lifted_for)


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
        right_speed: float = RIGHT_SPEED) -> dict:
    """The dual-arm lift, synchronised (or, --no-sync, not) by the net, and its verdict."""
    options = None  # the boards step in lock with the bus on either clock
    root, parts = build(seed, sync=sync, right_speed=right_speed, driver_options=options)
    plan = compile_group(root, quiet=quiet)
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
        net_pnml=write_pnml(parts["net"]))
    return _judge(outcome, parts, period=plan.partitions["main"].time.period)


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--no-sync", dest="sync", action="store_false",
                        help="coordinate without the synchronisation transitions: each arm "
                             "runs through the segments on its own")
    parser.add_argument("--right-speed", type=float, default=RIGHT_SPEED, metavar="FRACTION",
                        help="right hand's speed limits as a fraction of the left's "
                             f"(default {RIGHT_SPEED}; 1 makes the arms mirror images)")


run.add_arguments = _add_arguments


def sync_waits(firings, period: float) -> dict[str, dict[str, int]]:
    """Cycles each arm was held at each synchronisation point: from its own `<side>_sync` to
    the firing that set it moving again (the next segment's start, or the finish)."""
    waits: dict[str, dict[str, int]] = {}
    for side in SIDES:
        releases = {"finish"} | {f"start_{s}" for s in SEGMENTS} \
            | {f"{side}_start_{s}" for s in SEGMENTS}
        point, arrived = 0, None
        for firing in firings:
            if firing.transition == f"{side}_sync":
                arrived = firing.t
            elif arrived is not None and firing.transition in releases:
                waits.setdefault(SEGMENTS[point], {})[side] = round((firing.t - arrived) / period)
                point, arrived = point + 1, None
                if point == len(SEGMENTS):
                    break
    return {segment: waits[segment] for segment in SEGMENTS
            if len(waits.get(segment, {})) == len(SIDES)}


def _judge(outcome, parts, *, period: float) -> dict:
    dumbbell, monitor, goal = parts["dumbbell"], parts["monitor"], parts["plan"].goal
    z = float(dumbbell.so[dumbbell.SO.z])
    lifted = bool(dumbbell.so[dumbbell.SO.lifted] > 0.5)
    waits = sync_waits(outcome.firings, period)
    metrics = {
        "max_stretch_mm": round(monitor.max_stretch * 1000.0, 3),
        "max_tilt_deg": round(monitor.max_tilt, 3),
        "height_error_m": round(abs(z - goal[2]), 4),
        "final_height_m": round(z, 4),
        "grasp_width_m": round(float(dumbbell.so[dumbbell.SO.grasp_width]), 4),
        "lifted": lifted,
        "dropped": bool(dumbbell.so[dumbbell.SO.dropped] > 0.5),
        "sync": parts["net"].name == "dual_arm",
        "sync_points": len(waits),
        "sync_waits": waits,
        "lifted_for_s": round(monitor.lifted_for, 3),
        "wall_s": round(outcome.wall_s, 3),
        "missed_events": dict(parts["coordination"].missed_events),
    }
    failures = []
    if not lifted or metrics["dropped"]:
        failures.append("the dumbbell is not held up by both hands")
    if monitor.max_stretch > STRETCH_LIMIT_M:
        failures.append(f"hand distance strayed {metrics['max_stretch_mm']} mm from the grasp "
                        f"width (> {STRETCH_LIMIT_M * 1000:.0f} mm)")
    if monitor.max_tilt > TILT_LIMIT_DEG:
        failures.append(f"dumbbell tilted {metrics['max_tilt_deg']} deg (> {TILT_LIMIT_DEG})")
    if abs(z - goal[2]) > HEIGHT_TOLERANCE_M:
        failures.append(f"dumbbell at {z:.3f} m, goal {goal[2]:.3f} m "
                        f"(> {HEIGHT_TOLERANCE_M * 100:.0f} cm off)")
    if len(waits) < len(SEGMENTS):
        failures.append(f"only {len(waits)} of {len(SEGMENTS)} synchronisation points "
                        "passed by both arms")
    elif not any(cycles > 0 for point in waits.values() for cycles in point.values()):
        failures.append("no arm waited for the other at any synchronisation point: the arms "
                        "ran in step by themselves, so the run does not exercise the "
                        "synchronisation")
    return verdict(SCENARIO, outcome, metrics, failures)
