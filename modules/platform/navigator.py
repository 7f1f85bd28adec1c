"""Navigator: drives the platform to a goal pose on its map without touching obstacles.

On a new goal it plans with A* on the footprint-inflated grid (a bounded number of expansions
per cycle, so planning never stretches a cycle), then follows the smoothed path. The map may be
the robot's occupancy grid, which the lasers keep updating: whenever it changes (`map_version`
steps), the cells that became occupied since the path was planned are checked against what is
left of the path, and if one comes closer than the planner's clearance the navigator replans
(`replans` counts them): it drives on along the old path while the search runs when the cut is
far enough ahead (`replan_lookahead`), else it slows to a stop and searches from where the base
will stand. The lasers also guard directly: if the nearest return ahead (behind, when
backing) is closer than `stop_distance`, the base stops and reports BLOCKED until the way is
clear.

Elements: ci `goal_x, goal_y, goal_theta, goal_mode` (0 stop, 1 go); si `base_x, base_y,
base_theta`, `front_cone_min`, `rear_cone_min`, `map_version`; co `cmd_v, cmd_omega`; so
`nav_status`, `distance_to_goal`, `path_length`, `clearance` (m between the footprint and the
nearest obstacle on the map, negative when touching), `replans`.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from mcaframe import Module, Parameter
from mcaframe.modules.small_vectors import all_finite, same_values

from .path_follower import FollowerLimits, FollowStatus, PathFollower
from .path_planner import GridPlanner, PlanStatus
from .route_watch import first_conflict, join_route, remaining_route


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
    replan_tolerance = Parameter(0.01, range=(0.0, 0.5),
                                 doc="a newly mapped obstacle this much inside the planner's "
                                     "clearance of the remaining path triggers a replan (m)")
    replan_lookahead = Parameter(0.5, range=(0.0, 10.0),
                                 doc="the base drives on while it replans if the path is cut "
                                     "farther ahead than its stopping distance plus this (m)")

    def __init__(
        self,
        name: str,
        planner: GridPlanner,
        limits: FollowerLimits | None = None,
        **parameter_values,
    ):
        super().__init__(
            name,
            sensor_inputs=("base_x", "base_y", "base_theta", "front_cone_min", "rear_cone_min",
                           "map_version"),
            sensor_outputs=("nav_status", "distance_to_goal", "path_length", "clearance",
                            "replans"),
            controller_inputs=("goal_x", "goal_y", "goal_theta", "goal_mode"),
            controller_outputs=("cmd_v", "cmd_omega"),
            **parameter_values,
        )
        self.planner = planner
        self.limits = limits or FollowerLimits()
        self.reset()

    def reset(self) -> None:
        self.follower = PathFollower(self.limits)
        self._status = NavStatus.IDLE
        self._goal: np.ndarray | None = None
        self._search = None
        self.route = np.zeros((0, 2))
        self._route_length = 0.0
        self._clearance_at: tuple[float, float, int] | None = None
        self._distance = 0.0  # from the base centre to the nearest obstacle on the map
        self._search_version = 0  # map version a search started on
        self._route_version = 0  # map version the current route is known to be clear on
        self._map_seen = 0.0  # the map_version input last looked at
        self._replanning = False  # searching a new route while driving on the old one
        self._allowance = 0.0  # how far the base may still drive on the old route
        self.replans = 0
        self.reason = ""

    def sense(self) -> None:
        si, so = self.si, self.so
        so[0] = float(self._status)
        if self._goal is not None:
            so[1] = math.hypot(self._goal[0] - si[0], self._goal[1] - si[1])
        else:
            so[1] = 0.0
        so[2] = self._route_length
        key = (float(si[0]), float(si[1]), self.planner.obstacles.version)
        last = self._clearance_at
        if key != last:  # parked on an unchanged map: nothing to recompute
            # the nearest obstacle is at most the last distance plus the way moved away
            # (unless the map lost it: the search then widens by itself)
            reach = None if last is None else self._distance + math.hypot(
                key[0] - last[0], key[1] - last[1]) + 1e-6
            self._clearance_at = key
            self._distance = self.planner.obstacles.point_distance(key[0], key[1], reach)
        so[3] = self._distance - self.planner.footprint_radius
        so[4] = self.replans

    def control(self) -> None:
        ci, si, co = self.ci, self.si, self.co
        dt = self.time.dt if self.time.dt > 0 else 0.01
        x, y, theta = float(si[0]), float(si[1]), float(si[2])
        if ci[3] <= 0.5 or not all_finite(ci[:3]):  # no (valid) goal: stop
            if self._goal is not None:
                self._goal = None
                self._search = None
                self._replanning = False
                self.follower.stop()
            self._status = NavStatus.IDLE
            v, w = self.follower.command(x, y, theta, dt)
            co[0], co[1] = v, w
            return
        goal = np.array(ci[:3], dtype=float)
        if self._goal is None or not same_values(goal, self._goal):
            self._goal = goal
            self._replanning = False
            self.follower.stop()
            self._search_from(x, y)
            self._status = NavStatus.PLANNING
            self.reason = ""
        elif si[5] != self._map_seen:
            self._map_seen = float(si[5])
            if self._status in (NavStatus.DRIVING, NavStatus.BLOCKED) and not self._replanning:
                ahead = self._conflict(remaining_route(self.follower.path, self.follower.segment,
                                                       x, y))
                if ahead is not None:
                    self._replan(x, y, theta, ahead)
        if self._status == NavStatus.PLANNING or self._replanning:
            self._advance_search(x, y, theta, float(goal[2]), dt)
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

    # -- planning on a changing map ---------------------------------------------------------
    def _search_from(self, x: float, y: float) -> None:
        self.planner.refresh()
        self._search_version = self.planner.obstacles.version
        self._search = self.planner.search((x, y), self._goal[:2])

    def _advance_search(self, x: float, y: float, theta: float, goal_theta: float,
                        dt: float) -> None:
        result = self._search.advance(self.expansions_per_cycle)
        if result.status == PlanStatus.FOUND:
            self._take_route(result.waypoints, x, y, theta, goal_theta)
        elif result.status == PlanStatus.NO_PATH:
            self._replanning = False
            self.follower.halt()
            self._status = NavStatus.NO_PATH
            self.reason = result.reason
        elif self._replanning:  # still searching while the base drives on the old route
            self._allowance -= abs(self.follower.v) * dt
            if self._allowance <= 0.0:  # the old route's blockage is near: stop and wait
                self._replanning = False
                self.follower.halt()
                self._status = NavStatus.PLANNING

    def _replan(self, x: float, y: float, theta: float, ahead: float) -> None:
        """The route is cut `ahead` m on: search again, driving on meanwhile if there is room
        to stop before the cut once `replan_lookahead` of it is used, else slowing to a stop
        and searching from where the base will stand."""
        self.replans += 1
        stop = self._stopping_distance()
        if ahead - stop > self.replan_lookahead:
            self._replanning = True
            self._allowance = ahead - stop - self.replan_lookahead
            self._search_from(x, y)
        else:
            self._replanning = False
            self._search_from(*self._stopping_point(x, y, theta, stop))
            self.follower.halt()
            self._status = NavStatus.PLANNING

    def _stopping_distance(self) -> float:
        v = self.follower.v
        return v * v / (2.0 * self.limits.accel) if self.limits.accel > 0 else 0.0

    def _stopping_point(self, x: float, y: float, theta: float,
                        distance: float) -> tuple[float, float]:
        """Where the base comes to rest slowing down now (`distance` along its heading; back
        when reversing), if the way there is clear: a replan starts there, not at a point the
        base is about to pass."""
        if distance < 0.01:
            return x, y
        ahead = distance if self.follower.v >= 0.0 else -distance
        end = (x + ahead * math.cos(theta), y + ahead * math.sin(theta))
        if self.planner.obstacles.segment_clear((x, y), end, self.planner.clearance):
            return end
        return x, y

    def _take_route(self, waypoints: np.ndarray, x: float, y: float, theta: float,
                    goal_theta: float) -> None:
        self._replanning = False
        self._route_version = self._search_version
        if self._conflict(waypoints) is not None:  # the map changed while the search ran
            self._replan(x, y, theta, 0.0)
            return
        obstacles, clearance = self.planner.obstacles, self.planner.clearance
        waypoints = join_route(waypoints, x, y,
                               lambda a, b: obstacles.segment_clear(a, b, clearance))
        self.route = waypoints
        self._route_length = float(np.sum(np.hypot(*np.diff(waypoints, axis=0).T)))
        self.follower.set_path(waypoints, goal_theta)
        self._status = NavStatus.DRIVING

    def _conflict(self, polyline: np.ndarray) -> float | None:
        """How far along `polyline` a cell occupied since the last check cuts it (None: not
        at all); a map without a change history (a fixed ObstacleMap) never does."""
        obstacles = self.planner.obstacles
        since = getattr(obstacles, "occupied_since", None)
        checked, self._route_version = self._route_version, obstacles.version
        if since is None or len(polyline) < 2:
            return None
        new = since(checked)
        limit = self.planner.clearance - self.replan_tolerance
        if new is None:  # the history does not reach back that far: check all of it
            if all(obstacles.segment_clear(a, b, limit)
                   for a, b in zip(polyline[:-1], polyline[1:], strict=True)):
                return None
            return 0.0
        return first_conflict(polyline, new, limit)
