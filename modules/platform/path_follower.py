"""Follows a waypoint path with a differential-drive base: line tracking, then final heading.

The base turns on the spot when the next segment's direction is far off its heading, and drives
with a cross-track correction otherwise, so it stays within a few centimetres of the planned
polyline. The planner's safety margin is chosen larger than that tracking error, so following
the path keeps the footprint clear of obstacles. Speeds and accelerations are limited.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from .diff_drive import wrap_angle


class FollowStatus(IntEnum):
    IDLE = 0
    FOLLOWING = 1
    ARRIVED = 2


@dataclass
class FollowerLimits:
    v_max: float = 0.5  # m/s
    omega_max: float = 1.2  # rad/s
    accel: float = 0.6  # m/s^2
    angular_accel: float = 2.5  # rad/s^2
    position_tolerance: float = 0.02  # m
    heading_tolerance: float = math.radians(1.5)
    turn_in_place: float = math.radians(20.0)  # heading error above which the base only turns


class PathFollower:
    """Mutable tracking state for one path; `command()` gives (v, omega) every cycle."""

    def __init__(self, limits: FollowerLimits | None = None):
        self.limits = limits or FollowerLimits()
        self.path = np.zeros((0, 2))
        self._points: list[tuple[float, float]] = []
        self._points_of: np.ndarray | None = None
        self.goal_theta = 0.0
        self.segment = 0
        self.status = FollowStatus.IDLE
        self.v = 0.0
        self.omega = 0.0
        self.cross_track = 0.0

    def set_path(self, waypoints: np.ndarray, goal_theta: float) -> None:
        self.path = np.asarray(waypoints, dtype=float)
        self.goal_theta = float(goal_theta)
        self.segment = 0
        self.status = FollowStatus.FOLLOWING if len(self.path) else FollowStatus.IDLE

    def stop(self) -> None:
        self.status = FollowStatus.IDLE
        self.v = self.omega = 0.0

    def halt(self) -> None:
        """Stop following, slowing down within the acceleration limits (not at once)."""
        self.status = FollowStatus.IDLE

    def command(self, x: float, y: float, theta: float, dt: float) -> tuple[float, float]:
        """(v, omega) for this cycle from the current pose; updates status."""
        v_ref, w_ref = 0.0, 0.0
        if self.status == FollowStatus.FOLLOWING:
            v_ref, w_ref = self._track(x, y, theta)
        return self._ramp(v_ref, w_ref, dt)

    def _waypoints(self) -> list[tuple[float, float]]:
        """`path` as Python floats (rebuilt when `path` is replaced): the per-cycle arithmetic
        below on numpy rows and scalars costs several times more, for the same doubles."""
        if self._points_of is not self.path:
            self._points = [(float(px), float(py)) for px, py in self.path.tolist()]
            self._points_of = self.path
        return self._points

    def _track(self, x: float, y: float, theta: float) -> tuple[float, float]:
        lim = self.limits
        path = self._waypoints()
        last = len(path) - 1
        if last == 0:
            return self._final_turn(theta)
        # segment k runs from path[k] to path[k+1]; move on once its end is reached or passed
        while self.segment < last - 1:
            a, b = path[self.segment], path[self.segment + 1]
            seg = (b[0] - a[0], b[1] - a[1])
            near = math.hypot(x - b[0], y - b[1]) < 3.0 * lim.position_tolerance
            passed = (x - b[0]) * seg[0] + (y - b[1]) * seg[1] >= 0.0
            if near or passed:
                self.segment += 1
            else:
                break
        a, b = path[self.segment], path[self.segment + 1]
        final = self.segment == last - 1
        dx, dy = b[0] - x, b[1] - y
        dist_to_end = math.hypot(dx, dy)
        if final and dist_to_end <= lim.position_tolerance:
            return self._final_turn(theta)
        seg = (b[0] - a[0], b[1] - a[1])
        seg_len = math.hypot(seg[0], seg[1])
        if seg_len > 1e-9 and dist_to_end > 0.15:
            ux, uy = seg[0] / seg_len, seg[1] / seg_len
            self.cross_track = (x - a[0]) * (-uy) + (y - a[1]) * ux
            heading_ref = math.atan2(uy, ux) - math.atan(10.0 * self.cross_track)
        else:
            heading_ref = math.atan2(dy, dx)  # close in: aim straight at the waypoint
        err = wrap_angle(heading_ref - theta)
        if abs(err) > lim.turn_in_place:
            return 0.0, self._turn_rate(err)
        # a speed the base can still stop from before the waypoint (v^2 = 2 a d); a gentle
        # corner keeps a little speed, a sharp one is taken turning on the spot
        v = min(lim.v_max, math.sqrt(2.0 * lim.accel * dist_to_end), 2.0 * dist_to_end + 0.01)
        if not final:
            v = min(lim.v_max, v + 0.1 * self._corner_speed())
        v *= max(0.0, math.cos(err))
        return v, self._turn_rate(err)

    def _final_turn(self, theta: float) -> tuple[float, float]:
        err = wrap_angle(self.goal_theta - theta)
        if abs(err) <= self.limits.heading_tolerance:
            self.status = FollowStatus.ARRIVED
            return 0.0, 0.0
        return 0.0, self._turn_rate(err)

    def _corner_speed(self) -> float:
        path = self._waypoints()
        k = self.segment
        if k + 2 >= len(path):
            return 0.0
        (x0, y0), (x1, y1), (x2, y2) = path[k], path[k + 1], path[k + 2]
        s1 = (x1 - x0, y1 - y0)
        s2 = (x2 - x1, y2 - y1)
        turn = abs(wrap_angle(math.atan2(s2[1], s2[0]) - math.atan2(s1[1], s1[0])))
        return max(0.0, math.cos(turn)) if turn < self.limits.turn_in_place else 0.0

    def _turn_rate(self, err: float) -> float:
        lim = self.limits
        w = 2.5 * err
        w_stop = math.sqrt(2.0 * lim.angular_accel * abs(err))
        w = max(-w_stop, min(w_stop, w))
        return max(-lim.omega_max, min(lim.omega_max, w))

    def _ramp(self, v_ref: float, w_ref: float, dt: float) -> tuple[float, float]:
        lim = self.limits
        dv = lim.accel * dt
        dw = lim.angular_accel * dt
        self.v += max(-dv, min(dv, v_ref - self.v))
        self.omega += max(-dw, min(dw, w_ref - self.omega))
        return self.v, self.omega
