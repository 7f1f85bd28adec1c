"""Fault injection for fetch-and-place: what goes wrong on purpose, at a moment chosen from
the state of the subsystems' task interfaces, so a run shows how the robot copes (called at
every cycle boundary).
"""

from __future__ import annotations

import math

import numpy as np

from mcaframe import Group
from mcaframe.modules.platform.navigator import NavStatus
from mcaframe.modules.world import Box, WorldShapes

CRATE_HALF = 0.2  # the unmapped obstacle: a 0.4 m x 0.4 m crate
CRATE_AFTER_M = 0.3  # put down once the platform has driven this far ...
CRATE_AHEAD_M = 1.2  # ... this far ahead of it along the planned path


class BoardSilencer:
    """Fault injection: wraps the right arm driver's bus in the CAN FaultyBus at start and
    silences one of its boards once the hand is on its way to the bottle (the arm's grasp is
    in its pregrasp step)."""

    def __init__(self, robot: Group, board: int = 2):
        self.driver = robot.find("right_arm/driver")
        self.arm = robot.find("right_arm/task/interface")
        self.board = board
        self.bus = None
        self.at: float | None = None

    def install(self) -> None:
        from mcaframe.modules.can.faulty_bus import FaultyBus

        self.bus = FaultyBus(self.driver.bus, self.driver.joints)
        self.driver.bus = self.bus

    def __call__(self) -> None:
        arm = self.arm
        skills = arm.skills
        if self.at is None and arm.running and arm.action == "grasp" \
                and skills.step == "pregrasp" and skills.t_step > 0.5:
            self.bus.silence_board(self.board)
            self.at = arm.time.now


class CratePlacer:
    """Puts a crate down on the platform's planned path once it is under way (after
    `CRATE_AFTER_M`, `CRATE_AHEAD_M` further along the path): an obstacle no map has."""

    def __init__(self, world: WorldShapes, robot: Group):
        self.world = world
        self.navigator = robot.find("platform/task/navigator")
        self.platform = robot.find("platform/task/interface")
        self.crate: Box | None = None
        self.at: float | None = None
        self.route: np.ndarray | None = None  # the path it was put on

    def __call__(self) -> None:
        nav = self.navigator
        if self.crate is not None or not self.platform.running or \
                nav.so[nav.SO.nav_status] != NavStatus.DRIVING or len(nav.route) < 2:
            return
        route = nav.route
        here = np.array([nav.si[nav.SI.base_x], nav.si[nav.SI.base_y]])
        travelled = _arc_length_at(route, here)
        if travelled < CRATE_AFTER_M:
            return
        x, y = _point_along(route, travelled + CRATE_AHEAD_M)
        self.crate = Box("crate", x=x, y=y, z=CRATE_HALF, half_x=CRATE_HALF,
                         half_y=CRATE_HALF, half_z=CRATE_HALF)
        self.at = nav.time.now
        self.route = route.copy()
        self.world.place(self.crate, self.at)


def _arc_length_at(route: np.ndarray, point: np.ndarray) -> float:
    """Arc length along the polyline to its point nearest `point`."""
    best, best_s, s = math.inf, 0.0, 0.0
    for a, b in zip(route[:-1], route[1:], strict=True):
        ab = b - a
        length = float(np.hypot(*ab))
        t = float(np.clip(np.dot(point - a, ab) / max(length * length, 1e-12), 0.0, 1.0))
        d = float(np.hypot(*(a + t * ab - point)))
        if d < best:
            best, best_s = d, s + t * length
        s += length
    return best_s


def _point_along(route: np.ndarray, distance: float) -> tuple[float, float]:
    """The point `distance` along the polyline (its end if it is shorter)."""
    for a, b in zip(route[:-1], route[1:], strict=True):
        length = float(np.hypot(*(b - a)))
        if distance <= length:
            p = a + (b - a) * (distance / max(length, 1e-12))
            return float(p[0]), float(p[1])
        distance -= length
    return float(route[-1][0]), float(route[-1][1])
