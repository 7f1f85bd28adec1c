"""The bottle a person hands over, as a Module on top of the grasp model.

Inputs are the person's right hand (where the bottle is while the person holds it), the robot's
tool centre point and its gripper command; outputs are the bottle's pose, who holds it, and the
load the robot's wrist force/torque sensor would measure (its weight while held), which is how
the robot can tell a real grasp from a gripper that closed on air.
"""

from __future__ import annotations

from typing import Any

from mcaframe.log.scene_messages import Entity

from .grasp import GRAVITY
from .graspable_module import GraspableModule
from .scene import Box
from .scene_view import ScenePublication, cylinder, label, rounded

BOTTLE_RADIUS = 0.035  # m, as drawn
HOLDER_COLORS = {"person": (0.2, 0.5, 0.95, 0.9), "robot": (0.15, 0.8, 0.3, 0.9),
                 "support": (0.2, 0.5, 0.95, 0.9), "floor": (0.9, 0.2, 0.15, 0.9)}


class BottleScene:
    """The bottle on `/<path>/scene` (a mixin for a bottle module whose first three sensor
    outputs are x, y, z and whose `object` is its grasp model): where it is, coloured by who
    holds it (green in the robot's hand, red on the floor)."""

    name: str
    so: Any
    object: Any

    def record_side_topics(self, recorder) -> ScenePublication:
        return ScenePublication(self, recorder, self._drawn_state, self._entities)

    def _drawn_state(self) -> tuple:
        return rounded(self.so[0:3]), self.object.holder

    def _entities(self):
        x, y, z = (float(v) for v in self.so[0:3])
        obj = self.object
        color = HOLDER_COLORS.get(obj.holder, HOLDER_COLORS["support"])
        return [Entity(self.name, "map", (
            cylinder(x, y, z, BOTTLE_RADIUS, 2 * obj.half_height, color),
            label(x, y, z + obj.half_height + 0.08, self.name)),
            {"holder": obj.holder})]


class Bottle(BottleScene, GraspableModule):
    """A bottle held by a person until the robot's gripper captures it; released on a table."""

    sensor_inputs = ("person_x", "person_y", "person_z", "tcp_x", "tcp_y", "tcp_z", "grip")
    sensor_outputs = ("x", "y", "z", "held_by_person", "held_by_robot", "on_support",
                      "on_floor", "wrist_load", "mass_held", "tcp_distance", "attempts",
                      "failed_attempts")

    def __init__(self, name: str, supports: tuple[Box, ...], **options):
        super().__init__(name, supports, **options)
        self._grip = False
        self._slipped = 0

    @property
    def slipped(self) -> int:
        """How many of the injected slips have happened so far."""
        return self._slipped

    def reset(self) -> None:
        self.object.reset()
        self._grip = False
        self._slipped = 0

    def sense(self) -> None:
        si = self.si
        obj = self.object
        tcp = (float(si[3]), float(si[4]), float(si[5]))
        grip = bool(si[6] > 0.5)
        if obj.holder == "person":
            obj.position = [float(si[0]), float(si[1]), float(si[2])]
        if grip and not self._grip:
            slip = self._slipped < self.slips
            if obj.holder != "robot" and not obj.try_grasp(tcp, self.capture_radius, slip) \
                    and slip:
                self._slipped += 1
        elif not grip and self._grip and obj.holder == "robot":
            obj.release(self.supports, self.drop_tolerance)
        self._grip = grip
        if obj.holder == "robot":
            obj.follow(tcp)
        x, y, z = obj.position
        distance = ((tcp[0] - x) ** 2 + (tcp[1] - y) ** 2 + (tcp[2] - z) ** 2) ** 0.5
        self.so[:] = (x, y, z, obj.holder == "person", obj.holder == "robot",
                      obj.holder == "support", obj.holder == "floor",
                      self.mass * GRAVITY if obj.holder == "robot" else 0.0,
                      self.mass if obj.holder == "robot" else 0.0, distance,
                      obj.attempts, obj.failed_attempts)
