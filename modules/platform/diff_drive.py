"""Differential-drive kinematics and wheel odometry.

The platform's pose (x, y, theta) is integrated from the driven wheels' encoder angles with the
exact arc formula, so odometry is exact for constant wheel speeds within a cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class DiffDrive:
    wheel_radius: float
    wheel_separation: float

    def wheel_rates(self, v: float, omega: float) -> tuple[float, float]:
        """(left, right) wheel angular rates in rad/s for body speed v (m/s) and turn rate."""
        half = 0.5 * self.wheel_separation * omega
        return (v - half) / self.wheel_radius, (v + half) / self.wheel_radius

    def body_rates(self, left: float, right: float) -> tuple[float, float]:
        """(v, omega) from wheel angular rates (or angle increments: then distance, angle)."""
        r = self.wheel_radius
        return 0.5 * r * (left + right), r * (right - left) / self.wheel_separation


class Odometry:
    """Pose from successive wheel angle readings."""

    def __init__(self, drive: DiffDrive, x: float = 0.0, y: float = 0.0, theta: float = 0.0):
        self.drive = drive
        self.x, self.y, self.theta = float(x), float(y), float(theta)
        self._last: tuple[float, float] | None = None
        self.distance = 0.0  # total path length driven (m), e.g. for passive wheel angles

    def reset(self, x: float = 0.0, y: float = 0.0, theta: float = 0.0) -> None:
        self.x, self.y, self.theta = float(x), float(y), float(theta)
        self._last = None
        self.distance = 0.0

    def update(self, left_angle: float, right_angle: float) -> tuple[float, float]:
        """Integrate the motion since the last reading; returns (distance, turn) of this step."""
        if self._last is None:
            self._last = (left_angle, right_angle)
            return 0.0, 0.0
        dl = left_angle - self._last[0]
        dr = right_angle - self._last[1]
        self._last = (left_angle, right_angle)
        ds, dth = self.drive.body_rates(dl, dr)
        if abs(dth) < 1e-9:
            self.x += ds * math.cos(self.theta + 0.5 * dth)
            self.y += ds * math.sin(self.theta + 0.5 * dth)
        else:
            radius = ds / dth
            self.x += radius * (math.sin(self.theta + dth) - math.sin(self.theta))
            self.y -= radius * (math.cos(self.theta + dth) - math.cos(self.theta))
        self.theta = wrap_angle(self.theta + dth)
        self.distance += ds
        return ds, dth


def wrap_angle(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi
