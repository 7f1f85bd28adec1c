"""Navigator: drives the platform to a goal pose on a known map without touching obstacles.

On a new goal it plans with A* on the footprint-inflated grid (a bounded number of expansions
per cycle, so planning never stretches a cycle), then follows the smoothed path. The lasers
guard against what the map does not know: if the nearest return ahead (behind, when backing)
is closer than `stop_distance`, the base stops and reports BLOCKED until the way is clear.

Elements: ci `goal_x, goal_y, goal_theta, goal_mode` (0 stop, 1 go); si `base_x, base_y,
base_theta`, `front_cone_min`, `rear_cone_min`; co `cmd_v, cmd_omega`; so `nav_status`,
`distance_to_goal`, `path_length`, `clearance` (m between the footprint and the nearest known
obstacle, negative when touching).
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from mcaframe import Module, Parameter
from mcaframe.modules.small_vectors import all_finite, same_values

from .path_follower import FollowerLimits, FollowStatus, PathFollower
from .path_planner import GridPlanner, PlanStatus


class NavStatus(IntEnum):
    IDLE = 0
    PLANNING = 1
    DRIVING = 2
    ARRIVED = 3
    NO_PATH = -1
    BLOCKED = -2


class Navigator(Module):
    """Plans a collision-free path to the goal and follows it with (v, omega) commands."""

    # gated off mid-drive, the base must stop rather than hold its last speed and turn rate
    safe_controller_outputs = {"cmd_v": 0.0, "cmd_omega": 0.0}
    expansions_per_cycle = Parameter(60, range=(10, 1_000_000),
                                     doc="planning work per cycle (A* expansions; a shortcut "
                                         "check counts as 30): bounds the cycle time")
    stop_distance = Parameter(0.45, range=(0.0, 5.0),
                              doc="laser range (m from the scanner) that stops the base")

    def __init__(
        self,
        name: str,
        planner: GridPlanner,
        limits: FollowerLimits | None = None,
        **parameter_values,
    ):
        super().__init__(
            name,
            sensor_inputs=("base_x", "base_y", "base_theta", "front_cone_min", "rear_cone_min"),
            sensor_outputs=("nav_status", "distance_to_goal", "path_length", "clearance"),
            controller_inputs=("goal_x", "goal_y", "goal_theta", "goal_mode"),
            controller_outputs=("cmd_v", "cmd_omega"),
            **parameter_values,
        )
        self.planner = planner
        self.limits = limits or FollowerLimits()
        self._init_run_state()

    def _init_run_state(self) -> None:
        self.follower = PathFollower(self.limits)
        self._status = NavStatus.IDLE
        self._goal: np.ndarray | None = None
        self._search = None
        self.route = np.zeros((0, 2))
        self._route_length = 0.0
        self._clearance_at: tuple[float, float] | None = None
        self._clearance = 0.0
        self.reason = ""

    def start(self) -> None:
        self._init_run_state()

    def reset(self) -> None:
        self._init_run_state()

    def sense(self) -> None:
        si, so = self.si, self.so
        so[0] = float(self._status)
        if self._goal is not None:
            so[1] = math.hypot(self._goal[0] - si[0], self._goal[1] - si[1])
        else:
            so[1] = 0.0
        so[2] = self._route_length
        pose = (float(si[0]), float(si[1]))
        if pose != self._clearance_at:  # parked: nothing to recompute
            self._clearance_at = pose
            self._clearance = self.planner.obstacles.point_distance(*pose) \
                - self.planner.footprint_radius
        so[3] = self._clearance

    def control(self) -> None:
        ci, si, co = self.ci, self.si, self.co
        dt = self.time.dt if self.time.dt > 0 else 0.01
        x, y, theta = float(si[0]), float(si[1]), float(si[2])
        if ci[3] <= 0.5 or not all_finite(ci[:3]):  # no (valid) goal: stop
            if self._goal is not None:
                self._goal = None
                self._search = None
                self.follower.stop()
            self._status = NavStatus.IDLE
            v, w = self.follower.command(x, y, theta, dt)
            co[0], co[1] = v, w
            return
        goal = np.array(ci[:3], dtype=float)
        if self._goal is None or not same_values(goal, self._goal):
            self._goal = goal
            self.follower.stop()
            self._search = self.planner.search((x, y), goal[:2])
            self._status = NavStatus.PLANNING
            self.reason = ""
        if self._status == NavStatus.PLANNING:
            result = self._search.advance(self.expansions_per_cycle)
            if result.status == PlanStatus.FOUND:
                self.route = result.waypoints
                self._route_length = result.length
                self.follower.set_path(result.waypoints, float(goal[2]))
                self._status = NavStatus.DRIVING
            elif result.status == PlanStatus.NO_PATH:
                self._status = NavStatus.NO_PATH
                self.reason = result.reason
        v, w = self.follower.command(x, y, theta, dt)
        if self._status in (NavStatus.DRIVING, NavStatus.BLOCKED):
            blocked = (v > 1e-3 and si[3] < self.stop_distance) or (
                v < -1e-3 and si[4] < self.stop_distance)
            if blocked:
                self.follower.v = v = 0.0
                self._status = NavStatus.BLOCKED
            else:
                self._status = NavStatus.DRIVING
            if self.follower.status == FollowStatus.ARRIVED:
                self._status = NavStatus.ARRIVED
        co[0], co[1] = v, w
