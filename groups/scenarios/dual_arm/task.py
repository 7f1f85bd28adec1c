"""The dual-arm task program: the dumbbell's trajectory (`DumbbellPlan`) and the object-level
controller's share for each hand (`HandFromObject`), which reports the synchronisation points
the coordination net waits for."""

from __future__ import annotations

import math
from dataclasses import dataclass

from mcaframe import Module, Parameter
from mcaframe.modules.motion.min_jerk import MinJerkSegment
from mcaframe.nets.dual_arm import SEGMENTS

SIDES = ("left", "right")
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
