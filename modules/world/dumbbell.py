"""A lightweight dumbbell lifted by both hands: the object of the dual-arm experiment.

While both grippers hold a handle the dumbbell is carried by the two hands: its centre is the
midpoint of the grasp points and its axis the line between them, so the two quantities the
experiment judges come straight out of the hands' positions: tilt (axis against the horizontal)
and stretch (hand distance now minus hand distance when the second hand closed, the grasp
width: a rigid bar would feel any change as internal force). With
fewer than two hands it rests where it was put down (on its stand, or dropped on the floor).
"""

from __future__ import annotations

import math

from mcaframe import Module, Parameter

from .grasp import GRAVITY
from .scene import Box

SIDES = ("left", "right")


class Dumbbell(Module):
    """A two-handled bar: grasp both handles, then its pose follows the hands."""

    sensor_inputs = ("left_tcp_x", "left_tcp_y", "left_tcp_z", "left_grip",
                     "right_tcp_x", "right_tcp_y", "right_tcp_z", "right_grip")
    sensor_outputs = ("x", "y", "z", "tilt_deg", "stretch", "held_left", "held_right", "lifted",
                      "dropped", "left_handle_x", "left_handle_y", "left_handle_z",
                      "right_handle_x", "right_handle_y", "right_handle_z", "wrist_load",
                      "mass_per_hand", "grasp_width")

    width = Parameter(0.30, range=(0.05, 1.0), doc="distance between the two grasp points (m)")
    capture_radius = Parameter(0.03, range=(0.001, 0.2),
                               doc="a closing gripper captures a handle within this distance (m)")
    mass = Parameter(1.0, range=(0.05, 10.0), doc="kg, shared by both wrists while lifted")

    def __init__(self, name: str, stand: Box, **parameters):
        super().__init__(name, **parameters)
        self.stand = stand
        self.reset()

    def reset(self) -> None:
        self.centre = [self.stand.x, self.stand.y, self.stand.top + 0.03]
        self.axis = [0.0, 1.0, 0.0]  # from right handle to left handle
        self.held = {"left": False, "right": False}
        self.grip = {"left": False, "right": False}
        self.dropped = False
        self.grasp_width = 0.0

    def handle(self, side: str) -> list[float]:
        sign = 0.5 if side == "left" else -0.5
        return [c + sign * self.width * a for c, a in zip(self.centre, self.axis, strict=True)]

    def sense(self) -> None:
        si = self.si
        tcp = {"left": (float(si[0]), float(si[1]), float(si[2])),
               "right": (float(si[4]), float(si[5]), float(si[6]))}
        grip = {"left": bool(si[3] > 0.5), "right": bool(si[7] > 0.5)}
        lifted_before = self.held["left"] and self.held["right"]
        for side in SIDES:
            if grip[side] and not self.grip[side]:
                self.held[side] = math.dist(tcp[side], self.handle(side)) <= self.capture_radius
            elif not grip[side]:
                self.held[side] = False
            self.grip[side] = grip[side]
        lifted = self.held["left"] and self.held["right"]
        if lifted and not lifted_before:
            self.grasp_width = math.dist(tcp["left"], tcp["right"])
        if lifted:
            left, right = tcp["left"], tcp["right"]
            self.centre = [(a + b) / 2.0 for a, b in zip(left, right, strict=True)]
            span = math.dist(left, right)
            if span > 1e-9:
                self.axis = [(a - b) / span for a, b in zip(left, right, strict=True)]
        elif lifted_before:
            on_stand = self.stand.contains_xy(self.centre[0], self.centre[1]) and \
                abs(self.centre[2] - (self.stand.top + 0.03)) < 0.05
            if not on_stand:
                self.dropped = True
                self.centre[2] = 0.03
            self.axis = [self.axis[0], self.axis[1], 0.0]
        stretch = math.dist(tcp["left"], tcp["right"]) - self.grasp_width if lifted else 0.0
        horizontal = math.hypot(self.axis[0], self.axis[1])
        tilt = math.degrees(math.atan2(abs(self.axis[2]), horizontal))
        self.so[:] = (*self.centre, tilt, stretch, self.held["left"], self.held["right"], lifted,
                      self.dropped, *self.handle("left"), *self.handle("right"),
                      self.mass * GRAVITY / 2.0 if lifted else 0.0,
                      self.mass / 2.0 if lifted else 0.0, self.grasp_width)
