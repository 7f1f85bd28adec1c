"""One simulated joint as a controller board sees it: inner loops, dynamics, protection.

The board's firmware runs a position loop (velocity command limited to the velocity limit) over
a velocity loop with friction feed-forward, limited to the torque limit; the plant is an inertia
with viscous and Coulomb friction and an optional external load. Protection latches a fault and
engages the brake: position limit reached moving outwards, current above the continuous limit
for longer than `overcurrent_time`, lost PC heartbeat (decided by the board). Scalar Python on
purpose: a few joints per board make numpy's per-call overhead the larger cost.
"""

from __future__ import annotations

import math

from .protocol import JointStatus
from .spec import JointSpec

_STICK_VELOCITY = 1e-4  # rad/s: below this the joint sticks unless torque beats Coulomb friction
_FEEDFORWARD_BAND = 0.01  # rad/s: tanh band of the Coulomb feed-forward
_INV_BAND = 1.0 / _FEEDFORWARD_BAND
_tanh = math.tanh


class JointModel:
    """Mutable state of one joint; `spec` is the immutable description."""

    def __init__(self, spec: JointSpec, position: float = 0.0):
        self.spec = spec
        self.position = min(max(position, spec.lower), spec.upper)
        self.velocity = 0.0
        self.torque = 0.0
        self.current = 0.0
        self.setpoint = self.position
        self.velocity_ff = 0.0
        self.follow = False  # enabled and not faulted: brake released
        self.fault = JointStatus.OK  # latched fault, OK when none
        self.load = 0.0  # external torque opposing the motor (gravity, contact), Nm
        self._over_current_for = 0.0
        self._constants = (  # unpacked once per step: attribute lookups dominate otherwise
            spec.position_gain, spec.velocity_limit, spec.inertia * spec.velocity_gain,
            spec.torque_limit, spec.viscous, spec.coulomb, 1.0 / spec.inertia,
            1.0 / spec.torque_constant, spec.continuous_current, spec.lower, spec.upper,
            spec.overcurrent_time,
        )

    @property
    def status(self) -> JointStatus:
        if self.fault != JointStatus.OK:
            return self.fault
        return JointStatus.OK if self.follow else JointStatus.DISABLED

    def latch(self, fault: JointStatus) -> None:
        """Brake and remember why; cleared only by `clear()` (the board's ENABLE command)."""
        self.fault = fault
        self.follow = False
        self.brake()

    def clear(self) -> None:
        self.fault = JointStatus.OK
        self._over_current_for = 0.0

    def brake(self) -> None:
        self.velocity = 0.0
        self.torque = 0.0
        self.current = 0.0

    def step(self, h: float) -> JointStatus | None:
        """Integrate `h` seconds; returns a fault it latched in this step, else None."""
        if not self.follow:
            if self.velocity or self.torque:
                self.brake()
            self._over_current_for = 0.0
            return None
        (kp, v_max, damping, tau_max, viscous, coulomb, inv_inertia, inv_kt, i_cont,
         lower, upper, over_time) = self._constants
        v_cmd = kp * (self.setpoint - self.position) + self.velocity_ff
        v_cmd = v_max if v_cmd > v_max else -v_max if v_cmd < -v_max else v_cmd
        v = self.velocity
        tau = damping * (v_cmd - v) + viscous * v_cmd + coulomb * _tanh(v_cmd * _INV_BAND)
        tau = tau_max if tau > tau_max else -tau_max if tau < -tau_max else tau

        drive = tau - self.load - viscous * v
        if -_STICK_VELOCITY < v < _STICK_VELOCITY and -coulomb <= drive <= coulomb:
            v_new = 0.0
        else:
            direction = v if (v >= _STICK_VELOCITY or v <= -_STICK_VELOCITY) else drive
            friction = coulomb if direction > 0 else -coulomb
            v_new = v + h * (drive - friction) * inv_inertia
            if v != 0.0 and (v_new > 0.0) != (v > 0.0) and -coulomb <= drive <= coulomb:
                v_new = 0.0  # friction stops the joint, it does not reverse it
        self.velocity = v_new
        position = self.position = self.position + h * v_new
        self.torque = tau
        current = self.current = tau * inv_kt

        if (position >= upper and v_new > 0.0) or (position <= lower and v_new < 0.0):
            self.latch(JointStatus.POSITION_LIMIT)
            return JointStatus.POSITION_LIMIT
        if current > i_cont or current < -i_cont:
            self._over_current_for += h
            if self._over_current_for > over_time:
                self.latch(JointStatus.OVERCURRENT)
                return JointStatus.OVERCURRENT
        else:
            self._over_current_for = 0.0
        return None
