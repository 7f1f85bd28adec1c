"""The referee of collision-free driving: the platform footprint's clearance to everything.

It measures against the world's true shapes (the scene's table and obstacles, obstacles placed
during the run when given a `WorldShapes`, and moving circles such as a standing person fed in
as inputs), not against the robot's map or laser scans, so "minimum clearance > 0" is a
statement about the world, not about the planner.
"""

from __future__ import annotations

import math

from mcaframe import Module, Parameter

from .scene import Scene
from .world_shapes import WorldShapes


class ObstacleField(Module):
    """Clearance of a round platform footprint to the scene's obstacles and moving circles."""

    footprint_radius = Parameter(0.40, range=(0.01, 3.0),
                                 doc="radius of a circle around the platform's footprint (m)")

    def __init__(self, name: str, scene: Scene | WorldShapes, movers: tuple[str, ...] = (),
                 **parameters):
        self.world = scene if isinstance(scene, WorldShapes) else None
        self.scene = scene.scene if self.world is not None else scene
        self.movers = tuple(movers)
        inputs = ("base_x", "base_y") + tuple(f"{m}_{a}" for m in self.movers
                                              for a in ("x", "y", "radius"))
        outputs = ("clearance", "min_clearance", "collision", "nearest")
        super().__init__(name, sensor_inputs=inputs, sensor_outputs=outputs, **parameters)
        self.names = tuple(s.name for s in self.scene.footprints) + ("wall",) + self.movers
        self.reset()

    def reset(self) -> None:
        self.minimum = math.inf
        self.minimum_to = ""  # the shape the minimum was measured to

    def sense(self) -> None:
        si = self.si
        x, y = float(si[0]), float(si[1])
        world = self.world if self.world is not None else self.scene
        gap, name = world.clearance(x, y, self.footprint_radius)
        for k, mover in enumerate(self.movers):
            mx, my, radius = si[2 + 3 * k: 5 + 3 * k]
            moving_gap = math.hypot(x - mx, y - my) - radius - self.footprint_radius
            if moving_gap < gap:
                gap, name = moving_gap, mover
        if gap < self.minimum:
            self.minimum, self.minimum_to = gap, name
        self.so[:] = (gap, self.minimum, 1.0 if gap <= 0.0 else 0.0, self._index(name))

    def _index(self, name: str) -> float:
        if name in self.names:
            return float(self.names.index(name))
        placed = [shape.name for _, shape in self.world.placed]
        return float(len(self.names) + placed.index(name))
