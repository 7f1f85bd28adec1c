"""The world's true shapes while running: the lasers see a person walk and an obstacle put
down, and the clearance referee measures against the same shapes (values by hand)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mcaframe.modules.platform.laser_scanner import LaserScanner
from mcaframe.modules.world import (
    Box,
    Circle,
    MovingShapes,
    ObstacleField,
    Scene,
    WorldError,
    WorldShapes,
)

TABLE = Box("table", x=2.0, y=0.0, z=0.375, half_x=0.4, half_y=0.6, half_z=0.375)
SCENE = Scene(TABLE, (Circle("pillar", 0.0, 1.5, 0.25),), bounds=(-2, -2, 4, 2),
              place_target=(2.0, 0.0))


def _tick(module) -> None:
    module.time.dt = 0.01
    module.sense()


def test_lasers_see_the_person_where_the_person_is():
    world = WorldShapes(SCENE, movers={"person": 0.25})
    movers = MovingShapes("world", world, movers=("person",))
    scanner = LaserScanner(world.laser_map, (0.0, 0.0, 0.0), beams=3)  # right, ahead, left
    # before any position arrives the person is out of the room: the table face at x = 1.6
    assert scanner.scan(0.0, 0.0, 0.0)[1] == pytest.approx(1.6)
    movers.si[:] = (1.0, 0.0, 0.25)
    _tick(movers)
    assert scanner.scan(0.0, 0.0, 0.0)[1] == pytest.approx(0.75)  # the person's front
    version = world.laser_map.version
    _tick(movers)  # standing still: the world does not change
    assert world.laser_map.version == version
    movers.si[:] = (0.0, -1.0, 0.25)  # walked round to the robot's right
    _tick(movers)
    ranges = scanner.scan(0.0, 0.0, 0.0)
    assert ranges[0] == pytest.approx(0.75) and ranges[1] == pytest.approx(1.6)


def test_a_placed_obstacle_is_seen_and_refereed_until_reset():
    world = WorldShapes(SCENE, movers={"person": 0.25})
    field = ObstacleField("field", world, movers=("person",), footprint_radius=0.4)
    scanner = LaserScanner(world.laser_map, (0.0, 0.0, 0.0), beams=3)
    crate = Box("crate", x=1.0, y=0.0, z=0.2, half_x=0.2, half_y=0.2, half_z=0.2)
    world.place(crate, at=3.0)
    assert scanner.scan(0.0, 0.0, 0.0)[1] == pytest.approx(0.8)  # the crate's face
    field.si[:] = (0.2, 0.0, 5.0, 5.0, 0.25)
    _tick(field)
    assert field.so[field.SO.clearance] == pytest.approx(0.6 - 0.4)
    assert field.minimum_to == "crate"
    field.si[0] = 0.5  # 0.3 m from the crate's face: the footprint overlaps it
    _tick(field)
    assert field.so[field.SO.collision] == 1.0
    assert field.so[field.SO.min_clearance] == pytest.approx(-0.1)
    assert world.placed == [(3.0, crate)]
    world.reset()
    assert world.placed == []
    assert scanner.scan(0.0, 0.0, 0.0)[1] == pytest.approx(1.6)


def test_world_shapes_refuse_unknown_movers_and_shapes():
    world = WorldShapes(SCENE, movers={"person": 0.25})
    with pytest.raises(WorldError, match="no mover 'dog'"):
        world.move("dog", 0.0, 0.0, 0.3)
    with pytest.raises(WorldError, match="cannot place"):
        world.place("a crate", at=0.0)
    with pytest.raises(WorldError, match="radius"):
        WorldShapes(SCENE, movers={"ghost": 0.0})


def test_clearance_with_a_scene_alone_is_unchanged():
    field = ObstacleField("field", SCENE, movers=())
    field.si[:] = (1.0, 0.0)
    _tick(field)
    assert field.so[0] == pytest.approx(0.6 - 0.4)
    assert field.minimum_to == "table"
    assert np.isfinite(field.minimum) and math.isclose(field.minimum, 0.2)
