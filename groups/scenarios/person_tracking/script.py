"""The person's script in the person-tracking room (seed paper, Section 5): gesture in front,
talking; walk to the robot's left beyond the head's pan range; hide behind the room divider
(out of the cameras' sight); come round to the robot's back; call; gesture again."""

from __future__ import annotations

from mcaframe.modules.world import Step

START = (2.0, -0.2)  # where the person stands at first, in front of the robot


def person_script() -> list[Step]:
    """Gesture in front (talking after a second), walk left past the head's range (talking on
    the first stretch), hide behind the divider, come round to the robot's back, call, gesture
    again."""
    robot = (0.0, 0.0)
    return [
        Step(duration=1.0, face=robot, hands="circle", period=6.0, amplitude=0.1),
        Step(duration=3.0, face=robot, speak=True, hands="circle", period=6.0, amplitude=0.1),
        Step(walk_to=(1.6, 1.2), speed=0.6, face=robot, speak=True, hands="wave", period=6.0,
             amplitude=0.1),
        Step(walk_to=(0.6, 1.7), speed=0.6, face=robot, hands="wave", period=6.0, amplitude=0.1),
        Step(duration=2.5, face=robot, hands="circle", period=6.0, amplitude=0.1),
        Step(walk_to=(2.3, 2.0), speed=1.0),
        Step(walk_to=(2.3, 2.9), speed=1.0),
        Step(walk_to=(-1.9, 2.9), speed=1.2),
        Step(walk_to=(-2.0, 0.4), speed=1.2),
        Step(duration=0.5, face=robot),
        Step(duration=4.0, face=robot, speak=True, hands="wave", period=6.0, amplitude=0.1),
        Step(duration=5.0, face=robot, hands="circle", period=6.0, amplitude=0.1),
    ]
