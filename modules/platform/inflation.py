"""Inflation of an occupancy grid by a footprint's clearance, kept up to date incrementally.

A cell is free for a round footprint when no occupied cell centre lies within `clearance` of
its centre and the map edge is farther than that. Rather than recomputing distances whenever
the grid changes, each cell counts the occupied cells within reach: a cell that becomes
occupied adds one over a precomputed disc of cells around it, a cleared one takes one off, and
free is count == 0. A newly seen obstacle therefore costs a few small numpy operations per
changed cell, on the square around it.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .occupancy_grid import OccupancyGrid


class Inflation:
    """Where a footprint needing `clearance` may stand on `grid` (the boolean array `free`)."""

    MANY = 64  # more changed cells than this at once: recount everything (one bincount)

    def __init__(self, grid: OccupancyGrid, clearance: float):
        self.grid = grid
        self.clearance = float(clearance)
        res = grid.resolution
        reach = int(math.floor(self.clearance / res))
        di, dj = np.mgrid[-reach:reach + 1, -reach:reach + 1]
        disc = np.hypot(di, dj) * res <= self.clearance
        self._radius = reach
        self._disc = disc.astype(np.int32)  # one cell's stamp on the counts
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
        self._count, self._free = self.count.ravel(), self.free.ravel()  # flat views
        self._inside_flat = self._inside.ravel()
        self.rebuild()

    def rebuild(self) -> None:
        """Recount from the grid's current occupancy (after a reset)."""
        self.count[:] = 0
        cells = self._reach(np.flatnonzero(self.grid.occupied))
        self._count += np.bincount(cells, minlength=self._count.size).astype(np.int32)
        np.logical_and(self.count == 0, self._inside, out=self.free)

    def update(self, occupied: np.ndarray, cleared: np.ndarray) -> None:
        """Cells (flat indices) that became occupied and that became free: the disc of counts
        around each changes, and `free` with it inside the disc's square."""
        if occupied.size + cleared.size > self.MANY:
            self.rebuild()
            return
        grid, r, disc = self.grid, self._radius, self._disc
        for cells, sign in ((occupied, 1), (cleared, -1)):
            for cell in cells.tolist():
                i, j = divmod(cell, grid.ny)
                i0, i1 = max(i - r, 0), min(i + r + 1, grid.nx)
                j0, j1 = max(j - r, 0), min(j + r + 1, grid.ny)
                window = self.count[i0:i1, j0:j1]
                stamp = disc[i0 - i + r:i1 - i + r, j0 - j + r:j1 - j + r]
                if sign > 0:
                    window += stamp
                else:
                    window -= stamp
                np.logical_and(window == 0, self._inside[i0:i1, j0:j1],
                               out=self.free[i0:i1, j0:j1])

    def _reach(self, cells: np.ndarray) -> np.ndarray:
        """Flat indices of every grid cell within the clearance of one of `cells` (with
        repeats where discs overlap)."""
        grid = self.grid
        i, j = np.divmod(cells.astype(np.intp), grid.ny)
        ii = i[:, None] + self._di[None, :]
        jj = j[:, None] + self._dj[None, :]
        keep = (ii >= 0) & (ii < grid.nx) & (jj >= 0) & (jj < grid.ny)
        return (ii * grid.ny + jj)[keep]
