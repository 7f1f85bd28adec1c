"""The person-tracking task program and its referee.

`TrackingTask` supplies what each subsystem does in each phase of the person-tracking net: the
head looks along the fused (vision + sound) bearing of the person, the arms mimic the tracked
hands (mirrored, mapped to the robot's shoulders: human-like postures come from the hand
controller's posture term), the platform turns after a person who leaves the head's range, or
towards a voice when the person is lost. It also turns perception into the net's events.

Turning to a voice: a microphone pair cannot tell front from back until it has turned a
little, so while the side is undecided the platform turns towards the voice's side (90 deg from
the pair's heading, where front and back meet); the resolver decides during that turn, and the
goal is renewed towards the voice, and to the fused bearing once that is confident.

`TrackingMonitor` judges against the world's ground truth: gaze error (camera axis to the true
head) while the person is visible, mimic error (robot hand to the mapping of the true hand)
while the person faces the robot (the mapping's premise) and once the arms had time to settle,
the time from the person starting to speak while lost to the cameras seeing them again, and the
bearing errors of vision alone, sound alone and the fused estimate (from the microphone pair's
midpoint to the true head).
"""

from __future__ import annotations

import math

from mcaframe import Module, Parameter

PHASES = ("lost", "tracking", "turning", "orienting")
EVENTS = ("person_seen", "person_lost", "head_at_limit", "head_centred", "voice_heard")
SIDES = ("left", "right")
ARM_ELEMENTS = ("x", "y", "z", "orient", "mode")
ROBOT_SHOULDER = (0.0, 0.22, 1.15)  # left shoulder in the platform frame (right: y mirrored)
PERSON_SHOULDER_DROP = 0.25  # shoulders this far below the top of the head
PERSON_SHOULDER_HALF_WIDTH = 0.20
MIMIC_SCALE = 0.9  # the robot's arm is a little shorter than a person's
MIMIC_REACH = 0.6  # never ask for more than this from the shoulder (m)
ARRIVED = 3  # NavStatus


def mimic_target(side: str, head, hand, base) -> list[float]:
    """Where the robot's `side` hand goes when it mirrors the person's opposite hand.

    The person is taken to face the robot; the hand is expressed relative to the person's own
    shoulder of that side (forward, outward, up), scaled, mirrored and added to the robot's
    shoulder, and kept within reach."""
    px, py, pz = head
    bx, by, theta = base
    fx, fy = bx - px, by - py
    norm = math.hypot(fx, fy) or 1.0
    fx, fy = fx / norm, fy / norm  # the person's forward: towards the robot
    lx, ly = -fy, fx  # the person's left
    outward = -1.0 if side == "left" else 1.0  # robot's left mirrors the person's right hand
    sx = px + outward * PERSON_SHOULDER_HALF_WIDTH * lx
    sy = py + outward * PERSON_SHOULDER_HALF_WIDTH * ly
    sz = pz - PERSON_SHOULDER_DROP
    rx, ry, rz = hand[0] - sx, hand[1] - sy, hand[2] - sz
    forward = rx * fx + ry * fy
    out = outward * (rx * lx + ry * ly)  # how far the hand is out to its own side
    c, s = math.cos(theta), math.sin(theta)
    side_sign = 1.0 if side == "left" else -1.0
    ox, oy, oz = ROBOT_SHOULDER
    oy *= side_sign
    shoulder = (bx + c * ox - s * oy, by + s * ox + c * oy, oz)
    lateral = side_sign * out  # outward for the robot's hand of that side
    dx = MIMIC_SCALE * (c * forward - s * lateral)
    dy = MIMIC_SCALE * (s * forward + c * lateral)
    dz = MIMIC_SCALE * rz
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    if length > MIMIC_REACH:
        k = MIMIC_REACH / length
        dx, dy, dz = dx * k, dy * k, dz * k
    return [shoulder[0] + dx, shoulder[1] + dy, shoulder[2] + dz]


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class TrackingTask(Module):
    """Task parameters per phase of the person-tracking net, and the net's events."""

    head_range_deg = Parameter(55.0, range=(5.0, 85.0),
                               doc="head pan beyond which the platform turns after the person")
    centred_deg = Parameter(10.0, range=(1.0, 45.0),
                            doc="head pan under which the platform may stop turning")
    retarget_deg = Parameter(15.0, range=(1.0, 90.0),
                             doc="a platform heading goal this far off the wanted one is renewed")
    confident_deg = Parameter(10.0, range=(0.1, 90.0),
                              doc="fused bearing sigma under which the platform turns to it")
    voice_frames = Parameter(3, range=(1, 1000),
                             doc="consecutive localised frames that count as a voice heard")

    def __init__(self, name: str, **parameters):
        sensed = tuple(f"m_{p}" for p in PHASES) + (
            "person_visible", "person_lost", "person_x", "person_y", "person_z",
            "left_hand_visible", "left_hand_x", "left_hand_y", "left_hand_z",
            "right_hand_visible", "right_hand_x", "right_hand_y", "right_hand_z",
            "head_q_head_pan", "platform_base_x", "platform_base_y", "platform_base_theta",
            "platform_base_omega", "platform_nav_status", "voice_valid", "voice_resolved",
            "voice_azimuth", "mic_heading", "fused_valid", "fused_bearing", "fused_sigma",
            "fused_x", "fused_y")
        commands = ("head_gaze_x", "head_gaze_y", "head_gaze_z", "head_gaze_mode")
        commands += tuple(f"{s}_arm_target_{a}" for s in SIDES for a in ARM_ELEMENTS)
        commands += ("platform_goal_x", "platform_goal_y", "platform_goal_theta",
                     "platform_goal_mode")
        super().__init__(name, sensor_inputs=sensed, controller_outputs=commands + EVENTS,
                         **parameters)
        self.reset()

    def reset(self) -> None:
        self.phase = ""
        self.goal_theta: float | None = None
        self.goal_xy = (0.0, 0.0)
        self.arm_targets: dict[str, list[float] | None] = dict.fromkeys(SIDES)
        self.voice_run = 0
        self.probe: float | None = None  # the heading turned to while front/back is undecided

    def _in(self, name: str) -> float:
        return float(self.si[self.SI[name]])

    def _out(self, **values: float) -> None:
        co, index = self.co, self.CO
        for name, value in values.items():
            co[index[name]] = value

    def control(self) -> None:
        phase = next((p for p in PHASES if self._in(f"m_{p}") > 0.5), "lost")
        if phase != self.phase:
            self.phase = phase
            self.goal_theta = None
            self.probe = None
        co = self.co
        co[self.CO.person_seen:self.CO.voice_heard + 1] = 0.0
        pan = self._in("head_q_head_pan")
        visible = self._in("person_visible") > 0.5
        self.voice_run = self.voice_run + 1 if self._in("voice_valid") > 0.5 else 0
        if phase == "lost":
            self._out(person_seen=float(visible),
                      voice_heard=float(self.voice_run >= self.voice_frames))
            return
        if phase == "orienting":
            self._orient()
            self._out(person_seen=float(visible))
            return
        self._follow()
        self._out(person_lost=self._in("person_lost"))
        if phase == "tracking":
            self._out(platform_goal_mode=0.0,
                      head_at_limit=float(abs(pan) > math.radians(self.head_range_deg)))
        else:  # turning: bring the person back to the middle of the head's range
            self._turn_to(self._person_bearing())
            still = abs(self._in("platform_base_omega")) < 0.05
            centred = abs(pan) < math.radians(self.centred_deg)
            self._out(head_centred=float(centred and still))

    def _person_bearing(self) -> float:
        """World bearing of the person: the fused estimate, or the visual track before it."""
        if self._in("fused_valid") > 0.5:
            return self._in("fused_bearing")
        return math.atan2(self._in("person_y") - self._in("platform_base_y"),
                          self._in("person_x") - self._in("platform_base_x"))

    def _follow(self) -> None:
        """The head looks along the fused bearing, at the seen range and height."""
        fused = self._in("fused_valid") > 0.5
        self._out(head_gaze_x=self._in("fused_x" if fused else "person_x"),
                  head_gaze_y=self._in("fused_y" if fused else "person_y"),
                  head_gaze_z=self._in("person_z"), head_gaze_mode=1.0)
        head = (self._in("person_x"), self._in("person_y"), self._in("person_z"))
        base = (self._in("platform_base_x"), self._in("platform_base_y"),
                self._in("platform_base_theta"))
        for side in SIDES:
            mirrored = "right" if side == "left" else "left"
            if self._in(f"{mirrored}_hand_visible") > 0.5:
                hand = [self._in(f"{mirrored}_hand_{a}") for a in "xyz"]
                self.arm_targets[side] = mimic_target(side, head, hand, base)
            target = self.arm_targets[side]
            if target is None:
                self._out(**{f"{side}_arm_target_mode": 0.0})
                continue
            x, y, z = target
            self._out(**{f"{side}_arm_target_x": x, f"{side}_arm_target_y": y,
                         f"{side}_arm_target_z": z, f"{side}_arm_target_orient": 0.0,
                         f"{side}_arm_target_mode": 2.0})

    def _turn_to(self, heading: float) -> None:
        renew = self.goal_theta is None or (
            self._in("platform_nav_status") == ARRIVED
            and abs(_wrap(heading - self.goal_theta)) > math.radians(self.retarget_deg))
        if renew:
            self.goal_theta = _wrap(heading)
            self.goal_xy = (self._in("platform_base_x"), self._in("platform_base_y"))
        self._out(platform_goal_x=self.goal_xy[0], platform_goal_y=self.goal_xy[1],
                  platform_goal_theta=self.goal_theta, platform_goal_mode=1.0)

    def _orient(self) -> None:
        """Turn the platform so the cameras (which the head holds at its last pan) face the
        person: along the fused bearing once it is confident, else along the voice's resolved
        bearing, else towards the voice's side to let the microphones tell front from back."""
        wanted = None
        if self._in("fused_valid") > 0.5 and \
                self._in("fused_sigma") < math.radians(self.confident_deg):
            wanted = self._in("fused_bearing")
        elif self._in("voice_valid") > 0.5:
            heading, azimuth = self._in("mic_heading"), self._in("voice_azimuth")
            if self._in("voice_resolved") > 0.5:
                wanted = heading + azimuth
                self.probe = wanted  # aimed: an undecided frame later keeps this aim
            else:
                if self.probe is None:
                    self.probe = heading + math.copysign(math.pi / 2.0, azimuth)
                wanted = self.probe
        if wanted is not None:
            goal = _wrap(wanted - self._in("head_q_head_pan"))  # cameras = platform + pan
            if self.goal_theta is None or abs(_wrap(goal - self.goal_theta)) > \
                    math.radians(self.retarget_deg):
                self.goal_theta = goal
                self.goal_xy = (self._in("platform_base_x"), self._in("platform_base_y"))
        if self.goal_theta is not None:
            self._out(platform_goal_x=self.goal_xy[0], platform_goal_y=self.goal_xy[1],
                      platform_goal_theta=self.goal_theta, platform_goal_mode=1.0)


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
        facing = abs(_wrap(self._in("true_yaw") - towards_robot)) <= math.radians(self.facing_deg)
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
