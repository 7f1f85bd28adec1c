"""A bottle either of two robot hands can take: from the person, from the other hand (a
hand-over), or from the table; released onto a support or the floor.

Like `Bottle` (same grasp model), but with a tool centre point and a gripper command per hand,
and the load each wrist feels. A hand that closes within the capture radius of the bottle
while the other hand holds it takes it over; opening the hand that no longer holds it changes
nothing.
"""

from __future__ import annotations

import math

from mcaframe import Parameter

from .bottle import BottleScene
from .grasp import GRAVITY
from .graspable_module import GraspableModule
from .scene import Box

HANDS = ("left", "right")


class TwoHandsBottle(BottleScene, GraspableModule):
    """A bottle held by a person until one of the robot's grippers captures it (drawn on
    `/<path>/scene` like `Bottle`)."""

    sensor_inputs = ("person_x", "person_y", "person_z") + tuple(
        f"{h}_{e}" for h in HANDS for e in ("tcp_x", "tcp_y", "tcp_z", "grip"))
    sensor_outputs = ("x", "y", "z", "held_by_person", "held_by_robot", "held_by_left",
                      "held_by_right", "on_support", "on_floor", "left_mass_held",
                      "right_mass_held", "attempts", "failed_attempts")

    slips = Parameter(0, range=(0, 100),
                      doc="this many first closures of the right gripper slip (fault injection)")

    def __init__(self, name: str, supports: tuple[Box, ...], **options):
        super().__init__(name, supports, **options)
        self.reset()

    def reset(self) -> None:
        self.object.reset()
        self.hand = ""  # which robot hand holds it
        self._grip = dict.fromkeys(HANDS, False)
        self.slipped = 0
        self.handovers = 0

    def sense(self) -> None:
        si, obj = self.si, self.object
        if obj.holder == "person":
            obj.position = [float(si[0]), float(si[1]), float(si[2])]
        for k, hand in enumerate(HANDS):
            base = 3 + 4 * k
            tcp = (float(si[base]), float(si[base + 1]), float(si[base + 2]))
            grip = bool(si[base + 3] > 0.5)
            if grip and not self._grip[hand]:
                self._close(hand, tcp)
            elif not grip and self._grip[hand] and self.hand == hand:
                obj.release(self.supports, self.drop_tolerance)
                self.hand = ""
            self._grip[hand] = grip
            if self.hand == hand:
                obj.follow(tcp)
        x, y, z = obj.position
        load = self.mass if obj.holder == "robot" else 0.0
        self.so[:] = (x, y, z, obj.holder == "person", obj.holder == "robot",
                      self.hand == "left", self.hand == "right", obj.holder == "support",
                      obj.holder == "floor", load if self.hand == "left" else 0.0,
                      load if self.hand == "right" else 0.0, obj.attempts,
                      obj.failed_attempts)

    def _close(self, hand: str, tcp: tuple[float, float, float]) -> None:
        obj = self.object
        if obj.holder == "robot":
            if self.hand == hand:
                return
            obj.attempts += 1  # a hand-over: the other hand holds it
            if math.dist(tcp, obj.position) > self.capture_radius:
                obj.failed_attempts += 1
                return
            obj.offset = tuple(p - t for p, t in zip(obj.position, tcp, strict=True))
            self.hand = hand
            self.handovers += 1
            return
        slip = hand == "right" and self.slipped < self.slips
        if obj.try_grasp(tcp, self.capture_radius, slip):
            self.hand = hand
        elif slip and math.dist(tcp, obj.position) <= self.capture_radius:
            self.slipped += 1

    @property
    def weight(self) -> float:
        return self.mass * GRAVITY
