"""What the simulated person does, step by step: walk, stand, speak, offer, gesture.

A script is data (a tuple of `Step`s), so a scenario states its person's behaviour in a few
lines and a test can reason about it (when the person speaks, where the hands are). The
`PersonMotion` here is pure kinematics of a human body: given the script and the time it
answers where the head and the hands are; `Person` (person.py) turns that into a Module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import WorldError

HAND_POSES = ("rest", "offer", "wave", "circle", "reach")

HEAD_HEIGHT = 1.65
SHOULDER_HEIGHT = 1.40
SHOULDER_HALF_WIDTH = 0.20
REST_HAND = (0.05, 0.22, 0.85)  # forward, lateral (positive = that hand's side), height
OFFER_HAND = (0.40, 0.05, 1.00)  # right hand held out at chest height, towards the robot
BODY_RADIUS = 0.25  # footprint of a standing person, for clearance
HAND_SPEED = 0.6  # m/s: hands move to a new pose at most this fast (calmly; never teleport)


@dataclass(frozen=True)
class Step:
    """One step of the script.

    walk_to: (x, y) to walk to in a straight line at `speed` (the step lasts until arrival, or
      `duration` if that is longer). face: (x, y) the person looks at (default: walking
      direction, or the previous heading). speak: talking during the step. hands: one of
      HAND_POSES; "circle" draws circles of `amplitude` m with period `period` s, "wave" moves
      the hands up and down. until_taken: an "offer" step ends early once the bottle is taken.
    """

    duration: float = 0.0
    walk_to: tuple[float, float] | None = None
    speed: float = 0.8
    face: tuple[float, float] | None = None
    speak: bool = False
    hands: str = "rest"
    amplitude: float = 0.12
    period: float = 4.0
    until_taken: bool = False

    def __post_init__(self):
        if self.hands not in HAND_POSES:
            raise WorldError(f"person step: hands {self.hands!r} is not one of {HAND_POSES}")
        if self.duration < 0 or self.speed <= 0:
            raise WorldError(f"person step: duration {self.duration} must be >= 0 and speed "
                             f"{self.speed} > 0")
        if self.walk_to is None and self.duration == 0 and not self.until_taken:
            raise WorldError("person step: a step without walk_to needs a duration > 0")


class PersonMotion:
    """The script's body kinematics: advance(dt) moves the person; positions are read after."""

    def __init__(self, script: tuple[Step, ...], start: tuple[float, float], yaw: float = 0.0):
        if not script:
            raise WorldError("person script is empty")
        self.script = tuple(script)
        self.start = (float(start[0]), float(start[1]))
        self.start_yaw = float(yaw)
        self.reset()

    def reset(self) -> None:
        self.x, self.y = self.start
        self.yaw = self.start_yaw
        self.index = 0
        self.step_time = 0.0
        self.time = 0.0
        self.speed = 0.0
        self.hands = {side: self._pose_offset(side) for side in ("left", "right")}

    @property
    def step(self) -> Step:
        return self.script[min(self.index, len(self.script) - 1)]

    @property
    def finished(self) -> bool:
        return self.index >= len(self.script)

    def advance(self, dt: float, bottle_taken: bool = False) -> None:
        self.time += dt
        self.speed = 0.0
        if self.finished:
            return
        step = self.script[self.index]
        self.step_time += dt
        arrived = True
        if step.walk_to is not None:
            dx, dy = step.walk_to[0] - self.x, step.walk_to[1] - self.y
            distance = math.hypot(dx, dy)
            travel = min(distance, step.speed * dt)
            if distance > 1e-9:
                self.x += dx / distance * travel
                self.y += dy / distance * travel
                self.speed = travel / dt if dt > 0 else 0.0
                if step.face is None:
                    self.yaw = math.atan2(dy, dx)
            arrived = distance - travel <= 1e-6
        if step.face is not None:
            self.yaw = math.atan2(step.face[1] - self.y, step.face[0] - self.x)
        done = arrived and self.step_time >= step.duration
        if step.until_taken and bottle_taken and arrived:
            done = True
        if done:
            self.index += 1
            self.step_time = 0.0
        self._move_hands(dt)

    def _move_hands(self, dt: float) -> None:
        """Hands approach the current step's pose at HAND_SPEED (in the body frame)."""
        limit = HAND_SPEED * dt
        for side, current in self.hands.items():
            wanted = self._pose_offset(side)
            delta = [w - c for w, c in zip(wanted, current, strict=True)]
            distance = math.sqrt(sum(d * d for d in delta))
            if distance <= limit or distance < 1e-12:
                self.hands[side] = wanted
            else:
                k = limit / distance
                self.hands[side] = tuple(c + k * d for c, d in zip(current, delta, strict=True))

    # -- body points in the world frame -------------------------------------------------------
    def _body_point(self, forward: float, left: float, up: float) -> tuple[float, float, float]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (self.x + c * forward - s * left, self.y + s * forward + c * left, up)

    def head(self) -> tuple[float, float, float]:
        return self._body_point(0.0, 0.0, HEAD_HEIGHT)

    def hand(self, side: str) -> tuple[float, float, float]:
        """World position of the "left" or "right" hand (moving towards the step's pose)."""
        return self._body_point(*self.hands[side])

    def _pose_offset(self, side: str) -> tuple[float, float, float]:
        """The current step's hand pose: (forward, left, up) in the person's body frame."""
        sign = 1.0 if side == "left" else -1.0
        step = self.step if not self.finished else Step(duration=1.0)
        pose = step.hands
        t = self.step_time
        if pose == "offer" and side == "right":
            f, l_, u = OFFER_HAND
            return (f, sign * l_, u)
        if pose == "circle":
            phase = 2.0 * math.pi * t / step.period + (0.0 if side == "left" else math.pi)
            a = step.amplitude
            return (0.35 + a * math.cos(phase),
                    sign * (SHOULDER_HALF_WIDTH + 0.1 + a * math.sin(phase)),
                    SHOULDER_HEIGHT - 0.25 + a * math.sin(phase))
        if pose == "wave":
            lift = step.amplitude * math.sin(2.0 * math.pi * t / step.period)
            return (0.30, sign * (SHOULDER_HALF_WIDTH + 0.15), SHOULDER_HEIGHT - 0.2 + lift)
        if pose == "reach":
            return (0.45, sign * SHOULDER_HALF_WIDTH, SHOULDER_HEIGHT - 0.1)
        f, l_, u = REST_HAND
        return (f, sign * l_, u)
