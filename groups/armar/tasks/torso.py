"""The torso's task interface: move_joints to waist angles on the JointTrajectory."""

from __future__ import annotations

from mcaframe.task.interface import TaskInterface

from ..model import TORSO_JOINTS
from .driver_fault import FAULT_INPUT, fail_on_driver_fault

REACHED = 3  # JointTrajectory status


class TorsoTaskInterface(TaskInterface):
    """move_joints: yaw, pitch, roll targets and the move flag."""

    def __init__(self, name: str, catalogue, subsystem: str = "torso", **parameters):
        super().__init__(name, catalogue, subsystem, sensor_inputs=("posture_status", FAULT_INPUT),
                         controller_outputs=tuple(f"target_{j}" for j in TORSO_JOINTS)
                         + ("move",), **parameters)

    def reset(self) -> None:
        super().reset()
        self.joints: tuple[float, ...] | None = None
        self.elapsed = 0.0

    def begin(self, action: str, parameters: dict[str, object]) -> None:
        self.joints = tuple(float(v) for v in parameters["joints"])  # type: ignore[union-attr]
        self.elapsed = 0.0

    def end(self) -> None:
        self.joints = None

    def control(self) -> None:
        super().control()
        fail_on_driver_fault(self)
        if self.running:
            self.elapsed += self.time.dt
            if self.elapsed > 2.5 * self.time.period and float(self.si[0]) == REACHED:
                self.succeed()
        co = self.co
        if self.joints is None:
            co[3] = 0.0
        else:
            co[0], co[1], co[2] = self.joints
            co[3] = 1.0
