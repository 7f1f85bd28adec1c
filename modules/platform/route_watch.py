"""Geometry of a route on a changing map: what is left of it, where new obstacles cut it, and
how a base that kept driving joins a route planned from where it was.

Plain functions over (K x 2) polylines, used by the Navigator each time its map changes.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .occupancy_grid import points_to_segment


def remaining_route(path: np.ndarray, segment: int, x: float, y: float) -> np.ndarray:
    """The rest of `path` for a base at (x, y) on segment `segment`: from the foot point of
    the base on that segment to the goal (the planned line, not the base's tracking error)."""
    if len(path) < 2:
        return np.asarray(path, dtype=float).reshape(-1, 2)
    k = min(max(segment, 0), len(path) - 2)
    a, b = path[k], path[k + 1]
    ab = b - a
    t = float(np.clip(((x - a[0]) * ab[0] + (y - a[1]) * ab[1])
                      / max(float(ab @ ab), 1e-12), 0.0, 1.0))
    return np.vstack((a + t * ab, path[k + 1:]))


def first_conflict(polyline: np.ndarray, points: np.ndarray, limit: float) -> float | None:
    """Distance along `polyline` to where it first comes closer than `limit` to one of
    `points` (how far a base can still follow it), or None if it never does."""
    if len(points) == 0 or len(polyline) < 2:
        return None
    near = np.all((points >= polyline.min(axis=0) - limit)
                  & (points <= polyline.max(axis=0) + limit), axis=1)
    if not near.any():  # the usual case: what changed is nowhere near the route
        return None
    points = points[near]
    along = 0.0
    for a, b in zip(polyline[:-1], polyline[1:], strict=True):
        d = points_to_segment(points, a[0], a[1], b[0], b[1])
        close = d < limit
        length = float(np.hypot(*(b - a)))
        if close.any():
            ab = b - a
            p = points[close]
            t = np.clip(((p[:, 0] - a[0]) * ab[0] + (p[:, 1] - a[1]) * ab[1])
                        / max(length * length, 1e-12), 0.0, 1.0)
            # the footprint must stop `limit` short of the nearest such point
            reach = t * length - np.sqrt(np.maximum(limit * limit - d[close] ** 2, 0.0))
            return max(along + float(reach.min()), 0.0)
        along += length
    return None


def join_route(waypoints: np.ndarray, x: float, y: float,
               clear: Callable[[np.ndarray, np.ndarray], bool]) -> np.ndarray:
    """`waypoints` planned from an earlier pose, starting at (x, y) instead: straight to the
    farthest waypoint `clear(here, waypoint)` allows, else back via the plan's start."""
    here = np.array([x, y], dtype=float)
    if len(waypoints) < 2 or float(np.hypot(*(here - waypoints[0]))) <= 0.02:
        return waypoints
    for k in range(len(waypoints) - 1, 0, -1):
        if clear(here, waypoints[k]):
            return np.vstack((here, waypoints[k:]))
    return np.vstack((here, waypoints))
