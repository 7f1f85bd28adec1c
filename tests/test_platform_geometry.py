"""Obstacle map, laser ray casting, differential-drive kinematics and odometry, checked
against values worked out by hand."""

import math

import numpy as np
import pytest

from mcaframe.modules.platform.diff_drive import DiffDrive, Odometry
from mcaframe.modules.platform.laser_scanner import LaserScanner
from mcaframe.modules.platform.obstacle_map import MapError, ObstacleMap


def room():
    return (ObstacleMap((-3.0, -2.0, 3.0, 2.0))
            .add_circle(1.0, 0.0, 0.5)
            .add_box(-1.0, 0.0, 0.4, 0.6))


def test_distances_to_circles_boxes_and_bounds():
    m = room()
    points = [(0.0, 0.0), (1.0, 0.0), (-1.0, 0.1), (-1.5, 0.0), (-1.0, 0.8), (0.0, 1.9),
              (-0.5, 0.5)]
    expected = [0.5, 0.0, 0.0, 0.3, 0.5, 0.1, math.hypot(0.3, 0.2)]
    np.testing.assert_allclose(m.distance(points), expected, atol=1e-12)
    for (x, y), d in zip(points, expected, strict=True):
        assert m.point_distance(x, y) == pytest.approx(d, abs=1e-12)


def test_segment_clearance():
    m = room()
    assert m.segment_clear((0.0, 1.2), (2.5, 1.2), clearance=0.3)  # 0.7 from the circle
    assert not m.segment_clear((0.0, 0.7), (2.5, 0.7), clearance=0.3)  # passes 0.2 from it


def test_raycast_hits_the_nearest_surface():
    m = room().add_walls(0.1)
    angles = np.array([0.0, math.pi, math.pi / 2, -math.pi / 2])
    ranges = m.raycast((0.0, 0.0), angles, 10.0)
    # right: circle edge at x = 0.5; left: box face at x = -0.8; up/down: walls at +-1.9
    np.testing.assert_allclose(ranges, [0.5, 0.8, 1.9, 1.9], atol=1e-12)
    assert m.raycast((0.0, 0.0), np.array([0.0]), 0.3)[0] == pytest.approx(0.3)


def test_scanner_mount_and_heading():
    m = ObstacleMap((-5, -5, 5, 5)).add_box(3.0, 0.0, 0.2, 4.0)  # face at x = 2.9
    scanner = LaserScanner(m, mount=(0.3, 0.0, 0.0), beams=3, fov=math.pi, max_range=8.0)
    ranges = scanner.scan(0.0, 0.0, 0.0)
    assert ranges[1] == pytest.approx(2.6)  # straight ahead from x = 0.3
    turned = scanner.scan(0.0, 0.0, math.pi / 2)  # now the right-hand beam looks along +x
    assert turned[0] == pytest.approx(2.9)  # scanner at (0, 0.3): face 2.9 away along x


def test_map_errors_name_the_problem():
    with pytest.raises(MapError, match="empty"):
        ObstacleMap((1, 0, 0, 1))
    with pytest.raises(MapError, match="radius"):
        ObstacleMap().add_circle(0, 0, -1)
    with pytest.raises(MapError, match="no area"):
        ObstacleMap().add_polygon([(0, 0), (1, 1), (2, 2)])


def test_wheel_rates_and_back():
    drive = DiffDrive(0.1, 0.5)
    left, right = drive.wheel_rates(0.5, 1.0)
    assert left == pytest.approx((0.5 - 0.25) / 0.1)
    assert right == pytest.approx((0.5 + 0.25) / 0.1)
    v, w = drive.body_rates(left, right)
    assert (v, w) == (pytest.approx(0.5), pytest.approx(1.0))


def test_odometry_integrates_a_circle_exactly():
    drive = DiffDrive(0.1, 0.5)
    odo = Odometry(drive)
    radius = 1.0  # v / w
    left_rate, right_rate = drive.wheel_rates(0.5, 0.5)
    left = right = 0.0
    odo.update(left, right)
    steps = 100
    quarter = (math.pi / 2) / 0.5  # seconds for a quarter circle at 0.5 rad/s
    for _ in range(steps):
        left += left_rate * quarter / steps
        right += right_rate * quarter / steps
        odo.update(left, right)
    assert odo.x == pytest.approx(radius, abs=1e-9)
    assert odo.y == pytest.approx(radius, abs=1e-9)
    assert odo.theta == pytest.approx(math.pi / 2, abs=1e-9)
    assert odo.distance == pytest.approx(radius * math.pi / 2, abs=1e-9)
