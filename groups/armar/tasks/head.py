"""The head's task interface: look_at an object (done once the gaze is on it, or that long
after with ``hold``, following the object meanwhile), track_person (the gaze follows the
person's head for a while) and follow_person (it follows them until the cameras lost them),
on the GazeController."""

from __future__ import annotations

from mcaframe import Parameter
from mcaframe.modules.kinematics.gaze_controller import GAZE_TARGET
from mcaframe.task.catalogue import Catalogue
from mcaframe.task.interface import TaskInterface

from .catalogue import TRACKED
from .driver_fault import FAULT_INPUT, fail_on_driver_fault
from .tracked import ObjectPositions, tracked_inputs

ON_TARGET, OUT_OF_RANGE = 2, -1  # gaze_status values
FAIL_OUT_OF_RANGE, FAIL_NOT_SEEN = 1, 2
"""Failure codes: the target is outside the head's range; the object was not seen in time
(and `FAIL_DRIVER_FAULT` of driver_fault.py)."""


class HeadTaskInterface(TaskInterface):
    """Gaze targets from tracked objects (or their global-model pose)."""

    settle_time = Parameter(0.2, range=(0.0, 10.0),
                            doc="the gaze must stay on target this long for look_at (s)")
    search_timeout = Parameter(10.0, range=(0.1, 600.0),
                               doc="the action fails when its object stays unseen this long (s)")

    def __init__(self, name: str, catalogue: Catalogue, subsystem: str = "head", *,
                 objects: tuple[str, ...] = TRACKED, **parameters):
        super().__init__(name, catalogue, subsystem,
                         sensor_inputs=("gaze_status",) + tracked_inputs(objects) + (FAULT_INPUT,),
                         controller_outputs=GAZE_TARGET, **parameters)
        self.objects = ObjectPositions(self, catalogue, objects)

    def reset(self) -> None:
        super().reset()
        self.action = ""
        self.object = ""
        self.gaze: list[float] | None = None
        self.elapsed = 0.0
        self.unseen_for = 0.0
        self.on_target_for = 0.0
        self.duration = 0.0

    def begin(self, action: str, parameters: dict[str, object]) -> None:
        self.action = action
        self.elapsed = 0.0
        self.unseen_for = 0.0
        self.on_target_for = 0.0
        if action == "look_at":
            self.object = str(parameters["object"])
            self.duration = float(parameters["hold"])  # type: ignore[arg-type]
            self.on_target_at: float | None = None
        elif action == "follow_person":
            self.object = "person"
            self.duration = 0.0
        else:
            self.object = "person"
            self.duration = float(parameters["duration"])  # type: ignore[arg-type]

    def end(self) -> None:
        self.gaze = None

    def control(self) -> None:
        super().control()
        fail_on_driver_fault(self)
        if self.running:
            self.elapsed += self.time.dt
            seen = self.objects.position(self.object)
            if seen is not None:
                self.gaze = seen
                self.unseen_for = 0.0
            else:
                self.unseen_for += self.time.dt
            status = float(self.si[self.SI["gaze_status"]])
            if status == ON_TARGET and seen is not None:
                self.on_target_for += self.time.dt
            else:
                self.on_target_for = 0.0
            if self.action == "look_at":
                if status == OUT_OF_RANGE and self.elapsed > 2.5 * self.time.period:
                    self.fail(FAIL_OUT_OF_RANGE)
                elif self.gaze is None and self.elapsed > self.search_timeout:
                    self.fail(FAIL_NOT_SEEN)
                elif self.on_target_for >= self.settle_time and self.on_target_at is None:
                    self.on_target_at = self.elapsed
                if self.on_target_at is not None \
                        and self.elapsed - self.on_target_at >= self.duration:
                    self.succeed()
            elif self.action == "follow_person":
                if seen is None:
                    self.succeed()  # the track is lost (debounced by the tracker): done
            elif self.unseen_for > self.search_timeout:
                self.fail(FAIL_NOT_SEEN)  # the person was lost for too long
            elif self.elapsed >= self.duration:
                self.succeed()
        co, index = self.co, self.CO
        if self.gaze is None:
            co[index["gaze_mode"]] = 0.0
        else:
            co[index["gaze_x"]], co[index["gaze_y"]], co[index["gaze_z"]] = self.gaze
            co[index["gaze_mode"]] = 1.0
