"""GazeController: look at a 3D point with a pan/tilt head, within the head's joint limits.

Controller inputs `gaze_x, gaze_y, gaze_z` (world frame, or platform frame when `world_frame`
is off) and `gaze_mode` (0 hold, 1 look). Each cycle a few warm-started pointing iterations
follow a moving target and compensate torso and platform motion (both are sensor inputs).
`gaze_status`: 0 idle, 1 turning, 2 on target (measured error <= on_target), -1 target
outside the head's range (angles held at the limit).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from enum import IntEnum

import numpy as np
import pinocchio as pin

from mcaframe import Module, Parameter
from mcaframe.modules.small_vectors import all_finite, same_values

from .gaze import GazeSolver
from .robot_model import ConfigurationInput, RobotModel

GAZE_TARGET = ("gaze_x", "gaze_y", "gaze_z", "gaze_mode")




class GazeStatus(IntEnum):
    IDLE = 0
    TURNING = 1
    ON_TARGET = 2
    OUT_OF_RANGE = -1


class GazeController(Module):
    """Pan/tilt angles that point `camera_frame`'s `axis` at the gaze target."""

    iterations = Parameter(2, range=(1, 20), doc="pointing iterations per cycle (warm start)")
    on_target = Parameter(math.radians(1.0), range=(1e-4, 0.5),
                          doc="measured gaze error (rad) counted as on target")
    world_frame = Parameter(True, doc="gaze target in the world frame; off: platform frame")

    def __init__(
        self,
        name: str,
        robot: RobotModel,
        joints: Sequence[str],
        camera_frame: str,
        axis: Sequence[float] = (1.0, 0.0, 0.0),
        **parameter_values,
    ):
        inputs = robot.configuration_elements([camera_frame])
        self.joints = tuple(joints)
        super().__init__(
            name,
            sensor_inputs=inputs,
            sensor_outputs=("gaze_status", "gaze_error"),
            controller_inputs=GAZE_TARGET,
            controller_outputs=[f"q_{j}" for j in self.joints],
            **parameter_values,
        )
        self.solver = GazeSolver(robot, self.joints, camera_frame, axis)
        self._input = ConfigurationInput(robot, inputs)
        self.measured = robot.new_state()
        self.command = robot.new_state()
        context = np.ones(robot.model.nq, dtype=bool)
        context[self.solver.qi] = False
        self._context_q = np.flatnonzero(context)
        self.reset()

    def reset(self) -> None:
        self._initialized = False
        self._looking = False
        self._within_limits = True
        self._target = np.zeros(3)
        self._converged = False
        self._solved_context: np.ndarray | None = None

    def sense(self) -> None:
        m = self.measured
        self._input.load(self.si, m)
        if not self.world_frame:
            m.q[0:3] = 0.0
        so = self.so
        if not self._looking:
            so[0] = float(GazeStatus.IDLE)
            so[1] = 0.0
            return
        pin.forwardKinematics(m.model, m.data, m.q)
        cam = pin.updateFramePlacement(m.model, m.data, self.solver.camera_id)
        a = cam.rotation @ self.solver.axis
        d = self._target - cam.translation
        c = pin.skew(a) @ d
        error = math.atan2(math.sqrt(c @ c), float(a @ d))
        so[1] = error
        if not self._within_limits:
            so[0] = float(GazeStatus.OUT_OF_RANGE)
        else:
            so[0] = float(GazeStatus.ON_TARGET if error <= self.on_target else GazeStatus.TURNING)

    def control(self) -> None:
        cmd = self.command
        if not self._initialized:
            cmd.q[:] = self.measured.q
            self._initialized = True
        cmd.q[self._context_q] = self.measured.q[self._context_q]
        ci = self.ci
        self._looking = ci[3] > 0.5 and all_finite(ci[:3])  # no target: hold
        if self._looking:
            context = cmd.q[self._context_q]
            if (self._converged and same_values(ci[:3], self._target)
                    and same_values(context, self._solved_context)):
                self.co[:] = cmd.q[self.solver.qi]
                return  # same target, same torso and base: the same angles
            self._target = ci[:3].copy()
            result = self.solver.solve(cmd, self._target, max_iterations=self.iterations)
            self._within_limits = result.within_limits
            self._converged = result.error <= self.solver.tolerance
            self._solved_context = context
        self.co[:] = cmd.q[self.solver.qi]
