"""LaserSensor: a simulated laser scanner on the platform as a module.

Sensor outputs: `range_00 ... range_<n-1>` (m, beams from right to left across the field of
view), `min_range` (m, whole scan) and `cone_min` (m, nearest return within +-`cone` of the
scanner's axis: what a base driving toward that side must watch).
"""

from __future__ import annotations

import math

import numpy as np

from mcaframe import Module, Parameter

from .laser_scanner import LaserScanner


class LaserSensor(Module):
    cone = Parameter(math.radians(35.0), range=(0.0, math.pi), doc="half-angle of cone_min")

    def __init__(self, name: str, scanner: LaserScanner, **parameter_values):
        self.scanner = scanner
        n = len(scanner.beam_angles)
        super().__init__(
            name,
            sensor_inputs=("base_x", "base_y", "base_theta"),
            sensor_outputs=[f"range_{k:02d}" for k in range(n)] + ["min_range", "cone_min"],
            **parameter_values,
        )
        self._n = n
        self._cone_mask = np.abs(scanner.beam_angles) <= self.cone

    def parameters_changed(self, name: str) -> None:
        if name == "cone":
            self._cone_mask = np.abs(self.scanner.beam_angles) <= self.cone

    def sense(self) -> None:
        si = self.si
        ranges = self.scanner.scan(si[0], si[1], si[2])
        so = self.so
        n = self._n
        so[:n] = ranges
        so[n] = ranges.min()
        so[n + 1] = ranges[self._cone_mask].min() if self._cone_mask.any() else ranges.min()
