"""ARMAR's perception of a person for the planning level: where the person is by sight and
sound, and the events ``person_seen`` and ``voice_heard``.

`PersonBearing` turns the cameras' track, the voice's bearing and the fused (vision + sound)
bearing into what the head and platform actions read: the point the gaze follows (the fused
bearing at the seen range and height), the person's world bearing, and the platform heading
that faces the cameras (the head holds its pan while gated off) to a voice, given in the
cycles that bring something new (a confident fused bearing, a voice frame; the turn keeps its
heading in between). A microphone pair
cannot tell front from back until it has turned a little, so while the side is undecided the
heading is towards the voice's side (90 deg from the pair's heading, where front and back
meet); the resolver decides during that turn, and the heading follows the voice, then the
fused bearing once that is confident.

`PersonEvents` raises ``person_seen`` while the cameras' track holds the person and
``voice_heard`` after a few consecutive localised frames while they do not.
"""

from __future__ import annotations

import math

from mcaframe import Module, Parameter

from .mimic import wrap

TRACK = ("visible", "x", "y", "z")
FUSED = ("valid", "bearing", "sigma", "x", "y")
VOICE = ("valid", "resolved", "azimuth", "heading")


class PersonBearing(Module):
    """The gaze point, the person's bearing and the heading that faces a voice."""

    sensor_inputs = (*(f"person_{e}" for e in TRACK), *(f"fused_{e}" for e in FUSED),
                     *(f"voice_{e}" for e in VOICE), "base_x", "base_y", "head_pan")
    sensor_outputs = ("gaze_visible", "gaze_x", "gaze_y", "gaze_z", "person_visible",
                      "person_valid", "person_bearing", "search_valid", "search_heading")

    confident_deg = Parameter(10.0, range=(0.1, 90.0),
                              doc="fused bearing sigma under which a voice search turns to it")

    def __init__(self, name: str, **parameters):
        super().__init__(name, **parameters)
        self.reset()

    def reset(self) -> None:
        self.probe: float | None = None  # the heading probed while front/back is undecided

    def _in(self, name: str) -> float:
        return float(self.si[self.SI[name]])

    def sense(self) -> None:
        visible = self._in("person_visible") > 0.5
        fused = self._in("fused_valid") > 0.5
        px, py = self._in("person_x"), self._in("person_y")
        gaze = (self._in("fused_x"), self._in("fused_y")) if fused else (px, py)
        if fused:
            bearing = self._in("fused_bearing")
        else:
            bearing = math.atan2(py - self._in("base_y"), px - self._in("base_x"))
        wanted = self._search(visible, fused)
        so, index = self.so, self.SO
        so[index.gaze_visible] = so[index.person_visible] = 1.0 if visible else 0.0
        so[index.gaze_x], so[index.gaze_y] = gaze
        so[index.gaze_z] = self._in("person_z")
        so[index.person_valid] = 1.0 if (fused or visible) else 0.0
        so[index.person_bearing] = bearing
        so[index.search_valid] = 0.0 if wanted is None else 1.0
        so[index.search_heading] = 0.0 if wanted is None else \
            wrap(wanted - self._in("head_pan"))  # cameras = platform + pan

    def _search(self, visible: bool, fused: bool) -> float | None:
        """The world bearing to turn the cameras to while the person is not seen: the fused
        bearing once confident, else the voice's resolved bearing, else the voice's side."""
        if visible:
            self.probe = None  # a new search starts from scratch
            return None
        if fused and self._in("fused_sigma") < math.radians(self.confident_deg):
            return self._in("fused_bearing")
        if self._in("voice_valid") <= 0.5:
            return None  # nothing new: the search keeps the heading it has
        heading, azimuth = self._in("voice_heading"), self._in("voice_azimuth")
        if self._in("voice_resolved") > 0.5:
            self.probe = heading + azimuth  # aimed: an undecided frame later keeps this aim
        elif self.probe is None:
            self.probe = heading + math.copysign(math.pi / 2.0, azimuth)
        return self.probe


class PersonEvents(Module):
    """``person_seen`` (a level) and ``voice_heard`` (while not seen)."""

    sensor_inputs = ("person_visible", "voice_valid")
    sensor_outputs = ("person_seen", "voice_heard")

    voice_frames = Parameter(3, range=(1, 1000),
                             doc="consecutive localised frames that count as a voice heard")

    def __init__(self, name: str, **parameters):
        super().__init__(name, **parameters)
        self.reset()

    def reset(self) -> None:
        self.voice_run = 0

    def sense(self) -> None:
        visible = self.si[0] > 0.5
        self.voice_run = self.voice_run + 1 if self.si[1] > 0.5 else 0
        self.so[0] = 1.0 if visible else 0.0
        self.so[1] = 1.0 if not visible and self.voice_run >= self.voice_frames else 0.0
