"""The scene as the platform's obstacle map: the planner and the lasers see the same shapes
the clearance referee measures against."""

from __future__ import annotations

from mcaframe.modules.platform.obstacle_map import ObstacleMap

from .scene import WALL_THICKNESS, Box, Circle, Scene


def scene_map(scene: Scene, *, walls: bool = True) -> ObstacleMap:
    """An ObstacleMap with the scene's table, obstacles and (optionally) its walls."""
    result = ObstacleMap(scene.bounds)
    for shape in scene.footprints:
        if isinstance(shape, Circle):
            result.add_circle(shape.x, shape.y, shape.radius)
        elif isinstance(shape, Box):
            result.add_box(shape.x, shape.y, 2.0 * shape.half_x, 2.0 * shape.half_y)
    if walls:
        result.add_walls(WALL_THICKNESS)
    return result
