"""Dual-arm dumbbell lift (seed paper, Section 5): an object-level controller for the centre of
a lightweight dumbbell lifted by both arms, synchronised by the coordination net.

The object trajectory (`DumbbellPlan`) is a chain of segments for the dumbbell's centre:
approach the handles from above, close both grippers on them, lift, raise to the goal height.
Each arm's hand trajectory is derived from it (centre plus half the grasp width along the bar)
by a `HandFromObject` follower that advances its own progress only while the net keeps its arm
active. The end of each segment is a synchronisation point: the follower reports it, the net
gates that arm back to ready, and starts the next segment for both arms together once both
have arrived (nets/dual_arm.py), so neither arm can run ahead.

Verdict (issue 9): hand-to-hand distance within 5 mm of the grasp width throughout the lift;
dumbbell tilt <= 2 deg; goal height reached within 1 cm; every synchronisation point reached by
both arms within two cycles of each other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mcaframe import Group, Module, Parameter
from mcaframe.coordination import CoordinationModule
from mcaframe.groups.armar import TASK_GROUPS, build_robot
from mcaframe.groups.scenario_common import compile_group, run_scenario, verdict
from mcaframe.groups.scenario_tasks import Trigger
from mcaframe.modules.motion.min_jerk import MinJerkSegment
from mcaframe.modules.world import Dumbbell, dumbbell_scene, scene_map
from mcaframe.nets import load_net
from mcaframe.nets.dual_arm import SEGMENTS
from mcaframe.petri.pnml import write_pnml

SCENARIO = "dual-arm"
DEFAULT_DURATION_S = 40.0
SIDES = ("left", "right")
STRETCH_LIMIT_M = 0.005
TILT_LIMIT_DEG = 2.0
HEIGHT_TOLERANCE_M = 0.01
SYNC_SPREAD_CYCLES = 2
REACHED, UNREACHABLE = 3, -1  # HandStatus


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

    While both hands carry the dumbbell this is the object-level controller's share for one
    hand: the hand's place on the desired object pose, plus a correction of the measured object
    centre (midpoint of both measured hands) towards the desired centre, plus half the
    correction of the measured bar (vector between the hands) towards the bar at the
    grasp and level along the world y axis (which corrects stretch and tilt together). Both
    followers compute the same corrections from the same measurements, so the object, not each
    hand, is what is controlled.

    Runs in a group gated by the same net flag as the arm's task group, so its progress along a
    segment stops whenever the net holds the arm at a synchronisation point.
    """

    close_time = Parameter(0.4, range=(0.0, 5.0), doc="time the gripper takes to close (s)")
    sync_tolerance = Parameter(0.005, range=(1e-4, 0.1),
                               doc="hand within this distance of the segment end counts (m)")
    centre_gain = Parameter(0.5, range=(0.0, 0.95),
                            doc="share of the object-centre error corrected each cycle")
    width_gain = Parameter(0.5, range=(0.0, 0.95),
                           doc="share of the bar's error (length and level) corrected each cycle")

    def __init__(self, name: str, side: str, plan: DumbbellPlan, **parameters):
        self.side = side
        self.plan = plan
        prefix = f"{side}_arm_target_"
        outputs = tuple(prefix + a for a in ("x", "y", "z", "orient", "mode"))
        super().__init__(
            name,
            sensor_inputs=tuple(f"m_seg_{s}" for s in SEGMENTS) + (
                "status", "hand_x", "hand_y", "hand_z", "other_x", "other_y", "other_z"),
            controller_outputs=outputs + ("sync", "grip", "progress", "segment"),
            **parameters)
        self.reset()

    def reset(self) -> None:
        self.segment = -1
        self.elapsed = 0.0
        self.gripped = 0.0
        self.closing = 0.0
        self.issued = 0.0
        self.grasp_width: float | None = None
        self.motion: MinJerkSegment | None = None

    def control(self) -> None:
        si, co = self.si, self.co
        k = next((i for i in range(len(SEGMENTS)) if si[i] > 0.5), -1)
        if k != self.segment:
            self.segment = k
            self.elapsed = 0.0
            self.closing = 0.0
            self.issued = self.time.now
            seg = self.plan.segments[k] if k >= 0 else None
            self.motion = MinJerkSegment(seg.start, seg.end, seg.duration) \
                if seg is not None and seg.kind == "track" else None
            co[self.CO.sync] = 0.0
        if k < 0:
            return
        seg = self.plan.segments[k]
        self.elapsed += self.time.dt
        n = len(SEGMENTS)
        status = si[n]
        hand = (si[n + 1], si[n + 2], si[n + 3])
        other = (si[n + 4], si[n + 5], si[n + 6])
        if seg.kind == "move":
            target = self.plan.hand(self.side, seg.end)
            mode = 1.0
            fresh = self.time.now - self.issued > 2.5 * self.time.period
            arrived = fresh and status == REACHED
            progress = 1.0 if arrived else 0.0
        else:
            t = min(self.elapsed, seg.duration)
            centre, _, _ = self.motion.sample(t)
            target = self._object_control(centre, hand, other)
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
        if self.grasp_width is None:
            self.grasp_width = math.sqrt(sum(v * v for v in span))
        sign = 1.0 if self.side == "left" else -1.0
        wanted_span = [0.0, sign * self.grasp_width, 0.0]  # the bar level, along the world y
        measured = [(h + o) / 2.0 for h, o in zip(hand, other, strict=True)]
        place = self.plan.hand(self.side, centre)
        return [p + self.centre_gain * (c - m) + self.width_gain * 0.5 * (w - v)
                for p, c, m, w, v in zip(place, centre, measured, wanted_span, span, strict=True)]


class LiftMonitor(Module):
    """Measures the lift while the dumbbell is carried: worst stretch and tilt, final height."""

    sensor_inputs = ("lifted", "dropped", "stretch", "tilt_deg", "z")

    def __init__(self, name: str, **parameters):
        super().__init__(name, sensor_outputs=("max_stretch", "max_tilt_deg", "lifted_for"),
                         **parameters)
        self.reset()

    def reset(self) -> None:
        self.max_stretch = 0.0
        self.max_tilt = 0.0
        self.lifted_for = 0.0

    def sense(self) -> None:
        lifted, _, stretch, tilt, _ = self.si
        if lifted > 0.5:
            self.max_stretch = max(self.max_stretch, abs(float(stretch)))
            self.max_tilt = max(self.max_tilt, float(tilt))
            self.lifted_for += self.time.dt
        self.so[:] = (self.max_stretch, self.max_tilt, self.lifted_for)


def build(seed: int = 1, *, slow_right: float | None = None,
          driver_options: dict | None = None):
    """The scenario group and its parts. `slow_right` (m/s) caps the right hand's speed, so
    the left arm has to wait for it at every synchronisation point."""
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
    net = load_net("dual_arm")
    coordination = root.add(CoordinationModule("coordination", net))
    start = root.add(Trigger("planner", "go", delay=0.2))
    root.cross_edge(start, "co", coordination, "si", {"go": "go"})
    followers = {}
    for side in SIDES:
        group = root.add(Group(f"{side}_object", doc=f"{side} hand trajectory from the object's"))
        follower = group.add(HandFromObject("follower", side, plan))
        group.export("si", follower)
        group.export("co", follower)
        followers[side] = follower
        arm = f"{side}_arm"
        root.sensor_edge(coordination, group, {f"m_seg_{s}": f"m_seg_{s}" for s in SEGMENTS})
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
        hand.set_parameter("v_max", 0.4)
        hand.set_parameter("track_iterations", 2)
    if slow_right is not None:
        robot.find("right_arm/task/hand").set_parameter("v_max", slow_right)
    root.sensor_edge(dumbbell, monitor, {e: e for e in LiftMonitor.sensor_inputs})
    return root, {"robot": robot, "dumbbell": dumbbell, "plan": plan, "monitor": monitor,
                  "coordination": coordination, "followers": followers, "net": net}


def build_group() -> Group:
    """The scenario's group alone (a factory for `mcaframe replay FILE TARGET`)."""
    return build()[0]


def run(sim: bool = True, record: str | None = None, duration: float | None = None,
        seed: int = 1, quiet: bool = False, *, slow_right: float | None = None) -> dict:
    """Run the dual-arm lift and return its verdict."""
    options = None  # the boards step in lock with the bus on either clock
    root, parts = build(seed, slow_right=slow_right, driver_options=options)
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
        config={"scenario": SCENARIO, "seed": seed}, net_pnml=write_pnml(parts["net"]))
    return _judge(outcome, parts, period=plan.partitions["main"].time.period)


def _judge(outcome, parts, *, period: float) -> dict:
    dumbbell, monitor, goal = parts["dumbbell"], parts["monitor"], parts["plan"].goal
    z = float(dumbbell.so[dumbbell.SO.z])
    lifted = bool(dumbbell.so[dumbbell.SO.lifted] > 0.5)
    spreads, waits = [], {}
    syncs = {side: [f.t for f in outcome.firings if f.transition == f"{side}_sync"]
             for side in SIDES}
    for k, segment in enumerate(SEGMENTS):
        if k < len(syncs["left"]) and k < len(syncs["right"]):
            gap = abs(syncs["left"][k] - syncs["right"][k])
            spreads.append(round(gap / period))
            waits[segment] = {"first": "left" if syncs["left"][k] <= syncs["right"][k]
                              else "right", "cycles": round(gap / period)}
    metrics = {
        "max_stretch_mm": round(monitor.max_stretch * 1000.0, 3),
        "max_tilt_deg": round(monitor.max_tilt, 3),
        "height_error_m": round(abs(z - goal[2]), 4),
        "final_height_m": round(z, 4),
        "grasp_width_m": round(float(dumbbell.so[dumbbell.SO.grasp_width]), 4),
        "lifted": lifted,
        "dropped": bool(dumbbell.so[dumbbell.SO.dropped] > 0.5),
        "sync_points": len(spreads),
        "sync_spread_cycles": spreads,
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
    if len(spreads) < len(SEGMENTS):
        failures.append(f"only {len(spreads)} of {len(SEGMENTS)} synchronisation points "
                        "reached by both arms")
    elif max(spreads) > SYNC_SPREAD_CYCLES:
        failures.append(f"arms reached synchronisation points up to {max(spreads)} cycles "
                        f"apart (> {SYNC_SPREAD_CYCLES})")
    return verdict(SCENARIO, outcome, metrics, failures)
