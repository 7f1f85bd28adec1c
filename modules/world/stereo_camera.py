"""Simulated stereo-camera detections: what the head's cameras would report about 3D points.

A point is seen when it lies inside the field of view and the depth range, no occluder (a tall
box or pillar of the scene) blocks the line of sight, and the detector does not drop it this
frame (dropout probability). A seen point is reported with stereo
triangulation noise: lateral error grows linearly with depth, depth error with its square
(sigma_z = z^2 * sigma_px / (f * baseline)), which is why a person far away jitters more in
depth than sideways. Noise comes from the module's own seeded generator: reproducible runs.

Inputs: the camera's world position and its forward (optical axis) and up unit vectors
(`pose="axes"`), or its position and URDF roll/pitch/yaw with the viewing axis along the
frame's x (`pose="rpy"`, what a robot's forward kinematics of camera_link gives), then x, y, z
of each tracked point. Outputs per point: `seen`, the measured world position (held at
the last measurement while unseen, so a consumer must look at `seen`), and the point's
azimuth/elevation in the camera frame (rad, left/up positive) as a tracker would use them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from mcaframe import Module, Parameter

from .errors import WorldError
from .scene import Box, Circle

POSE = ("cam_x", "cam_y", "cam_z", "fwd_x", "fwd_y", "fwd_z", "up_x", "up_y", "up_z")
POSE_RPY = ("cam_x", "cam_y", "cam_z", "cam_roll", "cam_pitch", "cam_yaw")
PER_POINT = ("seen", "x", "y", "z", "azimuth", "elevation")


class StereoCamera(Module):
    """Stereo detections of named 3D points, with field of view, noise and dropouts."""

    fov_h_deg = Parameter(70.0, range=(1.0, 179.0), doc="horizontal field of view")
    fov_v_deg = Parameter(55.0, range=(1.0, 179.0), doc="vertical field of view")
    min_range = Parameter(0.2, range=(0.0, 10.0), doc="closest depth with a stereo match (m)")
    max_range = Parameter(5.0, range=(0.1, 50.0), doc="farthest depth the detector finds (m)")
    focal_px = Parameter(500.0, range=(10.0, 5000.0), doc="focal length in pixels")
    baseline = Parameter(0.09, range=(0.01, 1.0), doc="distance between the two cameras (m)")
    sigma_px = Parameter(0.5, range=(0.0, 20.0), doc="detection noise in pixels")
    dropout = Parameter(0.02, range=(0.0, 1.0), doc="probability a visible point is missed")
    seed = Parameter(1, range=(0, 2**31 - 1), doc="noise generator seed (reset reseeds)")

    def __init__(self, name: str, points: Sequence[str], *, pose: str = "axes",
                 occluders: Sequence[Box | Circle] = (), **parameters):
        if pose not in ("axes", "rpy"):
            raise WorldError(f"camera '{name}': pose must be 'axes' or 'rpy', got {pose!r}")
        self.points = tuple(points)
        self.pose = pose
        self.occluders = tuple(occluders)
        self._first = len(POSE) if pose == "axes" else len(POSE_RPY)
        inputs = (POSE if pose == "axes" else POSE_RPY) + tuple(
            f"{p}_{a}" for p in self.points for a in "xyz")
        outputs = tuple(f"{p}_{o}" for p in self.points for o in PER_POINT)
        super().__init__(name, sensor_inputs=inputs, sensor_outputs=outputs, **parameters)
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.seed)

    def parameters_changed(self, name: str) -> None:
        if name == "seed":
            self.reset()

    def sense(self) -> None:
        si = self.si
        position = si[0:3]
        if self.pose == "rpy":
            forward, raw_up = _rpy_axes(float(si[3]), float(si[4]), float(si[5]))
        else:
            forward, raw_up = _unit(si[3:6], (1.0, 0.0, 0.0)), si[6:9]
        up = _unit(raw_up - np.dot(raw_up, forward) * forward, (0.0, 0.0, 1.0))
        first = self._first
        left = np.cross(up, forward)
        half_h = math.radians(self.fov_h_deg) / 2.0
        half_v = math.radians(self.fov_v_deg) / 2.0
        noise_px = self.sigma_px / self.focal_px
        so = self.so
        for k in range(len(self.points)):
            rel = si[first + 3 * k: first + 3 + 3 * k] - position
            depth = float(np.dot(rel, forward))
            lateral = float(np.dot(rel, left))
            vertical = float(np.dot(rel, up))
            base = 6 * k
            azimuth = math.atan2(lateral, depth)
            elevation = math.atan2(vertical, math.hypot(depth, lateral))
            visible = (self.min_range <= depth <= self.max_range and abs(azimuth) <= half_h
                       and abs(elevation) <= half_v)
            if visible and self.occluders:
                target = position + rel
                visible = not any(blocks(shape, position, target) for shape in self.occluders)
            draws = self.rng.standard_normal(3)
            dropped = self.rng.random() < self.dropout
            if not visible or dropped:
                so[base] = 0.0
                continue
            d = depth + draws[0] * depth * depth * noise_px / self.baseline
            lat = lateral + draws[1] * depth * noise_px
            ver = vertical + draws[2] * depth * noise_px
            measured = position + d * forward + lat * left + ver * up
            so[base:base + 6] = (1.0, measured[0], measured[1], measured[2],
                                 math.atan2(lat, d), math.atan2(ver, math.hypot(d, lat)))


def blocks(shape: Box | Circle, start: np.ndarray, end: np.ndarray) -> bool:
    """True if the segment start -> end passes through the shape (a box, or a pillar standing
    on the floor up to its height)."""
    d = end - start
    if isinstance(shape, Circle):
        dx, dy = float(d[0]), float(d[1])
        length2 = dx * dx + dy * dy
        t = 0.0 if length2 < 1e-12 else ((shape.x - start[0]) * dx + (shape.y - start[1]) * dy) \
            / length2
        t = min(max(t, 0.0), 1.0)
        px, py, pz = start + t * d
        return math.hypot(px - shape.x, py - shape.y) < shape.radius and 0.0 <= pz <= shape.height
    low = (shape.x - shape.half_x, shape.y - shape.half_y, shape.z - shape.half_z)
    high = (shape.x + shape.half_x, shape.y + shape.half_y, shape.z + shape.half_z)
    t0, t1 = 0.0, 1.0
    for axis in range(3):
        if abs(d[axis]) < 1e-12:
            if not low[axis] <= start[axis] <= high[axis]:
                return False
            continue
        a = (low[axis] - start[axis]) / d[axis]
        b = (high[axis] - start[axis]) / d[axis]
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
        if t0 > t1:
            return False
    return True


def _rpy_axes(roll: float, pitch: float, yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """World x and z axes of a frame with URDF RPY (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    forward = np.array([cy * cp, sy * cp, -sp])
    up = np.array([cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr])
    return forward, up


def _unit(v: np.ndarray, fallback: tuple[float, float, float]) -> np.ndarray:
    norm = float(np.linalg.norm(v))
    if norm < 1e-9:
        return np.array(fallback)
    return np.asarray(v, dtype=float) / norm
