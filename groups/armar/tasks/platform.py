"""The platform's task interface: drive_to a goal pose on the Navigator (done on arrival,
failed when no path exists or the wheels' driver faults)."""

from __future__ import annotations

from mcaframe.task.interface import TaskInterface

from .driver_fault import FAULT_INPUT, fail_on_driver_fault

ARRIVED, NO_PATH = 3, -1  # NavStatus values
FAIL_NO_PATH = 1


class PlatformTaskInterface(TaskInterface):
    """drive_to: the goal's x, y and yaw go to the navigator."""

    def __init__(self, name: str, catalogue, subsystem: str = "platform", **parameters):
        super().__init__(name, catalogue, subsystem, sensor_inputs=("nav_status", FAULT_INPUT),
                         controller_outputs=("goal_x", "goal_y", "goal_theta", "goal_mode"),
                         **parameters)

    def reset(self) -> None:
        super().reset()
        self.goal: tuple[float, float, float] | None = None
        self.elapsed = 0.0

    def begin(self, action: str, parameters: dict[str, object]) -> None:
        x, y, _, _, _, yaw = parameters["goal"]  # type: ignore[misc]
        self.goal = (float(x), float(y), float(yaw))
        self.elapsed = 0.0

    def end(self) -> None:
        self.goal = None

    def control(self) -> None:
        super().control()
        if fail_on_driver_fault(self):
            self.goal = None  # stop: the wheels no longer answer
        if self.running:
            self.elapsed += self.time.dt
            status = float(self.si[0])
            fresh = self.elapsed > 2.5 * self.time.period  # the status answers the new goal
            if fresh and status == ARRIVED:
                self.succeed()
            elif fresh and status == NO_PATH:
                self.fail(FAIL_NO_PATH)
        co = self.co
        if self.goal is None:
            co[3] = 0.0
        else:
            co[0], co[1], co[2] = self.goal
            co[3] = 1.0
