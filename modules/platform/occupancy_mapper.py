"""OccupancyMapper: enters the lasers' scans into the platform's occupancy grid.

Each scanner's ranges arrive with its scan counter; a scan is integrated once, in the cycle it
was taken, from the base pose it was taken at (the same odometry outputs the scanner read).
The grid itself is shared with the planner, which plans on it; what the module outputs is
what a log or a task needs to see that the map is alive:

Elements: si `base_x, base_y, base_theta`, per scanner `<name>_scans`, `<name>_range_NN`;
so `map_version` (steps whenever a cell changes between free and occupied), `occupied_cells`,
`cells_added` (occupied now, free in the prior map), `cells_cleared` (prior obstacles seen to
be gone), `scans_integrated`.
"""

from __future__ import annotations

from collections.abc import Mapping

from mcaframe import Module, Parameter

from .laser_scanner import LaserScanner
from .occupancy_grid import OccupancyGrid

OUTPUTS = ("map_version", "occupied_cells", "cells_added", "cells_cleared", "scans_integrated")


class OccupancyMapper(Module):
    """Integrates every new laser scan into `grid` (log-odds, free space along the beams)."""

    mapping = Parameter(True, doc="integrate scans; off, the map stays the prior and the "
                                  "lasers only guard the drive")

    def __init__(self, name: str, grid: OccupancyGrid, scanners: Mapping[str, LaserScanner],
                 **parameter_values):
        self.grid = grid
        self.scanners = tuple(scanners.items())
        inputs = ["base_x", "base_y", "base_theta"]
        self._slices = []
        for key, scanner in self.scanners:
            inputs.append(f"{key}_scans")
            first = len(inputs)
            inputs += [f"{key}_range_{k:02d}" for k in range(len(scanner.beam_angles))]
            self._slices.append((first - 1, slice(first, len(inputs))))
        super().__init__(name, sensor_inputs=inputs, sensor_outputs=OUTPUTS,
                         **parameter_values)
        self._init_run_state()

    def _init_run_state(self) -> None:
        self.grid.reset()
        self._seen = [0.0] * len(self.scanners)
        self._counted_at = -1
        self.integrated = 0

    def start(self) -> None:
        self._init_run_state()

    def reset(self) -> None:
        self._init_run_state()

    def sense(self) -> None:
        si = self.si
        grid = self.grid
        x, y, theta = float(si[0]), float(si[1]), float(si[2])
        for k, ((_, scanner), (stamp, ranges)) in enumerate(zip(self.scanners, self._slices,
                                                                strict=True)):
            count = si[stamp]
            if count == self._seen[k]:
                continue
            self._seen[k] = count
            if self.mapping:
                origin, dx, dy = scanner.beams(x, y, theta)
                grid.integrate(origin, dx, dy, si[ranges], scanner.max_range)
                self.integrated += 1
        so = self.so
        if grid.version != self._counted_at:  # counting cells is only worth it on a change
            self._counted_at = grid.version
            so[1], so[2], so[3] = grid.counts()
        so[0] = grid.version
        so[4] = self.integrated
