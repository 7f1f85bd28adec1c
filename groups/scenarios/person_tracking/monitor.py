"""The person-tracking referee against the world's ground truth.

Gaze error (camera axis to the true head) while the person is visible; mimic error (robot
hand to the mapping of the true hand) while the person faces the robot (the mapping's premise)
and once the arms had time to settle; the time from the person starting to speak while lost to
the cameras seeing them again; the time spent in each phase (`phase.TrackingPhase`).
"""

from __future__ import annotations

import math

from mcaframe import Module, Parameter
from mcaframe.groups.armar.tasks.mimic import mimic_target, wrap
from mcaframe.groups.scenarios.person_tracking.phase import PHASES

SIDES = ("left", "right")


class TrackingMonitor(Module):
    """Gaze error, mimic error and reacquisition time against the world's ground truth."""

    settle_time = Parameter(2.0, range=(0.0, 30.0),
                            doc="arms are judged only this long after they became active (s)")
    facing_deg = Parameter(30.0, range=(1.0, 180.0),
                           doc="arms are judged while the person faces the robot this closely")

    def __init__(self, name: str, **parameters):
        inputs = ("cam_x", "cam_y", "cam_z", "cam_roll", "cam_pitch", "cam_yaw",
                  "true_head_x", "true_head_y", "true_head_z",
                  "true_left_hand_x", "true_left_hand_y", "true_left_hand_z",
                  "true_right_hand_x", "true_right_hand_y", "true_right_hand_z", "true_yaw",
                  "left_arm_hand_x", "left_arm_hand_y", "left_arm_hand_z",
                  "right_arm_hand_x", "right_arm_hand_y", "right_arm_hand_z",
                  "base_x", "base_y", "base_theta", "visible", "speaking",
                  *(f"m_{p}" for p in PHASES))
        super().__init__(name, sensor_inputs=inputs,
                         sensor_outputs=("gaze_error_deg", "left_mimic_error",
                                         "right_mimic_error"), **parameters)
        self.reset()

    def reset(self) -> None:
        self.gaze_errors: list[float] = []
        self.mimic_errors: list[float] = []
        self.arms_active_for = 0.0
        self.spoke_at: float | None = None
        self.reacquisitions: list[float] = []
        self.phase_time = dict.fromkeys(PHASES, 0.0)

    def _in(self, name: str) -> float:
        return float(self.si[self.SI[name]])

    def sense(self) -> None:
        now, dt = self.time.now, self.time.dt
        phase = next((p for p in PHASES if self._in(f"m_{p}") > 0.5), "lost")
        self.phase_time[phase] += dt
        visible = self._in("visible") > 0.5
        cam = [self._in(f"cam_{a}") for a in "xyz"]
        pitch, yaw = self._in("cam_pitch"), self._in("cam_yaw")
        axis = (math.cos(yaw) * math.cos(pitch), math.sin(yaw) * math.cos(pitch),
                -math.sin(pitch))
        head = [self._in(f"true_head_{a}") for a in "xyz"]
        to_head = [h - c for h, c in zip(head, cam, strict=True)]
        norm = math.sqrt(sum(v * v for v in to_head)) or 1.0
        cosine = sum(a * v for a, v in zip(axis, to_head, strict=True)) / norm
        gaze = math.degrees(math.acos(max(-1.0, min(1.0, cosine))))
        if visible and phase in ("tracking", "turning"):
            self.gaze_errors.append(gaze)
        self.so[0] = gaze
        following = phase in ("tracking", "turning")
        self.arms_active_for = self.arms_active_for + dt if following else 0.0
        base = (self._in("base_x"), self._in("base_y"), self._in("base_theta"))
        towards_robot = math.atan2(base[1] - head[1], base[0] - head[0])
        facing = abs(wrap(self._in("true_yaw") - towards_robot)) <= math.radians(self.facing_deg)
        for k, side in enumerate(SIDES):
            mirrored = "right" if side == "left" else "left"
            truth = [self._in(f"true_{mirrored}_hand_{a}") for a in "xyz"]
            target = mimic_target(side, head, truth, base)
            hand = [self._in(f"{side}_arm_hand_{a}") for a in "xyz"]
            error = math.dist(hand, target)
            self.so[1 + k] = error
            if following and visible and facing and self.arms_active_for >= self.settle_time:
                self.mimic_errors.append(error)
        speaking = self._in("speaking") > 0.5
        if phase == "lost" and speaking and self.spoke_at is None:
            self.spoke_at = now
        if self.spoke_at is not None and visible:
            self.reacquisitions.append(now - self.spoke_at)
            self.spoke_at = None
