"""Perception on the robot's side: turning noisy, gappy camera detections into a track.

The simulated stereo camera reports a point only in frames where it sees it; a coordination
net needs clean conditions instead ("the person is visible", "the person is lost"). A
`PointTracker` smooths the measurements, declares a point visible after a few consecutive
detections, and lost only after it has been missing for a while, so single dropouts neither
start nor stop a task.
"""

from __future__ import annotations

from mcaframe import Module, Parameter


class PointTracker(Module):
    """Debounced visibility and a smoothed position of one tracked 3D point."""

    sensor_inputs = ("seen", "x", "y", "z")
    sensor_outputs = ("visible", "lost", "x", "y", "z", "unseen_for", "tracked_for")

    confirm_frames = Parameter(5, range=(1, 1000),
                               doc="consecutive detections before a point counts as visible")
    lost_after = Parameter(0.5, range=(0.0, 60.0),
                           doc="seconds without a detection before a visible point is lost")
    smoothing = Parameter(0.4, range=(0.01, 1.0),
                          doc="weight of a new measurement in the running estimate")

    def __init__(self, name: str, **parameters):
        super().__init__(name, **parameters)
        self.reset()

    def reset(self) -> None:
        self.streak = 0
        self.visible = False
        self.unseen = 0.0
        self.tracked = 0.0
        self.estimate: list[float] | None = None

    def sense(self) -> None:
        si = self.si
        dt = self.time.dt
        if si[0] > 0.5:
            measured = [float(si[1]), float(si[2]), float(si[3])]
            if self.estimate is None or self.unseen > self.lost_after:
                self.estimate = measured
            else:
                a = self.smoothing
                self.estimate = [e + a * (m - e) for e, m in zip(self.estimate, measured,
                                                                strict=True)]
            self.streak += 1
            self.unseen = 0.0
            if self.streak >= self.confirm_frames:
                self.visible = True
        else:
            self.streak = 0
            self.unseen += dt
            if self.unseen > self.lost_after:
                self.visible = False
        self.tracked = self.tracked + dt if self.visible else 0.0
        estimate = self.estimate if self.estimate is not None else [0.0, 0.0, 0.0]
        self.so[:] = (1.0 if self.visible else 0.0, 0.0 if self.visible else 1.0, *estimate,
                      self.unseen, self.tracked)
