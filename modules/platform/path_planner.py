"""Collision-free paths for a round footprint on a map: A* on an inflated grid, then shortcut
smoothing checked against the map's own geometry (the exact shapes of an `ObstacleMap`, the
occupied cell centres of the robot's `OccupancyGrid`).

Why a grid and A*: it is complete on the grid (finds a path if one exists at that resolution),
simple to verify, and fast enough on a room-sized map. The grid is inflated by the footprint
radius plus a safety margin, so any path through free cells keeps the footprint off obstacles;
smoothing only keeps a shortcut if the exact clearance along it stays above the same bound.

The search can run a bounded number of expansions per call (`PathSearch.advance`), so a
controller cycle never blocks on planning.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from .obstacle_map import ObstacleMap

SQRT2 = math.sqrt(2.0)
NEIGHBOURS = [
    (1, 0, 1.0), (-1, 0, 1.0), (0, 1, 1.0), (0, -1, 1.0),
    (1, 1, SQRT2), (1, -1, SQRT2), (-1, 1, SQRT2), (-1, -1, SQRT2),
]


class PlanStatus(IntEnum):
    RUNNING = 0
    FOUND = 1
    NO_PATH = -1  # goal (or start) not reachable without touching an obstacle


@dataclass(frozen=True)
class PlanResult:
    status: PlanStatus
    waypoints: np.ndarray  # K x 2, start first, goal last (empty unless FOUND)
    reason: str = ""

    @property
    def length(self) -> float:
        if len(self.waypoints) < 2:
            return 0.0
        return float(np.sum(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1)))


class GridPlanner:
    """The inflated grid of one map (an `ObstacleMap` or an `OccupancyGrid`) for one footprint:
    build once, `refresh()` when the map changed, plan often."""

    def __init__(
        self,
        obstacles: ObstacleMap,
        footprint_radius: float,
        margin: float = 0.08,
        resolution: float = 0.1,
    ):
        self.obstacles = obstacles
        self.clearance = float(footprint_radius + margin)
        self.footprint_radius = float(footprint_radius)
        self.resolution = float(resolution)
        x0, y0, _, _ = obstacles.bounds
        self.origin = np.array([x0, y0])
        self._version: int | None = None
        self.refresh()

    def refresh(self) -> bool:
        """Take over the map's current state (an occupancy grid changes as the robot sees);
        True if it had changed. A search keeps the grid it started on."""
        if self.obstacles.version == self._version:
            return False
        self._version = self.obstacles.version
        self.free = self.obstacles.free_cells(self.clearance, self.resolution)
        self.nx, self.ny = self.free.shape
        self._free_rows = self.free.tolist()  # nested lists: fast scalar lookups in A*
        return True

    def cell(self, point) -> tuple[int, int]:
        c = np.round((np.asarray(point, dtype=float) - self.origin) / self.resolution)
        return int(c[0]), int(c[1])

    def centre(self, cell: tuple[int, int]) -> np.ndarray:
        return self.origin + self.resolution * np.asarray(cell, dtype=float)

    def point_clear(self, point) -> bool:
        return bool(self.obstacles.distance([point])[0] > self.clearance)

    def search(self, start, goal) -> PathSearch:
        return PathSearch(self, np.asarray(start, dtype=float), np.asarray(goal, dtype=float))

    def plan(self, start, goal) -> PlanResult:
        search = self.search(start, goal)
        while True:
            result = search.advance(100000)
            if result.status != PlanStatus.RUNNING:
                return result

    def smooth(self, points: np.ndarray) -> np.ndarray:
        """Greedy shortcutting: from each kept point, go as far along the path as stays clear.

        Extends forward (O(path length) checks) rather than searching back from the end, so
        the work at the end of a search stays bounded.
        """
        kept = [points[0]]
        i = 0
        clear = self.obstacles.segment_clear
        while i < len(points) - 1:
            j = i + 1
            while j + 1 < len(points) and clear(points[i], points[j + 1], self.clearance):
                j += 1
            kept.append(points[j])
            i = j
        return np.array(kept)


class PathSearch:
    """A* over the planner's grid, resumable so each call does bounded work."""

    def __init__(self, planner: GridPlanner, start: np.ndarray, goal: np.ndarray):
        self.planner = planner
        self.start = start
        self.goal = goal
        self.expansions = 0
        self._free, self._rows = planner.free, planner._free_rows  # this search's grid
        self._done: PlanResult | None = None
        self._smoothing: np.ndarray | None = None
        if not planner.point_clear(goal):
            self._done = PlanResult(PlanStatus.NO_PATH, np.zeros((0, 2)),
                                    f"goal ({goal[0]:.2f}, {goal[1]:.2f}) is within "
                                    f"{planner.clearance:.2f} m of an obstacle or the map edge")
            return
        if planner.obstacles.segment_clear(start, goal, planner.clearance):
            self._done = PlanResult(PlanStatus.FOUND, np.array([start, goal]))
            return
        self._start_cell = self._nearest_free(planner.cell(start))
        self._goal_cell = planner.cell(goal)
        if self._start_cell is None or not self._in_free(self._goal_cell):
            self._done = PlanResult(PlanStatus.NO_PATH, np.zeros((0, 2)),
                                    "no free grid cell next to the start or goal")
            return
        self._open: list = [(self._h(self._start_cell), 0.0, self._start_cell)]
        self._g = {self._start_cell: 0.0}
        self._parent: dict = {self._start_cell: None}
        self._closed: set = set()

    def _in_free(self, c) -> bool:
        p = self.planner
        return 0 <= c[0] < p.nx and 0 <= c[1] < p.ny and bool(self._free[c])

    def _nearest_free(self, c):
        # a robot that starts a little inside the inflation zone may still leave it
        if self._in_free(c):
            return c
        for r in range(1, 4):
            for dx in range(-r, r + 1):
                for dy in range(-r, r + 1):
                    cand = (c[0] + dx, c[1] + dy)
                    if self._in_free(cand):
                        return cand
        return None

    def _h(self, c) -> float:
        dx = abs(c[0] - self._goal_cell[0])
        dy = abs(c[1] - self._goal_cell[1])
        return (max(dx, dy) - min(dx, dy)) + SQRT2 * min(dx, dy)

    SEGMENT_CHECK_COST = 30  # work units of one exact segment check (one expansion = 1)

    def advance(self, max_expansions: int) -> PlanResult:
        """Up to `max_expansions` units of work: A* expansions, then shortcut checks."""
        if self._done is not None:
            return self._done
        budget = int(max_expansions)
        if self._smoothing is None:
            self._expand(budget)  # smoothing starts in the next call, with a fresh budget
            return self._done or PlanResult(PlanStatus.RUNNING, np.zeros((0, 2)))
        self._smooth(budget)
        return self._done or PlanResult(PlanStatus.RUNNING, np.zeros((0, 2)))

    def _expand(self, budget: int) -> int:
        open_, g, parent, closed = self._open, self._g, self._parent, self._closed
        p = self.planner
        free, nx, ny = self._rows, p.nx, p.ny
        while budget > 0:
            budget -= 1
            if not open_:
                self._done = PlanResult(PlanStatus.NO_PATH, np.zeros((0, 2)),
                                        "every route to the goal passes too close to obstacles")
                return budget
            _, gc, cur = heapq.heappop(open_)
            if cur in closed:
                continue
            closed.add(cur)
            self.expansions += 1
            if cur == self._goal_cell:
                self._start_smoothing(cur)
                return budget
            cx, cy = cur
            for dx, dy, cost in NEIGHBOURS:
                x, y = cx + dx, cy + dy
                if not (0 <= x < nx and 0 <= y < ny) or not free[x][y]:
                    continue
                n = (x, y)
                if n in closed:
                    continue
                if dx and dy and not (free[x][cy] and free[cx][y]):
                    continue  # no corner cutting
                ng = gc + cost
                if ng < g.get(n, math.inf):
                    g[n] = ng
                    parent[n] = cur
                    heapq.heappush(open_, (ng + self._h(n), ng, n))
        return budget

    def _start_smoothing(self, cell) -> None:
        cells = []
        while cell is not None:
            cells.append(cell)
            cell = self._parent[cell]
        cells.reverse()
        p = self.planner
        inner = p.origin + p.resolution * np.array(cells[1:-1], dtype=float).reshape(-1, 2)
        self._smoothing = np.vstack((self.start, inner, self.goal))
        self._kept = [self._smoothing[0]]
        self._from = 0  # index of the last kept point
        self._reach = 1  # farthest index known visible from it

    def _smooth(self, budget: int) -> None:
        """Greedy shortcutting, resumable: from the last kept point go as far along the path
        as the exact clearance allows (forward extension: O(path length) checks)."""
        points = self._smoothing
        last = len(points) - 1
        clear = self.planner.obstacles.segment_clear
        clearance = self.planner.clearance
        while budget > 0:
            if self._from >= last:
                self._done = PlanResult(PlanStatus.FOUND, np.array(self._kept))
                return
            nxt = self._reach + 1
            if nxt <= last:
                budget -= self.SEGMENT_CHECK_COST
                if clear(points[self._from], points[nxt], clearance):
                    self._reach = nxt
                    continue
            self._kept.append(points[self._reach])
            self._from = self._reach
            self._reach = self._from + 1
