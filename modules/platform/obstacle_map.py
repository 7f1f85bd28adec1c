"""A 2D map of known obstacles: circles and convex polygons (boxes, walls) in the world plane.

One geometric description serves three users: the planner (clearance of a footprint), the path
checker (is a straight segment clear) and the simulated laser scanner (ray casting). All queries
are vectorised over points/rays and over every obstacle edge at once.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

from mcaframe.errors import MCAFrameError

_min_reduce = np.minimum.reduce  # ndarray.min() without its Python-level wrapper


class MapError(MCAFrameError):
    """An obstacle map is malformed (degenerate polygon, negative radius, empty bounds)."""


class ObstacleMap:
    """Known obstacles plus the rectangular area the robot may use (`bounds`)."""

    def __init__(self, bounds: tuple[float, float, float, float] = (-5.0, -5.0, 5.0, 5.0)):
        x0, y0, x1, y1 = (float(b) for b in bounds)
        if x1 <= x0 or y1 <= y0:
            raise MapError(f"map bounds {bounds} are empty (need xmin < xmax, ymin < ymax)")
        self.bounds = (x0, y0, x1, y1)
        self.circles: list[tuple[float, float, float]] = []
        self.polygons: list[np.ndarray] = []
        self._compiled = False
        self.version = 0  # bumped on every change: users cache results per version

    # building ----------------------------------------------------------------------------
    def add_circle(self, x: float, y: float, radius: float) -> ObstacleMap:
        if radius <= 0:
            raise MapError(f"circle obstacle at ({x}, {y}) has radius {radius} <= 0")
        self.circles.append((float(x), float(y), float(radius)))
        self._changed()
        return self

    def move_circle(self, index: int, x: float, y: float, radius: float | None = None) -> None:
        """Move circle obstacle `index` (e.g. a person the world simulation walks around)."""
        old = self.circles[index]
        circle = (float(x), float(y), float(old[2] if radius is None else radius))
        self.circles[index] = circle
        self.version += 1
        if self._compiled:  # the polygons' compiled edges stay valid: update the circle only
            self._c[index] = circle

    def _changed(self) -> None:
        self._compiled = False
        self.version += 1

    def add_polygon(self, vertices: Sequence[Sequence[float]]) -> ObstacleMap:
        """A convex polygon, vertices in either winding order."""
        v = np.asarray(vertices, dtype=float)
        if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
            raise MapError(f"polygon obstacle needs >= 3 (x, y) vertices, got {v.tolist()}")
        area = 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
        if abs(area) < 1e-12:
            raise MapError(f"polygon obstacle {v.tolist()} has no area")
        if area < 0:
            v = v[::-1].copy()
        self.polygons.append(v)
        self._changed()
        return self

    def add_box(self, cx: float, cy: float, length: float, width: float, yaw: float = 0.0):
        """A rectangle centred at (cx, cy), `length` along its yaw direction."""
        c, s = math.cos(yaw), math.sin(yaw)
        hl, hw = 0.5 * length, 0.5 * width
        corners = [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw)]
        return self.add_polygon([(cx + c * a - s * b, cy + s * a + c * b) for a, b in corners])

    def add_walls(self, thickness: float = 0.1) -> ObstacleMap:
        """Walls just inside the bounds, so the laser sees a closed room."""
        x0, y0, x1, y1 = self.bounds
        t = thickness
        self.add_box(0.5 * (x0 + x1), y0 + t / 2, x1 - x0, t)
        self.add_box(0.5 * (x0 + x1), y1 - t / 2, x1 - x0, t)
        self.add_box(x0 + t / 2, 0.5 * (y0 + y1), t, y1 - y0)
        self.add_box(x1 - t / 2, 0.5 * (y0 + y1), t, y1 - y0)
        return self

    def keep_first(self, circles: int, polygons: int) -> None:
        """Drop every circle and polygon added after the first `circles` and `polygons` (a
        simulated world going back to its start)."""
        del self.circles[circles:]
        del self.polygons[polygons:]
        self._changed()

    def copy(self) -> ObstacleMap:
        other = ObstacleMap(self.bounds)
        other.circles = list(self.circles)
        other.polygons = [p.copy() for p in self.polygons]
        return other

    def _compile(self) -> None:
        starts, ends, first = [], [], []
        count = 0
        for poly in self.polygons:
            starts.append(poly)
            ends.append(np.roll(poly, -1, axis=0))
            first.append(count)
            count += len(poly)
        self._a = np.concatenate(starts) if starts else np.zeros((0, 2))
        self._b = np.concatenate(ends) if ends else np.zeros((0, 2))
        self._ab = self._b - self._a
        self._ab2 = np.einsum("ei,ei->e", self._ab, self._ab)
        self._first_edge = np.array(first, dtype=np.intp)  # polygons' edges are contiguous
        self._c = np.array(self.circles, dtype=float).reshape(-1, 3)
        self._compiled = True

    # queries -----------------------------------------------------------------------------
    def free_cells(self, clearance: float, resolution: float) -> np.ndarray:
        """Grid of cells `resolution` apart from the bounds' lower corner: True where every
        obstacle and the map edge are farther than `clearance` from the cell centre."""
        x0, y0, x1, y1 = self.bounds
        nx = int(math.floor((x1 - x0) / resolution)) + 1
        ny = int(math.floor((y1 - y0) / resolution)) + 1
        ix, iy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
        centres = np.array([x0, y0]) + resolution * np.stack((ix.ravel(), iy.ravel()), axis=1)
        return (self.distance(centres) > clearance).reshape(nx, ny)

    def distance(self, points: Iterable, *, bounds: bool = True) -> np.ndarray:
        """Distance from each point to the nearest obstacle surface; 0 inside an obstacle.

        Leaving the map bounds counts as touching an obstacle, too (unless `bounds` is False:
        then only the shapes count, inf without any).
        """
        if not self._compiled:
            self._compile()
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        x0, y0, x1, y1 = self.bounds
        if bounds:
            best = np.minimum.reduce(
                [p[:, 0] - x0, x1 - p[:, 0], p[:, 1] - y0, y1 - p[:, 1]]
            )
            best = np.maximum(best, 0.0)
        else:
            best = np.full(len(p), np.inf)
        if len(self._c):
            d = np.hypot(p[:, None, 0] - self._c[None, :, 0], p[:, None, 1] - self._c[None, :, 1])
            best = np.minimum(best, np.maximum(d - self._c[None, :, 2], 0.0).min(axis=1))
        if len(self._a):
            ab = self._ab  # E x 2
            ap = p[:, None, :] - self._a[None, :, :]  # N x E x 2
            t = np.clip(np.einsum("nei,ei->ne", ap, ab) / self._ab2, 0.0, 1.0)
            closest = ap - t[..., None] * ab[None]
            d = np.sqrt(np.einsum("nei,nei->ne", closest, closest))
            # inside a convex polygon (counter-clockwise): left of every one of its edges;
            # a point is outside polygon k iff it is right of at least one of k's edges
            right_of = ab[None, :, 0] * ap[..., 1] - ab[None, :, 1] * ap[..., 0] < 0.0
            outside = np.logical_or.reduceat(right_of, self._first_edge, axis=1)
            best = np.minimum(best, np.where(outside, np.minimum.reduceat(d, self._first_edge,
                                                                          axis=1), 0.0).min(axis=1))
        return best

    def point_distance(self, x: float, y: float, reach: float | None = None) -> float:
        """`distance` of one point, with fewer array operations (a per-cycle query). `reach`
        (a hint of how far the nearest obstacle is, for maps that search) is not needed."""
        if not self._compiled:
            self._compile()
        x0, y0, x1, y1 = self.bounds
        best = min(x - x0, x1 - x, y - y0, y1 - y)
        if best <= 0.0:
            return 0.0
        if len(self._c):
            c = self._c
            best = min(best, float((np.hypot(x - c[:, 0], y - c[:, 1]) - c[:, 2]).min()))
        if len(self._a):
            ap = np.array((x, y)) - self._a
            t = np.clip((ap * self._ab).sum(axis=1) / self._ab2, 0.0, 1.0)
            closest = ap - t[:, None] * self._ab
            d = np.hypot(closest[:, 0], closest[:, 1])
            right_of = self._ab[:, 0] * ap[:, 1] < self._ab[:, 1] * ap[:, 0]
            outside = np.logical_or.reduceat(right_of, self._first_edge)
            if not outside.all():
                return 0.0
            best = min(best, float(_min_reduce(d)))
        return max(best, 0.0)

    def segment_clear(self, p, q, clearance: float) -> bool:
        """True if every point of segment p-q keeps more than `clearance` from every obstacle."""
        return self.segment_distance(p, q) > clearance

    def segment_distance(self, p, q) -> float:
        """Smallest distance between segment p-q and any obstacle (or the map edge); 0 if the
        segment touches one. Exact, and the same cost for a long segment as for a short one."""
        if not self._compiled:
            self._compile()
        px, py = float(p[0]), float(p[1])
        qx, qy = float(q[0]), float(q[1])
        x0, y0, x1, y1 = self.bounds
        # the bounds are convex: the distance to their edges is smallest at an end point
        best = min(px - x0, x1 - px, py - y0, y1 - py, qx - x0, x1 - qx, qy - y0, y1 - qy)
        if best <= 0.0:
            return 0.0
        dx, dy = qx - px, qy - py
        length2 = dx * dx + dy * dy
        if len(self._c):
            c = self._c
            cx, cy = c[:, 0] - px, c[:, 1] - py
            t = np.clip((cx * dx + cy * dy) / length2, 0.0, 1.0) if length2 > 0 else 0.0 * cx
            d = np.hypot(cx - t * dx, cy - t * dy) - c[:, 2]
            best = min(best, float(d.min()))
            if best <= 0.0:
                return 0.0
        if len(self._a):
            a, e = self._a, self._ab
            # proper crossing of p-q with an edge a-b: the end points lie on opposite sides
            apx, apy = px - a[:, 0], py - a[:, 1]
            aqx, aqy = qx - a[:, 0], qy - a[:, 1]
            side_p = e[:, 0] * apy - e[:, 1] * apx
            side_q = e[:, 0] * aqy - e[:, 1] * aqx
            side_a = dx * (a[:, 1] - py) - dy * (a[:, 0] - px)
            side_b = dx * (a[:, 1] + e[:, 1] - py) - dy * (a[:, 0] + e[:, 0] - px)
            if np.any((side_p * side_q <= 0.0) & (side_a * side_b <= 0.0)):
                return 0.0
            # otherwise the closest pair involves an end point: p or q to the edges...
            d = np.minimum(_point_segment(apx, apy, e), _point_segment(aqx, aqy, e))
            # ... or an edge's end point to p-q
            if length2 > 0:
                for ex, ey in ((a[:, 0], a[:, 1]), (a[:, 0] + e[:, 0], a[:, 1] + e[:, 1])):
                    rx, ry = ex - px, ey - py
                    t = np.clip((rx * dx + ry * dy) / length2, 0.0, 1.0)
                    d = np.minimum(d, np.hypot(rx - t * dx, ry - t * dy))
            best = min(best, float(d.min()))
            if self.point_distance(px, py) <= 0.0:  # inside a polygon without crossing it
                return 0.0
        return max(best, 0.0)

    def raycast(self, origin, angles: np.ndarray, max_range: float) -> np.ndarray:
        """Range along each ray from `origin` to the first obstacle surface (or max_range)."""
        return self.raycast_directions(origin, np.cos(angles), np.sin(angles), max_range)

    def raycast_directions(self, origin, dx: np.ndarray, dy: np.ndarray,
                           max_range: float) -> np.ndarray:
        """`raycast` with unit direction components given (a scanner rotates fixed beams)."""
        if not self._compiled:
            self._compile()
        ox, oy = float(origin[0]), float(origin[1])
        best = np.empty(len(dx))
        best.fill(float(max_range))  # np.full, a fraction of its per-call cost
        if len(self._a):
            ex, ey = self._ab[:, 0], self._ab[:, 1]
            aox, aoy = self._a[:, 0] - ox, self._a[:, 1] - oy
            denom = dx[:, None] * ey[None, :] - dy[:, None] * ex[None, :]
            with np.errstate(divide="ignore", invalid="ignore"):
                inv = 1.0 / denom
                t = (aox * ey - aoy * ex)[None, :] * inv
                u = (aox[None, :] * dy[:, None] - aoy[None, :] * dx[:, None]) * inv
            hit = (t >= 0.0) & (u >= 0.0) & (u <= 1.0)
            best = np.minimum(best, _min_reduce(np.where(hit, t, np.inf), axis=1))
        if len(self._c):
            ocx = ox - self._c[:, 0]
            ocy = oy - self._c[:, 1]
            b = dx[:, None] * ocx[None, :] + dy[:, None] * ocy[None, :]  # R x C
            c = ocx * ocx + ocy * ocy - self._c[:, 2] ** 2
            disc = b * b - c[None, :]
            with np.errstate(invalid="ignore"):
                root = np.sqrt(disc)
            t1 = -b - root
            t = np.where(t1 >= 0.0, t1, np.where(c[None, :] < 0.0, 0.0, -b + root))
            t = np.where((disc >= 0.0) & (t >= 0.0), t, np.inf)
            best = np.minimum(best, t.min(axis=1))
        return best


def _point_segment(rx: np.ndarray, ry: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Distance from points at (rx, ry) relative to each edge's start to that edge (vector e)."""
    t = np.clip((rx * e[:, 0] + ry * e[:, 1]) / np.einsum("ei,ei->e", e, e), 0.0, 1.0)
    return np.hypot(rx - t * e[:, 0], ry - t * e[:, 1])
