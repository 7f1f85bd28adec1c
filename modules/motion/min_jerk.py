"""Minimum-jerk (quintic) trajectories for joint vectors, timed to velocity/acceleration limits.

Minimum jerk is the smoothest rest-to-rest profile and the classic model of human point-to-point
reaching (Flash and Hogan, 1985), which suits a humanoid. A segment may start in motion (the
previous segment's velocity and acceleration), so a new target mid-motion blends without a jump.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from mcaframe.errors import MCAFrameError

# rest-to-rest peaks of s(t) = 10t^3 - 15t^4 + 6t^5 on [0, 1]
PEAK_VELOCITY = 1.875
PEAK_ACCELERATION = 10.0 / math.sqrt(3.0)


class TrajectoryError(MCAFrameError):
    """A trajectory request is invalid (sizes, non-positive limits)."""


def rest_to_rest_duration(distance: np.ndarray, v_max: np.ndarray, a_max: np.ndarray) -> float:
    """Shortest duration for which a rest-to-rest min-jerk move respects both limits per axis."""
    distance = np.abs(distance)
    t_v = PEAK_VELOCITY * distance / v_max
    t_a = np.sqrt(PEAK_ACCELERATION * distance / a_max)
    return float(max(np.max(t_v, initial=0.0), np.max(t_a, initial=0.0)))


class MinJerkSegment:
    """Quintic from (p0, v0, a0) to (p1, 0, 0) over `duration` seconds, evaluated by time."""

    def __init__(self, p0, p1, duration: float, v0=None, a0=None):
        self.p0 = np.array(p0, dtype=float)
        self.p1 = np.array(p1, dtype=float)
        if self.p0.shape != self.p1.shape:
            raise TrajectoryError(f"start has {self.p0.size} values, goal {self.p1.size}")
        n = self.p0.size
        self.v0 = np.zeros(n) if v0 is None else np.array(v0, dtype=float)
        self.a0 = np.zeros(n) if a0 is None else np.array(a0, dtype=float)
        self.duration = max(float(duration), 1e-9)
        t = self.duration
        d = self.p1 - self.p0
        # coefficients of p(tau) = c0 + c1 tau + ... + c5 tau^5 for tau = t_rel in seconds
        self.c = np.empty((6, n))
        self.c[0] = self.p0
        self.c[1] = self.v0
        self.c[2] = 0.5 * self.a0
        self.c[3] = (10 * d - 6 * self.v0 * t - 1.5 * self.a0 * t * t) / t**3
        self.c[4] = (-15 * d + 8 * self.v0 * t + 1.5 * self.a0 * t * t) / t**4
        self.c[5] = (6 * d - 3 * self.v0 * t - 0.5 * self.a0 * t * t) / t**5
        self._dc = self.c[1:] * np.arange(1, 6)[:, None]
        self._ddc = self._dc[1:] * np.arange(1, 5)[:, None]

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at `t` s after the start (held after the end)."""
        if t >= self.duration:
            n = self.p1.size
            return self.p1.copy(), np.zeros(n), np.zeros(n)
        t = max(t, 0.0)
        powers = np.array((1.0, t, t * t, t**3, t**4, t**5))
        return powers @ self.c, powers[:5] @ self._dc, powers[:4] @ self._ddc

    def position(self, t: float) -> np.ndarray:
        """sample(t)[0] alone: the position, without evaluating velocity and acceleration."""
        if t >= self.duration:
            return self.p1.copy()
        t = max(t, 0.0)
        return np.array((1.0, t, t * t, t**3, t**4, t**5)) @ self.c

    def peaks(self, samples: int = 41) -> tuple[np.ndarray, np.ndarray]:
        """Largest |velocity| and |acceleration| per axis, sampled along the segment."""
        ts = np.linspace(0.0, self.duration, samples)
        powers = np.vander(ts, 6, increasing=True)
        vel = powers[:, :5] @ self._dc
        acc = powers[:, :4] @ self._ddc
        return np.abs(vel).max(axis=0), np.abs(acc).max(axis=0)


def plan_min_jerk(
    start: Sequence[float],
    goal: Sequence[float],
    v_max: Sequence[float] | float,
    a_max: Sequence[float] | float,
    v0: Sequence[float] | None = None,
    a0: Sequence[float] | None = None,
    min_duration: float = 0.0,
) -> MinJerkSegment:
    """The shortest min-jerk segment from start to goal whose sampled peaks respect the limits."""
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    v_max = np.broadcast_to(np.asarray(v_max, dtype=float), start.shape)
    a_max = np.broadcast_to(np.asarray(a_max, dtype=float), start.shape)
    if np.any(v_max <= 0) or np.any(a_max <= 0):
        raise TrajectoryError("velocity and acceleration limits must be positive")
    duration = max(rest_to_rest_duration(goal - start, v_max, a_max), min_duration, 1e-3)
    if v0 is None and a0 is None:
        return MinJerkSegment(start, goal, duration)
    # a moving start changes the peaks: lengthen until the sampled peaks fit (a few rounds)
    for _ in range(12):
        segment = MinJerkSegment(start, goal, duration, v0, a0)
        v_peak, a_peak = segment.peaks()
        ratio = max(float(np.max(v_peak / v_max)), math.sqrt(float(np.max(a_peak / a_max))))
        if ratio <= 1.0 + 1e-6:
            return segment
        duration *= min(max(ratio, 1.05), 2.0)
    return segment
