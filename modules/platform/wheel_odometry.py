"""WheelOdometry: the platform pose from the driven wheels' angles (exact arc integration).

The angles come from the WheelController (`angle_<wheel>`, unbounded: continuous wheels leave
the range a CAN STATE frame carries). Also reports the passive support wheels' rolling angles
(they roll with the forward motion), so that all 23 joints of the model have a value.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from mcaframe import Module, Parameter

from .diff_drive import DiffDrive, Odometry, wrap_angle

POSE_ELEMENTS = ("base_x", "base_y", "base_theta", "base_v", "base_omega")


class WheelOdometry(Module):
    x0 = Parameter(0.0, doc="initial x of the base in the world, m")
    y0 = Parameter(0.0, doc="initial y of the base in the world, m")
    theta0 = Parameter(0.0, range=(-math.pi, math.pi), doc="initial heading, rad")

    def __init__(
        self,
        name: str,
        drive: DiffDrive,
        left_wheel: str,
        right_wheel: str,
        passive_wheels: Sequence[tuple[str, float]] = (),
        **parameter_values,
    ):
        """`passive_wheels`: (joint name, wheel radius) of unactuated wheels rolling along."""
        self.drive = drive
        self.passive = tuple(passive_wheels)
        super().__init__(
            name,
            sensor_inputs=(f"angle_{left_wheel}", f"angle_{right_wheel}"),
            sensor_outputs=POSE_ELEMENTS + tuple(f"q_{n}" for n, _ in self.passive),
            **parameter_values,
        )
        self.reset()

    def reset(self) -> None:
        self.odometry = Odometry(self.drive, self.x0, self.y0, self.theta0)

    def sense(self) -> None:
        si, so = self.si, self.so
        ds, dth = self.odometry.update(float(si[0]), float(si[1]))
        dt = self.time.dt if self.time.dt > 0 else 0.01
        v, omega = ds / dt, dth / dt
        odometry = self.odometry
        so[0] = odometry.x
        so[1] = odometry.y
        so[2] = odometry.theta
        so[3] = v
        so[4] = omega
        for k, (_, radius) in enumerate(self.passive):
            so[5 + k] = wrap_angle(odometry.distance / radius)
