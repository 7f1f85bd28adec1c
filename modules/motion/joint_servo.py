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

import numpy as np

from mcaframe import Module

from .min_jerk import TrajectoryError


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
        self._init_run_state()

    def _init_run_state(self) -> None:
        self._ready = False
        self._setpoint = np.zeros(self._n)
        self._velocity = np.zeros(self._n)

    def start(self) -> None:
        self._init_run_state()

    def reset(self) -> None:
        self._init_run_state()

    def sense(self) -> None:
        n = self._n
        so = self.so
        so[0] = 1.0 if self._ready else 0.0
        so[1] = float(np.abs(self._setpoint - self.si[:n]).max()) if self._ready else 0.0

    def control(self) -> None:
        n = self._n
        si, ci, co = self.si, self.ci, self.co
        measured = si[:n]
        if not self._ready:
            if si[n:2 * n].any():  # some joint has not reported yet: keep the boards off
                co[:n] = measured
                co[n] = 0.0
                return
            self._setpoint[:] = measured
            self._velocity[:] = 0.0
            self._ready = True
        if si[2 * n] > 0.5:  # driver in error: hold where the joints are
            self._setpoint[:] = measured
            self._velocity[:] = 0.0
        else:
            self._limit(ci[:n])
        co[:n] = self._setpoint
        co[n] = 0.0 if ci[n] > 0.5 else 1.0

    def _limit(self, desired: np.ndarray) -> None:
        dt = self.time.dt if self.time.dt > 0 else 0.01
        target = np.minimum(np.maximum(desired, self.lower), self.upper)
        error = target - self._setpoint
        # fastest speed from which the joint can still stop at the target, then accel limits
        stop_speed = np.sqrt(2.0 * self.a_max * np.abs(error))
        wanted = np.sign(error) * np.minimum(np.minimum(self.v_max, stop_speed),
                                             np.abs(error) / dt)
        dv = self.a_max * dt
        self._velocity = np.minimum(np.maximum(wanted, self._velocity - dv), self._velocity + dv)
        self._setpoint = np.minimum(np.maximum(self._setpoint + self._velocity * dt, self.lower),
                                    self.upper)
        if not math.isfinite(float(self._setpoint.sum())):
            raise TrajectoryError(f"{self.path}: non-finite setpoint from desired {desired}")
