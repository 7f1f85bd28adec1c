"""Inflation of an occupancy grid by a footprint's clearance, kept up to date incrementally.

A cell is free for a round footprint when no occupied cell centre lies within `clearance` of
its centre and the map edge is farther than that. Rather than recomputing distances whenever
the grid changes, each cell counts the occupied cells within reach: a cell that becomes
occupied adds one over a precomputed disc of cells around it, a cleared one takes one off, and
free is count == 0. A newly seen obstacle therefore costs a few small numpy operations.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .occupancy_grid import OccupancyGrid


class Inflation:
    """Where a footprint needing `clearance` may stand on `grid` (the boolean array `free`)."""

    def __init__(self, grid: OccupancyGrid, clearance: float):
        self.grid = grid
        self.clearance = float(clearance)
        res = grid.resolution
        reach = int(math.floor(self.clearance / res))
        di, dj = np.mgrid[-reach:reach + 1, -reach:reach + 1]
        disc = np.hypot(di, dj) * res <= self.clearance
        self._di = di[disc].astype(np.intp)
        self._dj = dj[disc].astype(np.intp)
        x = grid.origin[0] + res * np.arange(grid.nx)
        y = grid.origin[1] + res * np.arange(grid.ny)
        x0, y0, x1, y1 = grid.bounds
        edge_x = np.minimum(x - x0, x1 - x) > self.clearance
        edge_y = np.minimum(y - y0, y1 - y) > self.clearance
        self._inside = edge_x[:, None] & edge_y[None, :]
        self.count = np.zeros((grid.nx, grid.ny), dtype=np.int32)
        self.free = np.zeros((grid.nx, grid.ny), dtype=bool)
        self.rebuild()

    def rebuild(self) -> None:
        """Recount from the grid's current occupancy (after a reset)."""
        self.count[:] = 0
        self._stamp(np.flatnonzero(self.grid.occupied), 1)
        self._refresh()

    def update(self, occupied: np.ndarray, cleared: np.ndarray) -> None:
        """Cells (flat indices) that became occupied and that became free."""
        if occupied.size:
            self._stamp(occupied, 1)
        if cleared.size:
            self._stamp(cleared, -1)
        self._refresh()

    def _stamp(self, cells: np.ndarray, sign: int) -> None:
        grid = self.grid
        i, j = np.divmod(cells.astype(np.intp), grid.ny)
        ii = i[:, None] + self._di[None, :]
        jj = j[:, None] + self._dj[None, :]
        keep = (ii >= 0) & (ii < grid.nx) & (jj >= 0) & (jj < grid.ny)
        flat = (ii * grid.ny + jj)[keep]
        counts = np.bincount(flat, minlength=self.count.size).reshape(self.count.shape)
        if sign > 0:
            self.count += counts.astype(np.int32)
        else:
            self.count -= counts.astype(np.int32)

    def _refresh(self) -> None:
        np.logical_and(self.count == 0, self._inside, out=self.free)
