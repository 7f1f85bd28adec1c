"""The static world: floor plan, table and obstacles, as immutable geometry.

Everything here is plain data so that the platform's path planner, the clearance monitor and the
placing check all reason about the same shapes (a planner and a referee that disagree about
where the table is would make a collision-free claim meaningless). World frame: x forward from
the robot's start pose, y to its left, z up, metres; the robot starts at the origin facing +x.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .errors import WorldError

WALL_THICKNESS = 0.1  # walls stand just inside the bounds (as the platform's map builds them)


@dataclass(frozen=True)
class Circle:
    """A round obstacle's footprint (a pillar, a bin, a standing person)."""

    name: str
    x: float
    y: float
    radius: float
    height: float = 1.0

    def distance(self, x: float, y: float) -> float:
        """Distance from the point to the footprint's edge (negative inside)."""
        return math.hypot(x - self.x, y - self.y) - self.radius


@dataclass(frozen=True)
class Box:
    """An axis-aligned box: centre, half extents; its footprint is a rectangle."""

    name: str
    x: float
    y: float
    z: float
    half_x: float
    half_y: float
    half_z: float

    @property
    def top(self) -> float:
        return self.z + self.half_z

    def distance(self, x: float, y: float) -> float:
        """Distance from the point to the footprint rectangle (negative inside)."""
        dx = abs(x - self.x) - self.half_x
        dy = abs(y - self.y) - self.half_y
        outside = math.hypot(max(dx, 0.0), max(dy, 0.0))
        return outside if outside > 0.0 else max(dx, dy)

    def contains_xy(self, x: float, y: float, margin: float = 0.0) -> bool:
        return abs(x - self.x) <= self.half_x - margin and abs(y - self.y) <= self.half_y - margin


@dataclass(frozen=True)
class Scene:
    """Floor plan of one scenario: the table, static obstacles, the room's bounds."""

    table: Box
    obstacles: tuple[Circle | Box, ...] = ()
    bounds: tuple[float, float, float, float] = (-2.0, -3.0, 5.0, 4.0)  # xmin, ymin, xmax, ymax
    place_target: tuple[float, float] = (0.0, 0.0)
    doc: str = ""
    extras: dict = field(default_factory=dict)

    def __post_init__(self):
        if not self.table.contains_xy(*self.place_target, margin=0.05):
            raise WorldError(
                f"scene: place target {self.place_target} is not on the table "
                f"'{self.table.name}' (centre {self.table.x}, {self.table.y}, half extents "
                f"{self.table.half_x}, {self.table.half_y})")

    @property
    def footprints(self) -> tuple[Circle | Box, ...]:
        """Every shape the platform must not touch: the table and the obstacles."""
        return (self.table, *self.obstacles)

    def clearance(self, x: float, y: float, radius: float) -> tuple[float, str]:
        """Smallest gap between a round footprint at (x, y) and any shape or wall, and its name."""
        best, name = math.inf, ""
        for shape in self.footprints:
            gap = shape.distance(x, y) - radius
            if gap < best:
                best, name = gap, shape.name
        xmin, ymin, xmax, ymax = self.bounds
        wall = min(x - xmin, xmax - x, y - ymin, ymax - y) - WALL_THICKNESS - radius
        if wall < best:
            best, name = wall, "wall"
        return best, name


def fetch_scene() -> Scene:
    """Fetch-and-place: a person hands over a bottle near the start, the table is across the
    room behind two obstacles, so the drive has to go around them."""
    table = Box("table", x=3.0, y=2.0, z=0.45, half_x=0.4, half_y=0.6, half_z=0.45)
    obstacles = (
        Circle("pillar", x=1.3, y=1.0, radius=0.25, height=2.5),
        Circle("plant", x=2.3, y=0.5, radius=0.2, height=1.2),
    )
    return Scene(table, obstacles, place_target=(2.68, 1.8),
                 doc="fetch the bottle from the person, place it on the table")


def dumbbell_scene() -> Scene:
    """Dual-arm lifting: the dumbbell lies on a low stand in front of the robot."""
    stand = Box("stand", x=0.5, y=0.0, z=0.4, half_x=0.15, half_y=0.3, half_z=0.4)
    return Scene(stand, (), place_target=(0.5, 0.0), doc="lift the dumbbell with both arms")


def open_scene() -> Scene:
    """Person tracking: a room with a side table and a tall room divider to the robot's left,
    behind which a person can walk out of the cameras' sight."""
    table = Box("side_table", x=2.5, y=-2.0, z=0.375, half_x=0.3, half_y=0.3, half_z=0.375)
    divider = Box("divider", x=0.25, y=2.3, z=1.1, half_x=1.75, half_y=0.1, half_z=1.1)
    return Scene(table, (divider,), bounds=(-5.0, -5.0, 5.0, 5.0), place_target=(2.5, -2.0),
                 doc="follow the person with head, arms and platform")
