"""A bar held by both hands, one hand's share: approach its handle, grasp it, carry the bar.

The bar (the dual-arm experiment's dumbbell) lies along the world y axis; each hand holds the
handle on its own side, half the bar's width from the centre. Each arm's task interface runs
its share of one object trajectory, and the task net's synchronisation points start both
shares together, so neither hand runs ahead:

- approach: the hand moves above its handle (point-to-point);
- grasp: the hand moves down onto the handle and closes the gripper; done once it has closed;
- carry: the bar's centre follows a minimum-jerk motion to the target in `duration`, and the
  hand tracks its place on it cycle by cycle.

While both grippers are closed with the hands a bar's width apart, carry is the object-level
controller's share for one hand: its place on the desired centre, plus a correction of the
measured centre (midpoint of both hands) towards the desired one, plus half the correction of
the measured bar (the vector between the hands) towards the bar at its grasp width and level
along y, which corrects stretch and tilt together. Both hands compute the same corrections
from the same measurements, so the object, not each hand, is controlled. Until then (the other
hand not there yet, which the synchronisation points rule out) the hand follows its share of
the trajectory uncorrected: there is no bar between the hands to control.
"""

from __future__ import annotations

import math

from mcaframe import Parameter
from mcaframe.modules.motion.min_jerk import MinJerkSegment

REACHED = 3  # HandStatus
MOVE, TRACK = 1.0, 2.0  # HandController target modes
BAR_ACTIONS = ("approach_bar", "grasp_bar", "carry_bar")
OTHER_HAND = ("other_hand_x", "other_hand_y", "other_hand_z", "other_grip")
"""The interface's inputs from the other arm: its hand position and its gripper command."""


class BarParameters:
    """The bar skill's parameters, for the interface that runs it (a Parameter mixin)."""

    carry_tolerance = Parameter(0.005, range=(1e-4, 0.1),
                                doc="carry is done with the hand this close to its end (m)")
    centre_gain = Parameter(0.5, range=(0.0, 0.95),
                            doc="share of the bar-centre error corrected each cycle")
    width_gain = Parameter(0.5, range=(0.0, 0.95),
                           doc="share of the bar's error (length and level) corrected each cycle")
    bar_tolerance = Parameter(0.03, range=(0.001, 0.2),
                              doc="both grippers closed with the hands this close to the bar's "
                                  "width apart count as holding the bar (m)")


class BarSkill:
    """One hand's share of a two-handed bar (see the module docstring). ``skills`` is the
    interface's `HandSkills` (its target, grip and hand position); ``side`` is "left" or
    "right"; the interface has the OTHER_HAND sensor inputs."""

    def __init__(self, module, skills, side: str):
        self.module = module
        self.skills = skills
        self.sign = 1.0 if side == "left" else -1.0
        self._other = [module.SI[n] for n in OTHER_HAND]
        self.reset()

    def reset(self) -> None:
        self.action = ""
        self.width = 0.0
        self.end: list[float] = [0.0, 0.0, 0.0]
        self.started = 0.0
        self.closing = 0.0
        self.grasp_width: float | None = None
        self.motion: MinJerkSegment | None = None

    def handle(self, centre, width: float) -> list[float]:
        """This hand's grasp point for the bar centre ``centre``."""
        return [centre[0], centre[1] + self.sign * 0.5 * width, centre[2]]

    def begin(self, action: str, parameters: dict, centre) -> None:
        """Start ``action``; ``centre`` is the bar's centre where it lies (approach, grasp)."""
        skills = self.skills
        self.action = action
        self.width = float(parameters["width"])
        self.started = self.module.time.now
        skills.go(action)
        if action == "approach_bar":
            above = [centre[0], centre[1], centre[2] + float(parameters["clearance"])]
            skills.reach(self.handle(above, self.width))
        elif action == "grasp_bar":
            self.closing = 0.0
            self.grasp_width = None
            skills.reach(self.handle(centre, self.width))
        else:
            start = self.measured_centre() if self.holding() else self.own_centre()
            self.end = [float(v) for v in parameters["target"][:3]]
            self.motion = MinJerkSegment(start, self.end, float(parameters["duration"]))

    def control(self) -> tuple[bool, float]:
        """One cycle: (done, target mode)."""
        skills, m = self.skills, self.module
        if self.action == "approach_bar":
            return skills.reached(), MOVE
        if self.action == "grasp_bar":
            if skills.reached() or self.closing > 0.0:
                skills.grip = 1.0
                self.closing += m.time.dt
            return self.closing >= m.close_time, MOVE
        assert self.motion is not None
        duration = self.motion.duration
        t = min(m.time.now - self.started + m.time.dt, duration)
        centre, _, _ = self.motion.sample(t)
        hand = skills.hand()
        skills.reach(self._object_control(centre, hand) if self.holding()
                     else self.handle(centre, self.width))
        final = self.handle(self.end, self.width)
        return t >= duration and math.dist(hand, final) <= m.carry_tolerance, TRACK

    def holding(self) -> bool:
        return self.skills.grip > 0.5 and self._in(3) > 0.5

    def own_centre(self) -> list[float]:
        """The bar's centre as this hand alone places it (half the width from the hand)."""
        x, y, z = self.skills.hand()
        return [x, y - self.sign * 0.5 * self.width, z]

    def measured_centre(self) -> list[float]:
        other = self.other_hand()
        return [(h + o) / 2.0 for h, o in zip(self.skills.hand(), other, strict=True)]

    def other_hand(self) -> list[float]:
        return [self._in(0), self._in(1), self._in(2)]

    def _object_control(self, centre, hand) -> list[float]:
        m = self.module
        other = self.other_hand()
        span = [h - o for h, o in zip(hand, other, strict=True)]  # from the other hand to mine
        place = self.handle(centre, self.width)
        if self.grasp_width is None:
            length = math.sqrt(sum(v * v for v in span))
            if abs(length - self.width) > m.bar_tolerance:
                return place  # the hands are not a bar's width apart: no bar between them
            self.grasp_width = length
        wanted = [0.0, self.sign * self.grasp_width, 0.0]  # the bar level, along the world y
        measured = self.measured_centre()
        return [p + m.centre_gain * (c - x) + m.width_gain * 0.5 * (w - v)
                for p, c, x, w, v in zip(place, centre, measured, wanted, span, strict=True)]

    def _in(self, k: int) -> float:
        return float(self.module.si[self._other[k]])
