"""Front or back: turning a microphone pair's lateral angle into a bearing in the world.

A pair hears a source at lateral angle a (from its broadside, towards the left microphone
positive) either in front, at azimuth a, or behind, at 180 deg - a: both give the same delay.
What tells them apart is the pair's own motion. The microphones turn with the head (and the
platform): for a source that stays put, turning the pair by d(heading) changes the lateral
angle by -d(heading) if the source is in front and by +d(heading) if it is behind. So the
resolver regresses the lateral angle on the pair's heading over its recent valid frames
(exponentially weighted, time constant `window`) and decides once the heading has varied
enough: slope near -1 front, near +1 back. A source the head follows keeps its lateral angle
while the heading changes (slope near 0): that says nothing, and the last decision stands.

Once decided, the side carries over by continuity in the world: a frame the regression cannot
decide takes the candidate nearer the remembered bearing (the decided frames' bearing,
smoothed, so one noisy frame cannot drag it to the other side). That is what carries a
decision through the pair's axis (`endfire_deg`), where front and back merge and the
regression folds: a turn towards a source behind passes it through the axis to the front, and
the candidate nearer the bearing from before the axis is, on the way out, the front one. Near
the axis the remembered bearing is not updated (both candidates are close there and the angle
is at its noisiest; following either would let it drift with the turn), the zone is left only
10 deg inside where it was entered, and `sigma` widens by the half gap between the two sides.

The decision lapses when the source has been silent for `hold` s (it may have moved).
Undecided, the resolver reports the front direction (`resolved` = 0) and the mirror one beside
it, for a consumer that can tell them apart otherwise (a tracker that knows where it was).

Inputs are the two microphones' world positions (they move with the head: give what the
robot's kinematics says), so the bearing is a world azimuth from the pair's midpoint.
"""

from __future__ import annotations

import math

from mcaframe import Module, Parameter

INPUTS = ("valid", "lateral", "lateral_sigma", "left_x", "left_y", "right_x", "right_y")
OUTPUTS = ("valid", "bearing", "mirror", "azimuth", "sigma", "resolved", "front", "heading",
           "centre_x", "centre_y", "slope")


AXIS_HYSTERESIS_DEG = 10.0  # back from the axis only this far inside `endfire_deg`
FOLLOW = 0.3  # weight of a frame's bearing in the remembered one


def wrap(angle: float) -> float:
    """The angle in [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class FrontBackResolver(Module):
    """World bearing of a sound source from a pair's lateral angle and the pair's motion."""

    sensor_inputs = INPUTS
    sensor_outputs = OUTPUTS

    window = Parameter(0.5, range=(0.05, 10.0),
                       doc="time constant of the regression over valid frames (s)")
    min_turn_deg = Parameter(3.0, range=(0.1, 90.0),
                             doc="spread (std) of the heading needed before deciding (deg)")
    min_slope = Parameter(0.5, range=(0.05, 1.0),
                          doc="|slope| of lateral angle over heading that decides")
    min_frames = Parameter(10, range=(2, 10000), doc="valid frames needed before deciding")
    hold = Parameter(1.0, range=(0.0, 60.0),
                     doc="silence after which the decision lapses (s)")
    endfire_deg = Parameter(75.0, range=(30.0, 90.0),
                            doc="lateral angle beyond which front and back are not told apart")

    def __init__(self, name: str, **parameters):
        super().__init__(name, **parameters)
        self.reset()

    def reset(self) -> None:
        self.decision: str | None = None  # "front", "back" or undecided
        self.last_valid: float | None = None
        self.resolved_bearing: float | None = None  # world bearing of the decided frames
        self.near_axis = False
        self._forget()

    def _forget(self) -> None:
        """Drop the regression's statistics (not the decision)."""
        self.frames = 0
        self.last_heading: float | None = None
        self.heading_offset = 0.0  # weighted mean heading relative to the newest heading
        self.mean_lateral = 0.0
        self.var_heading = 0.0
        self.cov = 0.0

    def sense(self) -> None:
        valid, lateral, sigma, lx, ly, rx, ry = self.si.tolist()
        heading = wrap(math.atan2(ly - ry, lx - rx) - math.pi / 2.0)
        now = self.time.now
        front, back = wrap(heading + lateral), wrap(heading + math.pi - lateral)
        if valid > 0.5:
            self.last_valid = now
            decided = None
            # near the axis, with hysteresis: the angle's noise is largest there
            edge = self.endfire_deg - (AXIS_HYSTERESIS_DEG if self.near_axis else 0.0)
            self.near_axis = abs(lateral) > math.radians(edge)
            if self.near_axis:
                self._forget()  # the regression folds at the axis: start it afresh beyond
            else:
                decided = self._learn(heading, lateral)
            if decided is None and self.resolved_bearing is not None:
                nearer_front = abs(wrap(front - self.resolved_bearing)) <= \
                    abs(wrap(back - self.resolved_bearing))
                decided = "front" if nearer_front else "back"
            self.decision = decided
            if decided is not None and not self.near_axis:  # near it, either side would do
                chosen = front if decided == "front" else back
                if self.resolved_bearing is None:
                    self.resolved_bearing = chosen
                else:  # smoothed: one noisy frame must not drag it to the other side
                    self.resolved_bearing = wrap(self.resolved_bearing + FOLLOW * wrap(
                        chosen - self.resolved_bearing))
        elif self.last_valid is not None and now - self.last_valid > self.hold:
            self.decision = self.resolved_bearing = None
            self._forget()
        if self.decision == "back":
            azimuth, bearing, mirror = wrap(math.pi - lateral), back, front
        else:
            azimuth, bearing, mirror = lateral, front, back
        if self.near_axis:  # the two sides merge there: the bearing is as wide as their gap
            sigma = math.hypot(sigma, math.pi / 2.0 - abs(lateral))
        slope = self.cov / self.var_heading if self.var_heading > 0.0 else 0.0
        self.so[:] = (1.0 if valid > 0.5 else 0.0, bearing, mirror, azimuth, sigma,
                      0.0 if self.decision is None else 1.0,
                      0.0 if self.decision == "back" else 1.0, heading,
                      (lx + rx) / 2.0, (ly + ry) / 2.0, slope)

    def _learn(self, heading: float, lateral: float) -> str | None:
        """Exponentially weighted regression of the lateral angle on the (unwrapped) heading;
        the side it decides, if it does."""
        step = 0.0 if self.last_heading is None else wrap(heading - self.last_heading)
        self.last_heading = heading
        self.frames += 1
        alpha = max(1.0 / self.frames, min(1.0, self.time.dt / self.window))
        offset = self.heading_offset - step  # the old mean, seen from the new heading
        d_heading, d_lateral = -offset, lateral - self.mean_lateral
        self.heading_offset = offset + alpha * d_heading
        self.mean_lateral += alpha * d_lateral
        self.var_heading = (1.0 - alpha) * (self.var_heading + alpha * d_heading * d_heading)
        self.cov = (1.0 - alpha) * (self.cov + alpha * d_heading * d_lateral)
        spread = math.radians(self.min_turn_deg)
        if self.frames < self.min_frames or self.var_heading < spread * spread:
            return None
        slope = self.cov / self.var_heading
        if slope <= -self.min_slope:
            return "front"
        if slope >= self.min_slope:
            return "back"
        return None
