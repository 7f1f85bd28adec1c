"""A subsystem's driver fault ends its running subtask as failed (a task interface's watch).

The CAN driver of each subsystem reports ``fault`` (1 while a board is silent or in error);
the interface that sees it while an action runs fails that action with `FAIL_DRIVER_FAULT`,
so the task net takes the subtask's failure path (retry, alternative, replan or abort) at
once, instead of waiting for the action's own timeout on a subsystem that no longer moves.
"""

from __future__ import annotations

from mcaframe.task.interface import TaskInterface

FAIL_DRIVER_FAULT = 9
"""The failure code of an action ended by its subsystem's driver fault (every subsystem)."""
FAULT_INPUT = "fault"


def fail_on_driver_fault(interface: TaskInterface) -> bool:
    """Fail the running action if the driver reports a fault; True if it did."""
    if interface.running and float(interface.si[interface.SI[FAULT_INPUT]]) > 0.5:
        interface.fail(FAIL_DRIVER_FAULT)
        return True
    return False
