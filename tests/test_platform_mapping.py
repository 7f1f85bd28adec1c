"""The platform's occupancy grid: the prior rasterised, returns entered and free space cleared
by the sensor model's own arithmetic, inflation and distance queries equal to brute force,
and a platform that meets an obstacle no map has, maps it and drives round it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mcaframe.groups.armar.platform import build_platform
from mcaframe.groups.armar.sim import SimulatedRun
from mcaframe.modules.platform.laser_scanner import LaserScanner
from mcaframe.modules.platform.navigator import NavStatus
from mcaframe.modules.platform.obstacle_map import MapError, ObstacleMap
from mcaframe.modules.platform.occupancy_grid import LogOdds, OccupancyGrid
from mcaframe.modules.platform.occupancy_mapper import OccupancyMapper
from mcaframe.modules.platform.path_planner import GridPlanner, PlanStatus

RES = 0.05
ALONG_X = (np.array([1.0]), np.array([0.0]))  # one beam looking along +x


def value(grid: OccupancyGrid, x: float, y: float) -> float:
    i, j = grid.cell((x, y))
    return float(grid.values[i, j])


def occupied(grid: OccupancyGrid, x: float, y: float) -> bool:
    i, j = grid.cell((x, y))
    return bool(grid.occupied[i, j])


def test_prior_obstacles_start_occupied_everything_else_free():
    prior = ObstacleMap((0.0, 0.0, 2.0, 1.0)).add_box(1.0, 0.5, 0.2, 0.2)  # x, y 0.9..1.1
    grid = OccupancyGrid(prior, RES)
    assert (grid.nx, grid.ny) == (41, 21)
    # centres 0.90, 0.95, ..., 1.10 in x and in y: 5 x 5 cells; 0.85 is 5 cm off the box
    assert grid.counts() == (25, 0, 0)
    assert occupied(grid, 0.9, 0.4) and not occupied(grid, 0.85, 0.5)
    assert value(grid, 1.0, 0.5) == LogOdds().prior_occupied
    assert value(grid, 0.5, 0.5) == LogOdds().prior_free


def test_a_return_enters_a_new_obstacle_after_two_scans():
    grid = OccupancyGrid(ObstacleMap((0.0, 0.0, 4.0, 2.0)), RES)
    lo = grid.log_odds
    version = grid.version
    grid.integrate((0.5, 1.0), *ALONG_X, np.array([2.0]), 8.0)  # a return at x = 2.5
    assert value(grid, 2.5, 1.0) == pytest.approx(lo.prior_free + lo.hit)
    assert not occupied(grid, 2.5, 1.0)  # -1.0 + 0.85: one return is not enough
    assert value(grid, 1.5, 1.0) == pytest.approx(lo.prior_free - lo.miss)
    assert value(grid, 2.45, 1.0) == lo.prior_free  # one cell short of the return: untouched
    assert grid.version == version
    assert grid.integrate((0.5, 1.0), *ALONG_X, np.array([2.0]), 8.0) == 1
    assert occupied(grid, 2.5, 1.0)  # -1.0 + 2 * 0.85 > 0
    assert grid.version == version + 1
    assert grid.counts() == (1, 1, 0)
    np.testing.assert_allclose(grid.occupied_since(version), [[2.5, 1.0]])
    assert len(grid.occupied_since(grid.version)) == 0
    for _ in range(10):  # free space saturates at the low clamp
        grid.integrate((0.5, 1.0), *ALONG_X, np.array([2.0]), 8.0)
    assert value(grid, 1.5, 1.0) == lo.low and value(grid, 2.5, 1.0) == lo.high


def test_a_prior_obstacle_that_is_gone_is_cleared_after_enough_scans():
    prior = ObstacleMap((0.0, 0.0, 4.0, 2.0)).add_box(2.0, 1.0, 0.1, 0.1)
    grid = OccupancyGrid(prior, RES)
    lo = grid.log_odds
    # the beam now passes the box's place and returns from x = 3.5
    needed = math.floor(lo.prior_occupied / lo.miss) + 1  # 3.5 - 0.4 n < 0 from n = 9
    for _ in range(needed - 1):
        grid.integrate((0.5, 1.0), *ALONG_X, np.array([3.0]), 8.0)
    assert occupied(grid, 2.0, 1.0)
    grid.integrate((0.5, 1.0), *ALONG_X, np.array([3.0]), 8.0)
    assert not occupied(grid, 2.0, 1.0)
    assert grid.counts()[2] >= 1  # a prior obstacle cell is seen to be gone


def test_no_return_beams_clear_to_the_map_edge_and_enter_no_obstacle():
    grid = OccupancyGrid(ObstacleMap((0.0, 0.0, 2.0, 1.0)), RES)
    grid.integrate((0.5, 0.5), *ALONG_X, np.array([8.0]), 8.0)
    # the last cell centre inside the map along the beam (2.0 is the edge itself)
    assert value(grid, 1.95, 0.5) == grid.log_odds.prior_free - grid.log_odds.miss
    assert grid.counts() == (0, 0, 0)
    grid.reset()
    assert value(grid, 1.95, 0.5) == grid.log_odds.prior_free


def _scanned_grid() -> OccupancyGrid:
    """A room whose prior lacks a pillar and still has a crate that is gone, after scans
    from a few poses (deterministic)."""
    prior = ObstacleMap((-2.0, -1.5, 2.0, 1.5)).add_walls(0.1).add_box(-1.0, 0.8, 0.3, 0.3)
    world = ObstacleMap((-2.0, -1.5, 2.0, 1.5)).add_walls(0.1).add_circle(0.9, -0.4, 0.25)
    grid = OccupancyGrid(prior, RES)
    grid.inflation(0.48)  # kept up to date from here on
    scanner = LaserScanner(world, (0.0, 0.0, 0.0), beams=91, fov=2 * math.pi * 90 / 91)
    for k in range(12):
        pose = (-0.8 + 0.1 * k, -0.3 + 0.05 * math.sin(k), 0.3 * k)
        origin, dx, dy = scanner.beams(*pose)
        grid.integrate(origin, dx, dy, scanner.scan(*pose), scanner.max_range)
    return grid


def test_inflation_and_distances_equal_brute_force_after_updates():
    grid = _scanned_grid()
    centres = grid.centres(np.flatnonzero(grid.occupied))
    assert occupied(grid, 0.65, -0.4)  # the pillar's face, seen
    x = grid.origin[0] + RES * np.arange(grid.nx)
    y = grid.origin[1] + RES * np.arange(grid.ny)
    cx, cy = np.meshgrid(x, y, indexing="ij")
    nearest = np.concatenate([  # every cell to every occupied centre, a row at a time
        np.hypot(row_x[:, None] - centres[None, :, 0], row_y[:, None] - centres[None, :, 1])
        .min(axis=1) for row_x, row_y in zip(cx, cy, strict=True)])
    x0, y0, x1, y1 = grid.bounds
    edge = np.minimum.reduce([cx.ravel() - x0, x1 - cx.ravel(), cy.ravel() - y0,
                              y1 - cy.ravel()])
    expected_free = ((nearest > 0.48) & (edge > 0.48)).reshape(grid.nx, grid.ny)
    np.testing.assert_array_equal(grid.inflation(0.48).free, expected_free)
    rng = np.random.default_rng(7)
    for px, py, qx, qy in rng.uniform((-1.8, -1.3, -1.8, -1.3), (1.8, 1.3, 1.8, 1.3), (40, 4)):
        if occupied(grid, px, py) or occupied(grid, qx, qy):
            continue
        d = np.hypot(centres[:, 0] - px, centres[:, 1] - py).min()
        assert grid.point_distance(px, py) == pytest.approx(
            min(d, px - x0, x1 - px, py - y0, y1 - py))
        seg = _segment_distance(centres, (px, py), (qx, qy))
        edge_pq = min(px - x0, x1 - px, py - y0, y1 - py, qx - x0, x1 - qx, qy - y0, y1 - qy)
        assert grid.segment_distance((px, py), (qx, qy)) == pytest.approx(min(seg, edge_pq))
        assert grid.segment_clear((px, py), (qx, qy), 0.3) == (min(seg, edge_pq) > 0.3)


def _segment_distance(points, p, q) -> float:
    p, q = np.asarray(p), np.asarray(q)
    t = np.clip((points - p) @ (q - p) / max(float((q - p) @ (q - p)), 1e-12), 0.0, 1.0)
    return float(np.hypot(*(points - (p + t[:, None] * (q - p))).T).min())


def test_planner_on_the_grid_keeps_clear_of_mapped_cells():
    grid = _scanned_grid()
    planner = GridPlanner(grid, 0.4, margin=0.08, resolution=0.1)
    result = planner.plan((-1.4, -0.9), (1.4, 0.9))
    assert result.status == PlanStatus.FOUND
    centres = grid.centres(np.flatnonzero(grid.occupied))
    for a, b in zip(result.waypoints[:-1], result.waypoints[1:], strict=True):
        assert _segment_distance(centres, a, b) > 0.48 - 0.01  # A* corner segments: 1 cm


def test_grid_errors_name_the_problem():
    prior = ObstacleMap((0.0, 0.0, 1.0, 1.0))
    with pytest.raises(MapError, match="resolution"):
        OccupancyGrid(prior, 0.0)
    with pytest.raises(MapError, match="whole multiple"):
        OccupancyGrid(prior, 0.05).free_cells(0.3, 0.07)
    with pytest.raises(MapError, match="enclose the threshold"):
        OccupancyGrid(prior, 0.05, LogOdds(low=0.5))


def test_mapper_integrates_only_changed_beams_from_a_base_standing_still():
    world = ObstacleMap((-2.0, -2.0, 2.0, 2.0)).add_walls(0.1)
    scanner = LaserScanner(world, (0.0, 0.0, 0.0), beams=5)
    grid = OccupancyGrid(world, RES)
    mapper = OccupancyMapper("map", grid, {"front": scanner})
    ranges = scanner.scan(0.0, 0.0, 0.0)

    def scan(stamp: float, values: np.ndarray) -> None:
        mapper.si[:] = (0.0, 0.0, 0.0, stamp, *values)
        mapper.sense()

    scan(1.0, ranges)
    scan(1.0, ranges)  # the same scan counter: not a new scan
    assert mapper.so[mapper.SO.scans_integrated] == 1
    before = grid.values.copy()
    scan(2.0, ranges)  # a new scan reading the same from the same pose: nothing new
    assert mapper.so[mapper.SO.scans_integrated] == 1
    np.testing.assert_array_equal(grid.values, before)
    changed = ranges.copy()
    changed[2] = 1.0  # something stands 1 m ahead now
    scan(3.0, changed)
    assert mapper.so[mapper.SO.scans_integrated] == 2
    touched = np.argwhere(grid.values != before)
    assert len(touched) and np.all(np.abs(grid.origin[1] + RES * touched[:, 1]) < 1e-9)
    mapper.set_parameter("mapping", False)
    scan(4.0, ranges)
    assert mapper.so[mapper.SO.scans_integrated] == 2


def _boards_truth(boards, start):
    """Ground-truth base pose integrated from the simulated boards' wheel angles."""
    x, y, th = start
    last = None
    while True:
        now = (boards.joint("left_wheel").position, boards.joint("right_wheel").position)
        if last is not None:
            ds = 0.1 * 0.5 * ((now[0] - last[0]) + (now[1] - last[1]))
            dth = 0.1 * ((now[1] - last[1]) - (now[0] - last[0])) / 0.5
            x += ds * math.cos(th + 0.5 * dth)
            y += ds * math.sin(th + 0.5 * dth)
            th += dth
        last = now
        yield x, y


def test_platform_maps_an_obstacle_put_on_its_path_and_drives_round_it():
    robot_map = ObstacleMap((-3.0, -2.0, 3.0, 2.0)).add_walls(0.1)
    world = robot_map.copy()  # the lasers' world; the robot's prior stays as it is
    start, goal = (-2.0, 0.0, 0.0), (2.0, 0.0, 0.0)
    with SimulatedRun(build_platform(known_map=robot_map, world_map=world, start=start),
                      0.01) as run:
        truth = _boards_truth(run.plan.find("platform/driver").boards, start)
        next(truth)
        run.step(3)
        run.set(dict(goal_x=goal[0], goal_y=goal[1], goal_theta=goal[2], goal_mode=1))
        placed, worst, arrived = False, math.inf, False
        for _ in range(3000):
            run.step()
            x, y = next(truth)
            if not placed and run.get("nav_status") == NavStatus.DRIVING:
                route = run.plan.find("platform/task/navigator").route
                assert len(route) == 2  # nothing in the way: a straight line
                world.add_circle(0.3, 0.0, 0.3)  # put down on that line, 2.3 m ahead
                placed = True
            if placed:
                worst = min(worst, math.hypot(x - 0.3, y) - 0.3 - 0.4)
            if run.get("nav_status") == NavStatus.ARRIVED:
                arrived = True
                break
        assert placed
        assert arrived
        assert run.get("replans") >= 1
        assert run.get("map_cells_added") > 0
        assert worst > 0.0  # the footprint never touched the true circle
        assert math.hypot(x - goal[0], y - goal[1]) < 0.05
