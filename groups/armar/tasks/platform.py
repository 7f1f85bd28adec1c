"""The platform's task interface on the Navigator: drive_to a goal pose (done on arrival,
failed when no path exists or the wheels' driver faults); turn_after_person (stand, and turn
on the spot after a person who leaves the head's pan range, until they are near the middle
again; done when the cameras lost them); turn_to_voice (turn on the spot until the cameras
face the voice; done when they see the person).

The person's bearing and the heading that faces the cameras to a voice come from the robot's
perception (`mcaframe.groups.armar.tasks.person`) on the inputs in ``PERSON_INPUTS``."""

from __future__ import annotations

import math

from mcaframe import Parameter
from mcaframe.task.interface import TaskInterface

from .driver_fault import FAULT_INPUT, fail_on_driver_fault
from .mimic import wrap

ARRIVED, NO_PATH = 3, -1  # NavStatus values
FAIL_NO_PATH = 1
BASE = ("base_x", "base_y", "base_theta", "base_omega")
HEAD_PAN = "head_pan"  # the head's measured pan, which the robot wires to its platform
PERSON_INPUTS = ("person_visible", "person_valid", "person_bearing", "search_valid",
                 "search_heading")
"""From perception: the cameras see the person; a bearing of the person (world azimuth from
the robot) is known, and it; a platform heading that would face the cameras to a voice is
known, and it."""


class PlatformTaskInterface(TaskInterface):
    """drive_to: the goal's x, y and yaw go to the navigator; the turns keep x, y and set the
    heading."""

    still_omega = Parameter(0.05, range=(0.0, 1.0),
                            doc="the platform counts as still under this turn rate (rad/s)")
    retarget_deg = Parameter(15.0, range=(1.0, 90.0),
                             doc="turn_after_person: on arrival, a person this far off the "
                                 "goal heading gets a new one (deg)")

    def __init__(self, name: str, catalogue, subsystem: str = "platform", **parameters):
        super().__init__(name, catalogue, subsystem,
                         sensor_inputs=("nav_status", FAULT_INPUT) + BASE + (HEAD_PAN,)
                         + PERSON_INPUTS,
                         sensor_outputs=("turning",),
                         controller_outputs=("goal_x", "goal_y", "goal_theta", "goal_mode"),
                         **parameters)

    def reset(self) -> None:
        super().reset()
        self.goal: tuple[float, float, float] | None = None
        self.elapsed = 0.0
        self.action = ""
        self.limits = (0.0, 0.0)  # turn_after_person: start and stop turning (rad)
        self.retarget = 0.0
        self.turning = False

    def begin(self, action: str, parameters: dict[str, object]) -> None:
        self.action = action
        self.elapsed = 0.0
        self.goal = None
        self.turning = False
        if action == "drive_to":
            x, y, _, _, _, yaw = parameters["goal"]  # type: ignore[misc]
            self.goal = (float(x), float(y), float(yaw))
        elif action == "turn_after_person":
            self.limits = (math.radians(float(parameters["head_range"])),  # type: ignore[arg-type]
                           math.radians(float(parameters["centred"])))  # type: ignore[arg-type]
        else:
            self.retarget = math.radians(float(parameters["retarget"]))  # type: ignore[arg-type]

    def end(self) -> None:
        self.goal = None
        self.turning = False

    def control(self) -> None:
        super().control()
        if fail_on_driver_fault(self):
            self.goal = None  # stop: the wheels no longer answer
            self.turning = False
        if self.running:
            self.elapsed += self.time.dt
            if self.action == "drive_to":
                self._drive()
            elif self.action == "turn_after_person":
                self._turn_after()
            else:
                self._turn_to_voice()
        co = self.co
        if self.goal is None:
            co[3] = 0.0
        else:
            co[0], co[1], co[2] = self.goal
            co[3] = 1.0

    def sense(self) -> None:
        super().sense()
        self.so[self.SO.turning] = 1.0 if self.turning else 0.0

    def _in(self, name: str) -> float:
        return float(self.si[self.SI[name]])

    def _drive(self) -> None:
        status = self._in("nav_status")
        fresh = self.elapsed > 2.5 * self.time.period  # the status answers the new goal
        if fresh and status == ARRIVED:
            self.succeed()
        elif fresh and status == NO_PATH:
            self.fail(FAIL_NO_PATH)

    def _face(self, heading: float) -> None:
        self.goal = (self._in("base_x"), self._in("base_y"), wrap(heading))

    def _turn_after(self) -> None:
        """Turn once the head (following the person) is beyond its range, until it is near
        the middle again and the platform is still."""
        if self._in("person_visible") <= 0.5:
            self.succeed()
            return
        if self._in("person_valid") <= 0.5:
            return
        bearing = self._in("person_bearing")
        off_axis = abs(self._in(HEAD_PAN))
        start, stop = self.limits
        if not self.turning and off_axis > start:
            self.turning = True
            self._face(bearing)
        elif self.turning:
            still = abs(self._in("base_omega")) < self.still_omega
            if off_axis < stop and still:
                self.turning = False
                self.goal = None  # stand
            elif self._in("nav_status") == ARRIVED and self.goal is not None and \
                    abs(wrap(bearing - self.goal[2])) > math.radians(self.retarget_deg):
                self._face(bearing)  # arrived, the person walked on: turn further

    def _turn_to_voice(self) -> None:
        if self._in("person_visible") > 0.5:
            self.succeed()
            return
        if self._in("search_valid") <= 0.5:
            return
        heading = self._in("search_heading")
        if self.goal is None or abs(wrap(heading - self.goal[2])) > self.retarget:
            self._face(heading)
