"""The mobile platform: differential drive over a CAN joint driver, odometry, two lasers, an
occupancy grid built from their scans, and collision-free navigation to a goal pose on it.

    platform
      task         (group; gate this one)  navigator: A* on the inflated grid + path follower,
                   replanning when the grid shows something new on the path
      wheels       WheelController: (v, omega) -> wheel angle setpoints, enable sequence
      driver       JointDriver (one board, left_wheel and right_wheel)
      odometry     WheelOdometry: base pose from the measured wheel angles
      front_laser  LaserSensor (Sick-like, 180 deg, 37 beams, at the front, 50 Hz)
      rear_laser   LaserSensor (at the rear, looking back; scans on the other cycles)
      map          OccupancyMapper: both lasers' scans into the log-odds occupancy grid (5 cm)

`known_map` is the prior the grid starts from; `world_map` is what the lasers see (the world's
truth; default: the same as the prior).

Task interface:
  ci  goal_x, goal_y, goal_theta (world frame), goal_mode (0 stop, 1 go), disable
  so  base_x, base_y, base_theta, base_v, base_omega, nav_status (NavStatus: 0 idle,
      1 planning, 2 driving, 3 arrived, -1 no path, -2 blocked), distance_to_goal,
      path_length, clearance (m, footprint to nearest obstacle on the grid), replans,
      map_version, map_cells_added, map_cells_cleared, front_min, rear_min
      (nearest laser returns, m), q_left_wheel, q_right_wheel (saturate at +-8.39 rad: see
      WheelOdometry), q_front_support_wheel, q_rear_support_wheel, fault, fault_joint
"""

from __future__ import annotations

import math

from mcaframe import Group
from mcaframe.modules.kinematics.robot_model import RobotModel
from mcaframe.modules.platform.diff_drive import DiffDrive
from mcaframe.modules.platform.laser_scanner import LaserScanner
from mcaframe.modules.platform.laser_sensor import LaserSensor
from mcaframe.modules.platform.navigator import Navigator
from mcaframe.modules.platform.obstacle_map import ObstacleMap
from mcaframe.modules.platform.occupancy_grid import OccupancyGrid
from mcaframe.modules.platform.occupancy_mapper import OccupancyMapper
from mcaframe.modules.platform.path_follower import FollowerLimits
from mcaframe.modules.platform.path_planner import GridPlanner
from mcaframe.modules.platform.wheel_controller import WheelController
from mcaframe.modules.platform.wheel_odometry import POSE_ELEMENTS, WheelOdometry
from mcaframe.task.catalogue import Catalogue

from .bus import joint_driver
from .model import (
    FOOTPRINT_RADIUS,
    SUPPORT_WHEEL_JOINTS,
    SUPPORT_WHEEL_RADIUS,
    WHEEL_JOINTS,
    WHEEL_RADIUS,
    WHEEL_SEPARATION,
    load_model,
    wheel_specs,
)
from .tasks.platform import BASE, HEAD_PAN, PERSON_INPUTS, PlatformTaskInterface


def default_map() -> ObstacleMap:
    """An empty 10 m x 10 m room around the origin."""
    return ObstacleMap((-5.0, -5.0, 5.0, 5.0)).add_walls()


def build_platform(
    robot: RobotModel | None = None,
    *,
    known_map: ObstacleMap | None = None,
    world_map: ObstacleMap | None = None,
    start: tuple[float, float, float] = (0.0, 0.0, 0.0),
    limits: FollowerLimits | None = None,
    margin: float = 0.08,
    map_resolution: float = 0.05,
    driver_options: dict | None = None,
    tasks: Catalogue | None = None,
) -> Group:
    """The platform group; with `tasks` a PlatformTaskInterface in `task` drives the
    navigator's goal."""
    robot = robot or load_model()
    known_map = known_map if known_map is not None else default_map()
    world_map = world_map if world_map is not None else known_map
    drive = DiffDrive(WHEEL_RADIUS, WHEEL_SEPARATION)
    left, right = WHEEL_JOINTS
    platform = Group("platform", doc="mobile platform: differential drive over CAN, "
                                     "odometry, lasers, collision-free navigation")
    specs = wheel_specs(robot)
    driver = platform.add(joint_driver("platform", specs, driver_options))
    wheels = platform.add(WheelController("wheels", drive, left, right,
                                          position_gain=specs[0].position_gain))
    odometry = platform.add(WheelOdometry(
        "odometry", drive, left, right,
        passive_wheels=[(n, SUPPORT_WHEEL_RADIUS) for n in SUPPORT_WHEEL_JOINTS],
        x0=float(start[0]), y0=float(start[1]), theta0=float(start[2]),
    ))
    front = platform.add(LaserSensor("front_laser", LaserScanner(world_map, (0.3, 0.0, 0.0))))
    rear = platform.add(LaserSensor("rear_laser", LaserScanner(world_map, (-0.3, 0.0, math.pi)),
                                    phase=1))
    grid = OccupancyGrid(known_map, map_resolution)
    mapper = platform.add(OccupancyMapper("map", grid, {"front": front.scanner,
                                                        "rear": rear.scanner}))
    planner = GridPlanner(grid, FOOTPRINT_RADIUS, margin=margin)
    task = platform.add(Group("task", doc="task level of the platform: gate this group"))
    navigator = task.add(Navigator("navigator", planner, limits))
    for vector in ("si", "so", "co") if tasks is not None else ("si", "so", "ci", "co"):
        task.export(vector, navigator)
    if tasks is not None:
        interface = task.add(PlatformTaskInterface("interface", tasks))
        goal = ("goal_x", "goal_y", "goal_theta", "goal_mode")
        task.control_edge(interface, navigator, {n: n for n in goal})
        task.sensor_edge(navigator, interface, {"nav_status": "nav_status"})
        task.export("si", interface, ["fault", *BASE, HEAD_PAN, *PERSON_INPUTS])
        task.export("so", interface, ["turning"])
        platform.sensor_edge(driver, task, {"fault": "fault"})

    platform.sensor_edge(driver, wheels)
    platform.sensor_edge(wheels, odometry)
    for laser in (front, rear):
        platform.sensor_edge(odometry, laser, {n: n for n in ("base_x", "base_y", "base_theta")})
    platform.sensor_edge(odometry, task, {n: n for n in ("base_x", "base_y", "base_theta")
                                          + (("base_omega",) if tasks is not None else ())})
    platform.sensor_edge(front, task, {"cone_min": "front_cone_min"})
    platform.sensor_edge(rear, task, {"cone_min": "rear_cone_min"})
    platform.sensor_edge(odometry, mapper, {n: n for n in ("base_x", "base_y", "base_theta")})
    for key, laser in (("front", front), ("rear", rear)):
        names = [n for n in laser.element_names("so") if n.startswith("range_")] + ["scans"]
        platform.sensor_edge(laser, mapper, {n: f"{key}_{n}" for n in names})
    platform.sensor_edge(mapper, task, {"map_version": "map_version"})
    platform.control_edge(task, wheels)
    platform.control_edge(wheels, driver)

    if tasks is None:
        platform.export("ci", task, ["goal_x", "goal_y", "goal_theta", "goal_mode"])
    else:
        platform.export("si", task, [HEAD_PAN, *PERSON_INPUTS])
        platform.export("so", task, ["turning"])
    platform.export("ci", wheels, ["disable"])
    platform.export("so", odometry, list(POSE_ELEMENTS))
    platform.export("so", task, ["nav_status", "distance_to_goal", "path_length", "clearance",
                                 "replans"])
    platform.export("so", mapper, ["map_version", "cells_added", "cells_cleared"],
                    rename={"cells_added": "map_cells_added",
                            "cells_cleared": "map_cells_cleared"})
    platform.export("so", front, ["min_range"], rename={"min_range": "front_min"})
    platform.export("so", rear, ["min_range"], rename={"min_range": "rear_min"})
    platform.export("so", driver, [f"q_{n}" for n in WHEEL_JOINTS])
    platform.export("so", odometry, [f"q_{n}" for n in SUPPORT_WHEEL_JOINTS])
    platform.export("so", driver, ["fault", "fault_joint"])
    return platform
