"""JointServo: the joint-space controller between task modules and a CAN JointDriver.

It turns desired joint angles (which may jump: a new IK solution, a hold) into setpoints the
boards can follow: clamped inside the soft joint limits, velocity and acceleration limited
with a stopping-distance rule, so a setpoint never asks a board to jump or overshoot. It also
owns the enable sequence: setpoints start at the measured angles and the boards are enabled
only once every joint has reported, so nothing moves toward a stale zero. On a driver fault
it holds the measured angles; a rising edge of enable (the `disable` input pulsed) acknowledges
the fault in the driver.

Elements (n joints): ci `q_<joint>` desired, `disable`; si `q_<joint>`, `stale_<joint>`,
`fault` (from the driver); co `q_<joint>` setpoints and `enable` (to the driver);
so `servo_ready` (1 once enabled), `servo_error` (largest |setpoint - measured|, rad).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from operator import sub as _sub

import numpy as np

from mcaframe import Module

from .min_jerk import TrajectoryError

_isfinite = math.isfinite


class JointServo(Module):
    def __init__(
        self,
        name: str,
        joints: Sequence[str],
        lower: Sequence[float],
        upper: Sequence[float],
        velocity_limit: Sequence[float] | float,
        acceleration_limit: Sequence[float] | float,
        *,
        margin: float = 0.01,
        **parameter_values,
    ):
        self.joints = tuple(joints)
        n = len(self.joints)
        q = [f"q_{j}" for j in self.joints]
        super().__init__(
            name,
            sensor_inputs=q + [f"stale_{j}" for j in self.joints] + ["fault"],
            sensor_outputs=("servo_ready", "servo_error"),
            controller_inputs=q + ["disable"],
            controller_outputs=q + ["enable"],
            **parameter_values,
        )
        self.lower = np.asarray(lower, dtype=float) + margin
        self.upper = np.asarray(upper, dtype=float) - margin
        self.v_max = np.broadcast_to(np.asarray(velocity_limit, dtype=float), (n,)).copy()
        self.a_max = np.broadcast_to(np.asarray(acceleration_limit, dtype=float), (n,)).copy()
        if self.lower.shape != (n,) or self.upper.shape != (n,) or np.any(self.lower > self.upper):
            raise TrajectoryError(f"JointServo '{name}': limits do not fit joints {self.joints}")
        if np.any(self.v_max <= 0) or np.any(self.a_max <= 0):
            raise TrajectoryError(f"JointServo '{name}': limits must be positive")
        self._n = n
        self._lower, self._upper = self.lower.tolist(), self.upper.tolist()
        self._v_max, self._a_max = self.v_max.tolist(), self.a_max.tolist()
        self.reset()

    def reset(self) -> None:
        self._ready = False
        self._setpoint = [0.0] * self._n
        self._velocity = [0.0] * self._n

    # scalar Python on purpose: for 2-7 joints numpy's per-call overhead costs more than the
    # arithmetic (this runs for every subsystem every cycle)
    def sense(self) -> None:
        so = self.so
        if not self._ready:
            so[0] = so[1] = 0.0
            return
        measured = self.si.tolist()
        so[0] = 1.0
        so[1] = max(map(abs, map(_sub, self._setpoint, measured)))  # over the n joints

    def control(self) -> None:
        n = self._n
        si, ci, co = self.si, self.ci, self.co
        if not self._ready:
            if si[n:2 * n].any():  # some joint has not reported yet: keep the boards off
                co[:n] = si[:n]
                co[n] = 0.0
                return
            self._setpoint = si[:n].tolist()
            self._velocity = [0.0] * n
            self._ready = True
        if si[2 * n] > 0.5:  # driver in error: hold where the joints are
            self._setpoint = si[:n].tolist()
            self._velocity = [0.0] * n
        else:
            self._limit(ci.tolist())
        co[:n] = self._setpoint
        co[n] = 0.0 if ci[n] > 0.5 else 1.0

    def _limit(self, desired: list[float]) -> None:
        dt = self.time.dt if self.time.dt > 0 else 0.01
        sqrt = math.sqrt
        setpoints = self._setpoint
        velocities = self._velocity
        for k, lo, hi, v_max, a in zip(range(self._n), self._lower, self._upper, self._v_max,
                                       self._a_max, strict=True):
            target = desired[k]
            target = lo if target < lo else hi if target > hi else target
            sp = setpoints[k]
            error = target - sp
            # fastest speed from which the joint still stops at the target decelerating by
            # a*dt per cycle (the discrete form of v = sqrt(2 a e): after k cycles at most
            # a dt^2 k (k + 1) / 2 is covered), then the acceleration limit on changing speed
            e = abs(error)
            dv = a * dt
            speed = min(v_max, 0.5 * dv * (sqrt(1.0 + 8.0 * e / (dv * dt)) - 1.0), e / dt)
            wanted = speed if error >= 0.0 else -speed
            v = velocities[k]
            v = v - dv if wanted < v - dv else v + dv if wanted > v + dv else wanted
            sp += v * dt
            sp = lo if sp < lo else hi if sp > hi else sp
            if not _isfinite(sp):
                raise TrajectoryError(f"{self.path}: non-finite setpoint for joint "
                                      f"'{self.joints[k]}' from desired {desired[k]!r}")
            velocities[k] = v
            setpoints[k] = sp
