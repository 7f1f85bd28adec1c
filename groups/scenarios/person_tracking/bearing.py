"""Referee of the person's bearing: how far off vision, sound and their fusion are.

Every bearing is a world azimuth from the microphone pair's midpoint (where the acoustic bearing
is measured from), judged against the true head of the simulated person. Vision's bearing is
that of the cameras' raw detection in the cycle (no smoothing), sound's the front/back
resolver's, the fused one the Kalman filter's. The comparison the verdict makes is over the
cycles where both senses have the person (the cameras detect the head and the voice is
localised), where fusion has something to fuse. Beside it: the cycles where only the voice has
the person (the cameras do not detect them) and its side is resolved, where sound is all there
is; the frames heard before front and back were told apart; when the fused estimate first
answers (the pipeline's own delay: a cycle more for each part boundary on its way), and that it
answers in every cycle from then on, since a tracker must always answer.
"""

from __future__ import annotations

import math

from mcaframe import Module

ABSENT = -1.0  # an error output while that sense has nothing


def _error_deg(bearing: float, truth: float) -> float:
    return abs(math.degrees((bearing - truth + math.pi) % (2.0 * math.pi) - math.pi))


class BearingMonitor(Module):
    """Bearing errors of vision, sound and the fused estimate against the ground truth."""

    sensor_inputs = ("origin_x", "origin_y", "true_x", "true_y", "vision_seen", "vision_x",
                     "vision_y", "acoustic_valid", "acoustic_bearing", "acoustic_resolved",
                     "fused_valid", "fused_bearing")
    sensor_outputs = ("vision_error_deg", "acoustic_error_deg", "fused_error_deg")

    def __init__(self, name: str, **parameters):
        super().__init__(name, **parameters)
        self.reset()

    def reset(self) -> None:
        self.both = {"vision": [], "acoustic": [], "fused": []}  # cycles with both senses
        self.sound_only = {"acoustic": [], "fused": []}  # heard (side resolved), not seen
        self.unresolved = 0  # frames heard before front and back were told apart
        self.acoustic_all: list[float] = []
        self.cycles = 0  # from the first fused estimate on
        self.fused_cycles = 0
        self.first_fused_s: float | None = None  # run time of the first fused estimate

    def sense(self) -> None:
        (ox, oy, tx, ty, seen, vx, vy, heard, acoustic, resolved, fused_valid,
         fused) = self.si.tolist()
        truth = math.atan2(ty - oy, tx - ox)
        vision_error = _error_deg(math.atan2(vy - oy, vx - ox), truth) if seen > 0.5 \
            else ABSENT
        acoustic_error = _error_deg(acoustic, truth) if heard > 0.5 else ABSENT
        fused_error = _error_deg(fused, truth) if fused_valid > 0.5 else ABSENT
        if self.first_fused_s is None and fused_valid > 0.5:
            self.first_fused_s = self.time.now
        if self.first_fused_s is not None:
            self.cycles += 1
            self.fused_cycles += fused_valid > 0.5
        if heard > 0.5:
            self.acoustic_all.append(acoustic_error)
            self.unresolved += resolved <= 0.5
        if heard > 0.5 and resolved > 0.5 and seen <= 0.5 and fused_valid > 0.5:
            self.sound_only["acoustic"].append(acoustic_error)
            self.sound_only["fused"].append(fused_error)
        if seen > 0.5 and heard > 0.5 and fused_valid > 0.5:
            self.both["vision"].append(vision_error)
            self.both["acoustic"].append(acoustic_error)
            self.both["fused"].append(fused_error)
        self.so[:] = (vision_error, acoustic_error, fused_error)
