"""Grasp and contact model: who holds an object, where it is, what the wrist feels.

Deliberately kinematic (no physics engine): a closing gripper captures an object whose grasp
point is within `capture_radius` of the tool centre point, a captured object moves rigidly with
the hand, an opened gripper releases it onto whatever supports it (a table top under it within
`drop_tolerance`, else the floor). That is enough to make a grasp succeed or fail for geometric
reasons the coordination net must notice, and to measure where an object was put down.
"""

from __future__ import annotations

import math

from .errors import WorldError
from .scene import Box

GRAVITY = 9.81

HOLDERS = ("person", "robot", "support", "floor")


class GraspableObject:
    """State of one rigid object with one grasp point (its centre)."""

    def __init__(self, name: str, position: tuple[float, float, float], *, mass: float,
                 half_height: float, holder: str = "support"):
        if holder not in HOLDERS:
            raise WorldError(f"object '{name}': holder {holder!r} is not one of {HOLDERS}")
        self.name = name
        self.mass = mass
        self.half_height = half_height
        self.initial = (tuple(float(v) for v in position), holder)
        self.reset()

    def reset(self) -> None:
        position, holder = self.initial
        self.position = list(position)
        self.holder = holder
        self.offset = (0.0, 0.0, 0.0)
        self.attempts = 0
        self.failed_attempts = 0
        self.released_at: tuple[float, float, float] | None = None

    @property
    def bottom(self) -> tuple[float, float, float]:
        x, y, z = self.position
        return (x, y, z - self.half_height)

    def try_grasp(self, tcp: tuple[float, float, float], capture_radius: float,
                  slip: bool) -> bool:
        """A closing gripper at `tcp`: captures the object if close enough (and no slip)."""
        self.attempts += 1
        distance = math.dist(tcp, self.position)
        if distance > capture_radius or slip or self.holder == "robot":
            self.failed_attempts += 1
            return False
        self.holder = "robot"
        self.offset = tuple(p - t for p, t in zip(self.position, tcp, strict=True))
        return True

    def follow(self, tcp: tuple[float, float, float]) -> None:
        self.position = [t + o for t, o in zip(tcp, self.offset, strict=True)]

    def release(self, supports: tuple[Box, ...], drop_tolerance: float) -> str:
        """The gripper opens: the object lands on a support below it, or on the floor."""
        x, y, z = self.position
        bottom = z - self.half_height
        for support in supports:
            gap = bottom - support.top
            if support.contains_xy(x, y) and -drop_tolerance <= gap <= drop_tolerance:
                self.position = [x, y, support.top + self.half_height]
                self.holder = "support"
                self.released_at = tuple(self.position)
                return self.holder
        self.position = [x, y, self.half_height]
        self.holder = "floor"
        self.released_at = tuple(self.position)
        return self.holder

    @property
    def weight(self) -> float:
        return self.mass * GRAVITY
