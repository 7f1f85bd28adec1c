"""The platform's active map: a log-odds occupancy grid, started from a prior obstacle map and
updated from laser scans.

Each square cell holds the log-odds that it is occupied. A scan lowers it in every cell a beam
crossed (free space: the beam went through) and raises it in the cell of the return
(something reflected there); values are clamped, so the map changes its mind after a bounded
number of contrary scans: an obstacle that appears is entered within a few scans, one that is
taken away (a person who walked on) is cleared again. The prior map sets the starting values:
its obstacles confidently occupied, every other cell believed free.

For planning, the centres of the occupied cells are the obstacles. The grid answers the same
queries as `ObstacleMap` (`distance`, `point_distance`, `segment_distance`, `segment_clear`,
`free_cells`, `version`), so the planner and the navigator use either map. Every surface point
of a mapped obstacle lies within half a cell diagonal of an occupied centre (0.035 m for 5 cm
cells): the planner's safety margin must cover that.

A scan costs a fixed number of numpy operations over all samples of all beams (one sample per
cell length along each beam), not a Python loop per beam or per cell; planner inflation is kept
up to date cell by cell (`Inflation`), so a change costs what changed.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from .inflation import Inflation
from .obstacle_map import MapError, ObstacleMap

_min_reduce = np.minimum.reduce


@dataclass(frozen=True)
class LogOdds:
    """The sensor model in log-odds units (ln(p / (1 - p)))."""

    hit: float = 0.85  # added in the cell of a return
    miss: float = 0.4  # taken off every cell a beam crossed
    low: float = -2.0  # clamps: how sure the map may become either way
    high: float = 3.5
    prior_occupied: float = 3.5  # start value of the prior map's obstacles
    prior_free: float = -1.0  # start value of every other cell
    threshold: float = 0.0  # occupied above this (p > 0.5)

    def check(self) -> None:
        if not self.low < self.threshold < self.high:
            raise MapError(f"log-odds clamps {self.low}..{self.high} must enclose the "
                           f"threshold {self.threshold}")
        if self.hit <= 0.0 or self.miss <= 0.0:
            raise MapError(f"log-odds hit {self.hit} and miss {self.miss} must be > 0")
        for name in ("prior_occupied", "prior_free"):
            value = getattr(self, name)
            if not self.low <= value <= self.high:
                raise MapError(f"log-odds {name} {value} is outside the clamps "
                               f"{self.low}..{self.high}")


class OccupancyGrid:
    """Log-odds occupancy over the rectangle `bounds`, cell centres at bounds' corner + k * res."""

    def __init__(self, prior: ObstacleMap, resolution: float = 0.05,
                 log_odds: LogOdds | None = None, history: int = 512):
        if not 0.0 < resolution <= 1.0:
            raise MapError(f"occupancy grid resolution {resolution} m is outside (0, 1]")
        self.log_odds = log_odds or LogOdds()
        self.log_odds.check()
        self.prior = prior
        self.bounds = prior.bounds
        self.resolution = float(resolution)
        x0, y0, x1, y1 = self.bounds
        self.origin = np.array([x0, y0])
        self._ox, self._oy = float(x0), float(y0)
        self.nx = int(math.floor((x1 - x0) / resolution + 1e-9)) + 1
        self.ny = int(math.floor((y1 - y0) / resolution + 1e-9)) + 1
        ix, iy = np.meshgrid(np.arange(self.nx), np.arange(self.ny), indexing="ij")
        self._centres = self.origin + resolution * np.stack((ix.ravel(), iy.ravel()), axis=1)
        # a prior obstacle occupies every cell it reaches into (approximately: the centre is
        # within half a cell diagonal of it), so no surface point is missed
        # (the map's edge is no obstacle cell: queries treat it as one by itself)
        self.prior_occupied = (prior.distance(self._centres, bounds=False)
                               <= 0.5 * math.sqrt(2.0) * resolution).reshape(self.nx, self.ny)
        self.values = np.empty((self.nx, self.ny))
        self.occupied = np.empty((self.nx, self.ny), dtype=bool)
        self._values = self.values.ravel()  # flat views: scans index cells by one number
        self._occupied = self.occupied.ravel()
        self._steps = np.arange(0, dtype=np.intp)  # 0, 1, 2, ...: grown to the largest scan
        self._none = np.zeros(0, dtype=np.intp)
        self._inflations: dict[float, Inflation] = {}
        self._history: deque[np.ndarray] = deque()  # cells that became occupied ...
        self._history_versions: deque[int] = deque()  # ... at these map versions
        self._history_size = int(history)
        self.version = 0
        self.reset()

    @classmethod
    def from_map(cls, prior: ObstacleMap, resolution: float = 0.05, **options) -> OccupancyGrid:
        return cls(prior, resolution, **options)

    def reset(self) -> None:
        """Back to the prior map (a new run starts from what was known before it)."""
        lo = self.log_odds
        self.values[:] = np.where(self.prior_occupied, lo.prior_occupied, lo.prior_free)
        self.occupied[:] = self.values > lo.threshold
        self.version += 1
        self._history.clear()
        self._history_versions.clear()
        self._history_floor = self.version
        self._flat_version = -1
        self.scans = 0
        for inflation in self._inflations.values():
            inflation.rebuild()

    # -- sensor updates ---------------------------------------------------------------------
    def integrate(self, origin: tuple[float, float], dx: np.ndarray, dy: np.ndarray,
                  ranges: np.ndarray, max_range: float, clearing: slice | None = None) -> int:
        """One scan from `origin` along unit directions (dx, dy); returns the cells that
        changed between free and occupied. Ranges at `max_range` are no-return beams: free all
        the way, no hit. `clearing` selects the beams whose free space is entered (default
        all; every return is)."""
        res = self.resolution
        ox, oy = float(origin[0]), float(origin[1])
        x0, y0, x1, y1 = self.bounds
        if not (x0 <= ox <= x1 and y0 <= oy <= y1):
            return 0  # a scanner outside the mapped area maps nothing
        # in cell units, as x + iy (one complex operation does both coordinates); +0.5 so
        # that truncation rounds to the nearest cell centre
        g = complex((ox - x0) / res + 0.5, (oy - y0) / res + 0.5)
        d = dx + 1j * dy
        cells = np.asarray(ranges, dtype=float) / res
        ends = d * cells
        ends += g
        hit = cells < (max_range - 1e-6) / res
        # free space stops one cell short of a return, so the cell of the surface itself is
        # not cleared by its own beam
        free_to = cells - hit
        er, ei = ends.real, ends.imag
        if er.min() <= 0.5 or er.max() >= self.nx - 0.5 or ei.min() <= 0.5 or \
                ei.max() >= self.ny - 0.5:  # a beam leaves the map (no walls): cut it there
            with np.errstate(divide="ignore", invalid="ignore"):  # along an axis: inf
                exit_x = np.abs(np.where(dx > 0.0, x1 - ox, x0 - ox) / dx)
                exit_y = np.abs(np.where(dy > 0.0, y1 - oy, y0 - oy) / dy)
            inside = (np.fmin(exit_x, exit_y) - 1e-9) / res
            np.minimum(free_to, inside, out=free_to)
            hit &= cells <= inside
        np.maximum(free_to, 0.0, out=free_to)
        counts = np.ceil(free_to, out=free_to).astype(np.intp)
        if clearing is not None:
            counts, d = counts[clearing], d[clearing]
        ny = self.ny
        values, occupied, lo = self._values, self._occupied, self.log_odds
        total = int(counts.sum())
        cleared = newly = self._none
        if total:
            # samples k = 0, 1, ... cells along each beam while k < free_to: all beams'
            # samples in one flat array (beam b contributes counts[b] of them)
            if total > len(self._steps):
                self._steps = np.arange(2 * total, dtype=np.intp)
            first = np.cumsum(counts)
            first -= counts
            z = np.repeat(d, counts)
            z *= self._steps[:total] - np.repeat(first, counts)
            z += g
            crossed = z.real.astype(np.intp)
            crossed *= ny
            crossed += z.imag.astype(np.intp)
            v = values[crossed]
            v -= lo.miss
            np.maximum(v, lo.low, out=v)
            values[crossed] = v
            cleared = crossed[occupied[crossed]]  # only these can have turned free
        if hit.any():
            at = ends[hit]
            returns = at.real.astype(np.intp)
            returns *= ny
            returns += at.imag.astype(np.intp)
            v = values[returns]
            v += lo.hit
            np.minimum(v, lo.high, out=v)
            values[returns] = v
            newly = returns[~occupied[returns]]
        self.scans += 1
        if cleared.size:
            cleared = cleared[values[cleared] <= lo.threshold]
        if newly.size:
            newly = newly[values[newly] > lo.threshold]
        if not (cleared.size or newly.size):
            return 0
        cleared, newly = _distinct(cleared), _distinct(newly)
        occupied[cleared] = False
        occupied[newly] = True
        self._changed(newly, cleared)
        return int(cleared.size + newly.size)

    def _changed(self, occupied: np.ndarray, cleared: np.ndarray) -> None:
        self.version += 1
        if occupied.size:
            if len(self._history) == self._history_size:
                self._history.popleft()
                self._history_floor = self._history_versions.popleft()
            self._history.append(occupied)
            self._history_versions.append(self.version)
        for inflation in self._inflations.values():
            inflation.update(occupied, cleared)

    # -- what the map holds -----------------------------------------------------------------
    def cell(self, point) -> tuple[int, int]:
        c = np.floor((np.asarray(point, dtype=float) - self.origin) / self.resolution + 0.5)
        return int(c[0]), int(c[1])

    def centres(self, flat_cells: np.ndarray) -> np.ndarray:
        """World (x, y) of cells given by flat index (row-major, x first)."""
        i, j = np.divmod(np.asarray(flat_cells, dtype=np.intp), self.ny)
        return self.origin + self.resolution * np.stack((i, j), axis=1).astype(float)

    def occupied_since(self, version: int) -> np.ndarray | None:
        """Centres of cells that became occupied after `version` (K x 2), or None when the
        history does not reach back that far (then treat the whole map as new)."""
        if version < self._history_floor:
            return None
        first = bisect_right(self._history_versions, version)
        if first == len(self._history):
            return np.zeros((0, 2))
        cells = [self._history[k] for k in range(first, len(self._history))]
        return self.centres(np.concatenate(cells) if len(cells) > 1 else cells[0])

    def counts(self) -> tuple[int, int, int]:
        """(occupied cells, occupied now but free in the prior, prior obstacles now free)."""
        occ, prior = self.occupied, self.prior_occupied
        return (int(np.count_nonzero(occ)), int(np.count_nonzero(occ & ~prior)),
                int(np.count_nonzero(prior & ~occ)))

    def inflation(self, clearance: float) -> Inflation:
        """Cells farther than `clearance` from every occupied centre and from the map edge,
        kept up to date as the grid changes (one per clearance, shared by its users)."""
        key = round(float(clearance), 9)
        if key not in self._inflations:
            self._inflations[key] = Inflation(self, key)
        return self._inflations[key]

    def free_cells(self, clearance: float, resolution: float) -> np.ndarray:
        """The planner's grid (cells `resolution` apart, an integer multiple of this grid's):
        True where a footprint needing `clearance` may stand."""
        stride = resolution / self.resolution
        if abs(stride - round(stride)) > 1e-6 or round(stride) < 1:
            raise MapError(f"planner resolution {resolution} m is not a whole multiple of the "
                           f"occupancy grid's {self.resolution} m")
        s = int(round(stride))
        return self.inflation(clearance).free[::s, ::s].copy()

    def _band(self, xmin: float, xmax: float) -> tuple[np.ndarray, np.ndarray]:
        """Centres (x, y) of the occupied cells with xmin <= x <= xmax: the candidates of a
        query near there. The occupied cells' flat indices are row-major, so sorted by x:
        a band is one slice of them, found by bisection (refreshed once per map version)."""
        if self._flat_version != self.version:
            self._flat = np.flatnonzero(self._occupied)
            self._flat_version = self.version
        res, ny = self.resolution, self.ny
        i0 = max(math.ceil((xmin - self._ox) / res - 1e-9), 0)
        i1 = math.floor((xmax - self._ox) / res + 1e-9) + 1
        lo, hi = self._flat.searchsorted((i0 * ny, i1 * ny))
        i, j = np.divmod(self._flat[lo:hi], ny)
        return self._ox + res * i, self._oy + res * j

    def _in_occupied(self, x: float, y: float) -> bool:
        res = self.resolution
        i = math.floor((x - self._ox) / res + 0.5)
        j = math.floor((y - self._oy) / res + 0.5)
        return 0 <= i < self.nx and 0 <= j < self.ny and bool(self._occupied[i * self.ny + j])

    # -- the ObstacleMap queries ------------------------------------------------------------
    def distance(self, points: Iterable) -> np.ndarray:
        """Distance from each point to the nearest occupied centre or the map edge; 0 in an
        occupied cell."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        return np.array([self.point_distance(x, y) for x, y in p.tolist()])

    def point_distance(self, x: float, y: float, reach: float | None = None) -> float:
        """`distance` of one point. Looks at the cells within `reach` in x first (default
        0.5 m; a caller that knows roughly how far the nearest obstacle is says so) and widens
        the search only if nothing is that close: exact either way."""
        reach = 0.5 if reach is None else max(float(reach), self.resolution)
        x0, y0, x1, y1 = self.bounds
        best = min(x - x0, x1 - x, y - y0, y1 - y)
        if best <= 0.0 or self._in_occupied(x, y):
            return 0.0
        while True:
            bx, by = self._band(x - reach, x + reach)
            if len(bx):
                best = min(best, float(_min_reduce(np.hypot(bx - x, by - y))))
            if best <= reach or reach >= x1 - x0:
                return best  # the band holds the disc of radius `reach`: nothing else is nearer
            reach *= 2.0

    def segment_clear(self, p, q, clearance: float) -> bool:
        """True if the segment keeps more than `clearance` from every occupied centre and the
        map edge."""
        return self._segment_distance(p, q, clearance) > clearance

    def segment_distance(self, p, q) -> float:
        """Smallest distance between segment p-q and an occupied centre or the map edge."""
        x0, y0, x1, y1 = self.bounds
        return self._segment_distance(p, q, max(x1 - x0, y1 - y0))

    def _segment_distance(self, p, q, reach: float) -> float:
        """Exact below `reach`; at least `reach` otherwise (only cells that close are read)."""
        px, py = float(p[0]), float(p[1])
        qx, qy = float(q[0]), float(q[1])
        x0, y0, x1, y1 = self.bounds
        best = min(px - x0, x1 - px, py - y0, y1 - py, qx - x0, x1 - qx, qy - y0, y1 - qy)
        if best <= 0.0 or self._in_occupied(px, py) or self._in_occupied(qx, qy):
            return 0.0
        bx, by = self._band(min(px, qx) - reach, max(px, qx) + reach)
        if len(bx):
            best = min(best, float(_min_reduce(xy_to_segment(bx, by, px, py, qx, qy))))
        return max(best, 0.0)


def _distinct(cells: np.ndarray) -> np.ndarray:
    """The cells without repeats (a beam crosses a cell more than once; so do beams)."""
    if cells.size <= 64:  # a set beats np.unique's sort by far on the few cells that flip
        return np.fromiter(sorted(set(cells.tolist())), dtype=np.intp)
    return np.unique(cells)


def points_to_segment(points: np.ndarray, px: float, py: float, qx: float,
                      qy: float) -> np.ndarray:
    """Distance of each point (N x 2) to the segment p-q."""
    return xy_to_segment(points[:, 0], points[:, 1], px, py, qx, qy)


def xy_to_segment(xs: np.ndarray, ys: np.ndarray, px: float, py: float, qx: float,
                  qy: float) -> np.ndarray:
    """Distance of each point (xs[k], ys[k]) to the segment p-q."""
    dx, dy = qx - px, qy - py
    rx, ry = xs - px, ys - py
    length2 = dx * dx + dy * dy
    if length2 <= 0.0:
        return np.hypot(rx, ry)
    t = np.clip((rx * dx + ry * dy) / length2, 0.0, 1.0)
    return np.hypot(rx - t * dx, ry - t * dy)
