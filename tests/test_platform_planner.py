"""Collision-free paths on the inflated grid: every segment keeps the footprint plus margin off
every obstacle (checked with closed-form distances written here), blocked goals are reported."""

import math

import numpy as np
import pytest

from mcaframe.modules.platform.obstacle_map import ObstacleMap
from mcaframe.modules.platform.path_planner import GridPlanner, PlanStatus

FOOTPRINT = 0.4


def box_distance(x, y, cx, cy, hx, hy):
    dx = max(abs(x - cx) - hx, 0.0)
    dy = max(abs(y - cy) - hy, 0.0)
    return math.hypot(dx, dy)


def clearance(x, y):
    """Distance from (x, y) to the obstacles of `world()`, by hand."""
    return min(
        box_distance(x, y, 0.0, -0.5, 0.2, 2.0),  # wall piece from y = -2.5 to 1.5
        math.hypot(x - 2.0, y - 1.0) - 0.4,
        x + 4.0, 4.0 - x, y + 3.0, 3.0 - y,  # map bounds
    )


def world():
    return (ObstacleMap((-4.0, -3.0, 4.0, 3.0))
            .add_box(0.0, -0.5, 0.4, 4.0)
            .add_circle(2.0, 1.0, 0.4))


def sampled(path, step=0.01):
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(2, int(np.linalg.norm(b - a) / step) + 1)
        for s in np.linspace(0.0, 1.0, n):
            yield a + s * (b - a)


@pytest.fixture(scope="module")
def planner():
    return GridPlanner(world(), FOOTPRINT, margin=0.08)


def test_path_around_the_wall_keeps_the_footprint_clear(planner):
    result = planner.plan((-2.0, -1.0), (2.5, -1.0))
    assert result.status == PlanStatus.FOUND
    path = result.waypoints
    np.testing.assert_allclose(path[0], [-2.0, -1.0])
    np.testing.assert_allclose(path[-1], [2.5, -1.0])
    worst = min(clearance(*p) for p in sampled(path))
    assert worst > FOOTPRINT + 0.08
    # it had to go round the top of the wall (the bottom gap is 0.5 m: too narrow)
    assert max(p[1] for p in path) > 1.5
    assert result.length < 9.0


def test_straight_line_when_nothing_is_in_the_way(planner):
    result = planner.plan((-3.0, 2.0), (-1.0, 2.0))
    assert result.status == PlanStatus.FOUND
    assert len(result.waypoints) == 2


def test_goal_inside_an_obstacle_is_reported(planner):
    result = planner.plan((-2.0, -1.0), (2.0, 1.2))
    assert result.status == PlanStatus.NO_PATH
    assert "goal" in result.reason


def test_goal_enclosed_by_obstacles_is_reported():
    m = ObstacleMap((-3.0, -3.0, 3.0, 3.0))
    for cx, cy, lx, ly in ((1.5, 0.0, 0.2, 3.2), (-1.5, 0.0, 0.2, 3.2),
                           (0.0, 1.5, 3.2, 0.2), (0.0, -1.5, 3.2, 0.2)):
        m.add_box(cx, cy, lx, ly)
    result = GridPlanner(m, FOOTPRINT).plan((-2.5, -2.5), (0.0, 0.0))
    assert result.status == PlanStatus.NO_PATH


def test_search_runs_in_bounded_slices(planner):
    search = planner.search((-2.0, -1.0), (2.5, -1.0))
    slices = 0
    while (result := search.advance(50)).status == PlanStatus.RUNNING:
        slices += 1
        assert slices < 1000
    assert slices > 1
    assert result.status == PlanStatus.FOUND


def test_navigator_declares_a_stop_as_its_gated_off_outputs():
    from mcaframe.modules.platform.navigator import Navigator

    assert Navigator.safe_controller_outputs == {"cmd_v": 0.0, "cmd_omega": 0.0}
