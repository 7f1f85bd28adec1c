"""Simulated stereo-microphone direction of arrival: where a speaker's voice comes from.

Only while the person speaks, within `max_range`, and not dropped this frame, the estimator
reports the azimuth of the voice relative to the head's forward direction (rad, left positive),
with Gaussian noise that grows towards the side (a microphone pair resolves angles worst along
its own axis: sigma / cos(azimuth), capped). Front/back is taken as resolved, as the array
of the seed paper's reference [9] does; the estimate is all a robot gets when the person is
out of the cameras' view, which is why acoustic localisation can turn it back to the person.
"""

from __future__ import annotations

import math

import numpy as np

from mcaframe import Module, Parameter

from .errors import WorldError


class StereoMicrophones(Module):
    """Direction of arrival of the person's voice, relative to the head's heading."""

    sensor_outputs = ("valid", "azimuth", "distance")

    sigma_deg = Parameter(4.0, range=(0.0, 45.0), doc="azimuth noise straight ahead (deg)")
    max_sigma_deg = Parameter(20.0, range=(0.0, 90.0), doc="cap of the noise towards the side")
    max_range = Parameter(8.0, range=(0.1, 50.0), doc="voices farther away are not localised (m)")
    dropout = Parameter(0.1, range=(0.0, 1.0), doc="probability a speech frame yields nothing")
    seed = Parameter(2, range=(0, 2**31 - 1), doc="noise generator seed (reset reseeds)")

    def __init__(self, name: str, *, pose: str = "axes", **parameters):
        """pose "axes": inputs head_x, head_y, fwd_x, fwd_y (heading as a vector); "yaw":
        head_x, head_y, head_yaw (rad, what forward kinematics gives)."""
        if pose not in ("axes", "yaw"):
            raise WorldError(f"microphones '{name}': pose must be 'axes' or 'yaw', got {pose!r}")
        self.pose = pose
        heading = ("fwd_x", "fwd_y") if pose == "axes" else ("head_yaw",)
        super().__init__(name, sensor_inputs=("head_x", "head_y", *heading, "speaker_x",
                                              "speaker_y", "speaking"), **parameters)
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.seed)

    def parameters_changed(self, name: str) -> None:
        if name == "seed":
            self.reset()

    def sense(self) -> None:
        if self.pose == "axes":
            hx, hy, fx, fy, sx, sy, speaking = self.si
            heading = math.atan2(fy, fx)
        else:
            hx, hy, heading, sx, sy, speaking = self.si
        noise = self.rng.standard_normal()
        dropped = self.rng.random() < self.dropout
        distance = math.hypot(sx - hx, sy - hy)
        if speaking <= 0.5 or dropped or distance > self.max_range or distance < 1e-6:
            self.so[0] = 0.0
            return
        azimuth = _wrap(math.atan2(sy - hy, sx - hx) - heading)
        sigma = min(math.radians(self.max_sigma_deg),
                    math.radians(self.sigma_deg) / max(abs(math.cos(azimuth)), 1e-3))
        self.so[:] = (1.0, _wrap(azimuth + sigma * noise), distance)


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
