"""The safe state of an aborted task: the subsystems it used are braked.

The task net's abort gates every subsystem back to ready (its ``task.aborted`` end state), so
no task group moves any more; `AbortBrakes` also raises each used subsystem's ``disable``
input once the runner's ``state`` reads aborted, so the drivers brake their joints, as the
hand-written nets' safe state did. A 1 -> 0 edge of ``disable`` acknowledges a driver fault,
so the brakes stay on for as long as the task stays aborted.
"""

from __future__ import annotations

from collections.abc import Iterable

from mcaframe import Module
from mcaframe.task.runner import ABORTED_STATE


class AbortBrakes(Module):
    """``<subsystem>_disable`` = 1 while the runner's ``state`` is aborted (-1), else 0."""

    def __init__(self, name: str, subsystems: Iterable[str], **parameters):
        self.subsystems = tuple(subsystems)
        super().__init__(name, controller_inputs=("state",),
                         controller_outputs=tuple(f"{s}_disable" for s in self.subsystems),
                         **parameters)

    def control(self) -> None:
        self.co[:] = 1.0 if float(self.ci[0]) == ABORTED_STATE else 0.0
