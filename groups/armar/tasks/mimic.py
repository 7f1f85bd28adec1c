"""Mimicking a person: where the robot's hand goes to mirror a person's hand facing it.

The person is taken to face the robot; the hand is expressed relative to the person's own
shoulder of that side (forward, outward, up), scaled, mirrored and added to the robot's
shoulder, and kept within reach. The arms' ``mimic_person`` action and the person-tracking
referee share it."""

from __future__ import annotations

import math

ROBOT_SHOULDER = (0.0, 0.22, 1.15)  # left shoulder in the platform frame (right: y mirrored)
PERSON_SHOULDER_DROP = 0.25  # shoulders this far below the top of the head
PERSON_SHOULDER_HALF_WIDTH = 0.20
MIMIC_SCALE = 0.9  # the robot's arm is a little shorter than a person's
MIMIC_REACH = 0.6  # never ask for more than this from the shoulder (m)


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


def wrap(angle: float) -> float:
    """The angle in [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
