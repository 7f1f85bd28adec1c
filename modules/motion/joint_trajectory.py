"""JointTrajectory: minimum-jerk moves to joint-space targets, timed to velocity and
acceleration limits; a new target mid-motion starts from the current velocity (no jerk).

Elements (n joints): ci `target_<joint>`, `move` (> 0.5: go to the target; else hold);
si `q_<joint>` measured; co `q_<joint>` desired; so `status` (0 idle, 2 moving, 3 reached),
`progress` (0..1 of the current move).
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import IntEnum

import numpy as np

from mcaframe import Module, Parameter
from mcaframe.modules.small_vectors import all_finite, same_values

from .min_jerk import MinJerkSegment, plan_min_jerk


class TrajectoryStatus(IntEnum):
    IDLE = 0
    MOVING = 2
    REACHED = 3


class JointTrajectory(Module):
    reach_tolerance = Parameter(0.01, range=(1e-5, 1.0),
                                doc="measured joint error (rad) under which a move is reached")

    def __init__(
        self,
        name: str,
        joints: Sequence[str],
        lower: Sequence[float],
        upper: Sequence[float],
        velocity_limit: Sequence[float] | float,
        acceleration_limit: Sequence[float] | float,
        **parameter_values,
    ):
        self.joints = tuple(joints)
        q = [f"q_{j}" for j in self.joints]
        super().__init__(
            name,
            sensor_inputs=q,
            sensor_outputs=("status", "progress"),
            controller_inputs=[f"target_{j}" for j in self.joints] + ["move"],
            controller_outputs=q,
            **parameter_values,
        )
        n = len(self.joints)
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.v_max = np.broadcast_to(np.asarray(velocity_limit, dtype=float), (n,)).copy()
        self.a_max = np.broadcast_to(np.asarray(acceleration_limit, dtype=float), (n,)).copy()
        self._n = n
        self.reset()

    def reset(self) -> None:
        self._segment: MinJerkSegment | None = None
        self._goal: np.ndarray | None = None
        self._t0 = 0.0
        self._hold: np.ndarray | None = None
        self._status = TrajectoryStatus.IDLE

    def sense(self) -> None:
        so = self.so
        progress = 0.0
        if self._segment is not None and self._status == TrajectoryStatus.MOVING:
            t = self.time.now - self._t0
            progress = min(1.0, t / self._segment.duration)
            if progress >= 1.0 and float(
                    np.abs(self.si - self._goal).max()) <= self.reach_tolerance:
                self._status = TrajectoryStatus.REACHED
        elif self._status == TrajectoryStatus.REACHED:
            progress = 1.0
        so[0] = float(self._status)
        so[1] = progress

    def control(self) -> None:
        n = self._n
        ci = self.ci
        now = self.time.now
        if self._hold is None:
            self._hold = self.si.copy()
        if ci[n] <= 0.5 or not all_finite(ci[:n]):  # no (valid) target: hold
            if self._segment is not None:  # stop where the trajectory is now
                self._hold = self._segment.position(now - self._t0)
                self._segment = None
            self._status = TrajectoryStatus.IDLE
            self.co[:] = self._hold
            return
        goal = np.minimum(np.maximum(ci[:n], self.lower), self.upper)
        if self._goal is None or self._segment is None or not same_values(goal, self._goal):
            if self._segment is not None:
                p, v, a = self._segment.sample(now - self._t0)
            else:
                p, v, a = self._hold, None, None
            self._segment = plan_min_jerk(p, goal, self.v_max, self.a_max, v0=v, a0=a)
            self._goal = goal
            self._t0 = now
            self._status = TrajectoryStatus.MOVING
        t = now - self._t0
        if t >= self._segment.duration:
            if self._hold is not self._goal:
                self._hold = self._goal
                self.co[:] = self._goal
            return  # arrived: nothing to evaluate
        q = self._segment.position(t)
        self._hold = q
        self.co[:] = q
