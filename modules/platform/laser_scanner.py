"""Simulated planar laser scanner (Sick-like): ranges from ray casting the world's obstacles.

`world` is the simulation's truth, not the robot's map: every shape in it reflects, including
people and obstacles the robot was never told about. The scanner is mounted on the platform at
a pose (x, y, yaw) in the base frame. Noise is Gaussian with a fixed seed, so simulated runs
repeat exactly.
"""

from __future__ import annotations

import math

import numpy as np

from .obstacle_map import ObstacleMap


class LaserScanner:
    def __init__(
        self,
        world: ObstacleMap,
        mount: tuple[float, float, float] = (0.3, 0.0, 0.0),
        *,
        fov: float = math.pi,
        beams: int = 37,
        max_range: float = 8.0,
        noise: float = 0.0,
        seed: int = 0,
    ):
        self.world = world
        self.mount = tuple(float(m) for m in mount)
        self.beam_angles = np.linspace(-0.5 * fov, 0.5 * fov, beams)  # in the scanner frame
        self._cos = np.cos(self.beam_angles + self.mount[2])
        self._sin = np.sin(self.beam_angles + self.mount[2])
        self.max_range = float(max_range)
        self.noise = float(noise)
        self._rng = np.random.default_rng(seed)

    def beams(self, x: float, y: float, theta: float
              ) -> tuple[tuple[float, float], np.ndarray, np.ndarray]:
        """The scanner's origin and its beams' unit directions (dx, dy) in the world for the
        base pose (x, y, theta): where a scan's ranges start and point."""
        mx, my, _ = self.mount
        c, s = math.cos(theta), math.sin(theta)
        origin = (x + c * mx - s * my, y + s * mx + c * my)
        # beams fixed on the platform: rotate their precomputed directions by the heading
        return origin, c * self._cos - s * self._sin, s * self._cos + c * self._sin

    def scan(self, x: float, y: float, theta: float) -> np.ndarray:
        """Ranges (m) of every beam for the base pose (x, y, theta) in the world."""
        origin, dx, dy = self.beams(x, y, theta)
        ranges = self.world.raycast_directions(origin, dx, dy, self.max_range)
        if self.noise > 0.0:
            ranges = ranges + self.noise * self._rng.standard_normal(ranges.size)
        return np.clip(ranges, 0.0, self.max_range)
