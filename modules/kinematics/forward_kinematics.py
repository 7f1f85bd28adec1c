"""ForwardKinematics: world poses of chosen frames from measured joint angles, as sensor data.

Robot-independent: the sensor inputs are derived from the model (every joint that moves one of
the frames, plus the planar base pose if the model has one), the outputs from the frame names.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pinocchio as pin

from mcaframe import Module

from .robot_model import ConfigurationInput, RobotModel

POSE_FIELDS = ("x", "y", "z", "roll", "pitch", "yaw")
_SI_LIST = "si (list)"  # key of si_changed's snapshot, beside the kernel's own "si"


def pose_elements(prefix: str) -> list[str]:
    return [f"{prefix}_{field}" for field in POSE_FIELDS]


def si_changed(module: Module) -> bool:
    """`module.changed("si")` by list equality instead of np.array_equal (a few us less per
    call; same answers: 0.0 == -0.0, nan != nan, True the first time). The snapshot lives in
    the module's own snapshot dict, so compiling and plan.reset() forget it just the same."""
    snapshots = module._changed_snapshots
    current = module.si.tolist()
    if snapshots.get(_SI_LIST) == current:
        return False
    snapshots[_SI_LIST] = current
    return True


def forget_si(module: Module) -> None:
    """The next `si_changed(module)` answers True."""
    module._changed_snapshots.pop(_SI_LIST, None)


def write_pose(out: np.ndarray, start: int, placement: pin.SE3) -> None:
    out[start:start + 3] = placement.translation
    out[start + 3:start + 6] = pin.rpy.matrixToRpy(placement.rotation)


class ForwardKinematics(Module):
    """Sensor outputs `<prefix>_x, _y, _z, _roll, _pitch, _yaw` per frame (URDF RPY, world).

    `prefixes` maps frame name -> element prefix (default: the frame name).
    """

    def __init__(
        self,
        name: str,
        robot: RobotModel,
        frames: Sequence[str],
        *,
        prefixes: Mapping[str, str] | None = None,
        **parameter_values,
    ):
        prefixes = dict(prefixes or {})
        self.robot = robot
        self.frames = tuple(frames)
        self.frame_ids = [robot.frame_id(f) for f in self.frames]
        inputs = robot.configuration_elements(self.frames)
        outputs = [e for f in self.frames for e in pose_elements(prefixes.get(f, f))]
        super().__init__(name, sensor_inputs=inputs, sensor_outputs=outputs, **parameter_values)
        self.kin = robot.new_state()
        self._input = ConfigurationInput(robot, inputs)

    def sense(self) -> None:
        if not si_changed(self):
            return  # same joint angles: same poses
        state = self.kin
        self._input.load(self.si, state)
        pin.forwardKinematics(state.model, state.data, state.q)
        so = self.so
        for k, fid in enumerate(self.frame_ids):
            write_pose(so, 6 * k, pin.updateFramePlacement(state.model, state.data, fid))
