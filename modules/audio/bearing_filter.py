"""One bearing from two senses: a Kalman filter on a person's world bearing and its rate.

Vision gives a point (the detected head, in the world) whenever the cameras see the person;
its bearing from the reference point (the microphone pair's midpoint, where the acoustic
bearing is measured from) is accurate to a fraction of a degree. Sound gives a bearing while
the person speaks, a few degrees wide, and possibly the wrong one of a front/back pair. The
filter keeps [bearing, bearing rate] in the world frame, so the robot's own turning does not
enter the motion model: a person's bearing changes only as the person walks (constant rate
plus white angular acceleration). Once nothing has been measured for `coast_after` s the rate
decays towards zero (time constant `rate_decay`): a person who stopped being seen is not
assumed to walk on for ever.

Each cycle it predicts, then takes what arrived: vision always (a vision bearing far outside the
prediction means the track was wrong: it restarts there); sound after a gate on the
innovation (`gate` standard deviations). An acoustic bearing whose front/back side is not
resolved is usable only while the track is confident (predicted sigma below `confident_deg`):
then the candidate nearer the prediction is taken; otherwise it is left out, since picking the
wrong side would be worse than waiting. A confident track that keeps rejecting resolved
acoustic bearings for `reinit_after` frames, with no vision in that time, restarts from sound.

The estimate exists from the first measurement on, in every cycle (predicted when nothing is
measured, with a growing sigma); `x, y` is the point at the last seen range along it, what a
gaze controller looks at.
"""

from __future__ import annotations

import math

from mcaframe import Module, Parameter

INPUTS = ("origin_x", "origin_y", "vision_seen", "vision_x", "vision_y", "acoustic_valid",
          "acoustic_bearing", "acoustic_mirror", "acoustic_resolved", "acoustic_sigma")
OUTPUTS = ("valid", "bearing", "rate", "sigma", "range", "x", "y", "vision_used",
           "acoustic_used", "acoustic_rejected", "since_update")
MAX_SIGMA = math.pi  # a bearing sigma beyond half a turn says nothing more


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class BearingFilter(Module):
    """Kalman filter fusing vision and acoustic bearings of one person."""

    sensor_inputs = INPUTS
    sensor_outputs = OUTPUTS

    vision_sigma_deg = Parameter(0.1, range=(0.001, 30.0),
                                 doc="standard deviation of a vision bearing (deg)")
    acceleration = Parameter(0.5, range=(0.0, 100.0),
                             doc="angular acceleration noise density (rad/s^2 per sqrt(Hz))")
    rate_decay = Parameter(2.0, range=(0.01, 1000.0),
                           doc="time constant of the rate while nothing is measured (s)")
    coast_after = Parameter(0.25, range=(0.0, 60.0),
                            doc="time without a measurement after which the rate decays (s)")
    initial_rate_deg = Parameter(15.0, range=(0.0, 1000.0),
                                 doc="sigma of the rate when a track starts (deg/s)")
    gate = Parameter(3.0, range=(1.0, 100.0), doc="innovation gate (standard deviations)")
    confident_deg = Parameter(20.0, range=(0.1, 180.0),
                              doc="predicted sigma under which an unresolved acoustic "
                                  "bearing may be associated (deg)")
    reinit_after = Parameter(20, range=(1, 10000),
                             doc="consecutive rejected acoustic frames that restart the track")
    range_smoothing = Parameter(0.1, range=(0.001, 1.0),
                                doc="weight of a new vision range in the kept range")
    default_range = Parameter(2.0, range=(0.1, 100.0),
                              doc="range assumed before vision gave one (m)")

    def __init__(self, name: str, **parameters):
        super().__init__(name, **parameters)
        self.reset()

    def reset(self) -> None:
        self.started = False
        self.bearing = self.rate = 0.0
        self.p = [[MAX_SIGMA ** 2, 0.0], [0.0, 0.0]]
        self.range = self.default_range
        self.since_update = 0.0
        self.rejected_run = 0
        self.vision_updates = self.acoustic_updates = self.acoustic_rejections = 0
        self.restarts = 0

    def sense(self) -> None:
        (ox, oy, seen, vx, vy, heard, a_bearing, a_mirror, a_resolved,
         a_sigma) = self.si.tolist()
        dt = self.time.dt
        if self.started:
            self._predict(dt)
        self.since_update += dt
        used_vision = used_sound = rejected = False
        if seen > 0.5:
            distance = math.hypot(vx - ox, vy - oy)
            if distance > 1e-6:
                used_vision = True
                self._vision(math.atan2(vy - oy, vx - ox))
                self.range += self.range_smoothing * (distance - self.range)
        if heard > 0.5:
            used_sound, rejected = self._acoustic(a_bearing, a_mirror, a_resolved > 0.5,
                                                  max(a_sigma, 1e-6), used_vision)
        if used_vision or used_sound:
            self.since_update = 0.0
        sigma = math.sqrt(self.p[0][0])
        bearing = self.bearing
        self.so[:] = (1.0 if self.started else 0.0, bearing, self.rate, sigma, self.range,
                      ox + self.range * math.cos(bearing), oy + self.range * math.sin(bearing),
                      float(used_vision), float(used_sound), float(rejected),
                      self.since_update)

    # -- the filter ---------------------------------------------------------------------------
    def _predict(self, dt: float) -> None:
        if self.since_update > self.coast_after:
            decay = math.exp(-dt / self.rate_decay)
            reach = self.rate_decay * (1.0 - decay)  # bearing gained per unit rate over dt
        else:
            decay, reach = 1.0, dt
        (p00, p01), (_, p11) = self.p
        q = self.acceleration ** 2
        q00, q01, q11 = q * dt ** 3 / 3.0, q * dt ** 2 / 2.0, q * dt
        self.bearing = _wrap(self.bearing + reach * self.rate)
        self.rate *= decay
        n00 = p00 + 2.0 * reach * p01 + reach * reach * p11 + q00
        n01 = decay * (p01 + reach * p11) + q01
        n11 = decay * decay * p11 + q11
        if n00 > MAX_SIGMA ** 2:  # cap, keeping the covariance positive semi-definite
            n00 = MAX_SIGMA ** 2
            n01 = math.copysign(min(abs(n01), math.sqrt(n00 * n11)), n01)
        self.p = [[n00, n01], [n01, n11]]

    def _start(self, bearing: float, variance: float) -> None:
        if self.started:
            self.restarts += 1
        self.started = True
        self.bearing, self.rate = _wrap(bearing), 0.0
        self.p = [[variance, 0.0], [0.0, math.radians(self.initial_rate_deg) ** 2]]
        self.rejected_run = 0

    def _update(self, bearing: float, variance: float) -> None:
        (p00, p01), (_, p11) = self.p
        innovation = _wrap(bearing - self.bearing)
        s = p00 + variance
        k0, k1 = p00 / s, p01 / s
        self.bearing = _wrap(self.bearing + k0 * innovation)
        self.rate += k1 * innovation
        self.p = [[(1.0 - k0) * p00, (1.0 - k0) * p01],
                  [(1.0 - k0) * p01, p11 - k1 * p01]]

    def _gated(self, bearing: float, variance: float) -> bool:
        innovation = _wrap(bearing - self.bearing)
        return innovation * innovation <= self.gate ** 2 * (self.p[0][0] + variance)

    def _vision(self, bearing: float) -> None:
        variance = math.radians(self.vision_sigma_deg) ** 2
        self.vision_updates += 1
        if not self.started or not self._gated(bearing, variance):
            self._start(bearing, variance)
        else:
            self._update(bearing, variance)
        self.rejected_run = 0

    def _acoustic(self, bearing: float, mirror: float, resolved: bool, sigma: float,
                  seen: bool) -> tuple[bool, bool]:
        """Take an acoustic bearing if it fits; (used, rejected)."""
        variance = sigma * sigma
        confident = self.started and self.p[0][0] < math.radians(self.confident_deg) ** 2
        if not resolved:
            if not confident:
                return False, False  # which side? wait for the resolver or for vision
            if abs(_wrap(mirror - self.bearing)) < abs(_wrap(bearing - self.bearing)):
                bearing = mirror
        if not self.started:
            self._start(bearing, variance)
        elif self._gated(bearing, variance):
            self._update(bearing, variance)
            self.rejected_run = 0
        else:
            self.acoustic_rejections += 1
            self.rejected_run += 1
            if not resolved or seen or self.rejected_run < self.reinit_after:
                return False, True
            self._start(bearing, variance)  # the track went astray while nobody saw it
        self.acoustic_updates += 1
        return True, False
