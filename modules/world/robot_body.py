"""Where the robot's body really is in the world: forward kinematics from measured joints.

The world needs the robot's true hand and camera poses to decide what the cameras see and
what a gripper touches. They follow from the joint positions the boards report and the
platform pose, through the same robot model the controllers use (pinocchio); the world owns
its own KinematicState, so nothing it computes disturbs a controller's.

Outputs per frame: x, y, z; for frames listed in `axes` also the world directions of the
frame's x axis (`fwd_*`, a camera_link's optical axis) and z axis (`up_*`).
"""

from __future__ import annotations

from collections.abc import Sequence

from mcaframe import Module
from mcaframe.modules.kinematics.robot_model import BASE_COORDINATES, RobotModel


class RobotBody(Module):
    """World poses of chosen robot frames from joint positions and the platform pose."""

    def __init__(self, name: str, robot: RobotModel, joints: Sequence[str],
                 frames: Sequence[str], axes: Sequence[str] = (), *,
                 input_names: Sequence[str] | None = None, **parameters):
        self.robot = robot
        self.joints = tuple(joints)
        self.frames = tuple(frames)
        self.axes = tuple(axes)
        names = tuple(input_names) if input_names is not None else self.joints
        inputs = tuple(BASE_COORDINATES) + names
        outputs = [f"{f}_{a}" for f in self.frames for a in "xyz"]
        outputs += [f"{f}_{d}_{a}" for f in self.axes for d in ("fwd", "up") for a in "xyz"]
        super().__init__(name, sensor_inputs=inputs, sensor_outputs=outputs, **parameters)
        self.state = robot.new_state()
        self._q_index = robot.q_indices(self.joints)
        self._frame_ids = [robot.frame_id(f) for f in self.frames]
        self._axis_ids = [robot.frame_id(f) for f in self.axes]

    def sense(self) -> None:
        si = self.si
        state = self.state
        state.set_base(float(si[0]), float(si[1]), float(si[2]))
        state.q[self._q_index] = si[3:]
        state.update()
        so = self.so
        k = 0
        for fid in self._frame_ids:
            so[k:k + 3] = state.placement(fid).translation
            k += 3
        for fid in self._axis_ids:
            rotation = state.placement(fid).rotation
            so[k:k + 3] = rotation[:, 0]
            so[k + 3:k + 6] = rotation[:, 2]
            k += 6

    def reset(self) -> None:
        self.state = self.robot.new_state()
