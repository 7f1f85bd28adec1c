"""What the CAN driver reports when something goes wrong, and why it is shaped like this.

A coordination net reads the driver's `fault` element as an event; people and logs need more:
which joint, which board, what happened, when. A `FaultEvent` carries that. Warnings (one lost
or corrupt reply) are expected on a real bus and only counted and logged; errors put the driver
in its latched error state.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

from mcaframe.errors import MCAFrameError


class CanDriverError(MCAFrameError):
    """The driver cannot be configured or opened as asked (bad joint layout, no such bus)."""


class FaultKind(IntEnum):
    """Values of the driver's `fault_code` element (0: no fault)."""

    NONE = 0
    STALE = 1  # replies missing or late for `stale_limit` cycles
    POSITION_LIMIT = 2  # the board braked the joint at a position limit
    OVERCURRENT = 3  # the board braked the joint: current above its continuous limit too long
    HEARTBEAT_LOST = 4  # the board braked its joints: it missed the PC heartbeat
    BOARD_RESET = 5  # the board rebooted (boot message, or an armed joint came back disabled)
    CORRUPT_FRAME = 6  # replies with a wrong length or implausible values
    BUS_ERROR = 7  # send/receive failures or CAN error frames
    ENABLE_TIMEOUT = 8  # the joint did not report enabled within `stale_limit` cycles
    BAD_SETPOINT = 9  # a non-finite setpoint arrived (the joint holds its measured position)


@dataclass(frozen=True)
class FaultEvent:
    """One detected problem; `joint_index` -1 and `board` -1 when it is not about one joint."""

    cycle: int
    time: float
    kind: FaultKind
    severity: str  # "warning" (counted, no state change), "error" (error state), "info"
    joint: str | None
    joint_index: int
    board: int
    detail: str

    def __str__(self) -> str:
        where = f"joint '{self.joint}' (#{self.joint_index}) on board {self.board}" \
            if self.joint is not None else (f"board {self.board}" if self.board >= 0 else "bus")
        return (f"cycle {self.cycle} t={self.time:.4f}s {self.severity} {self.kind.name}: "
                f"{where}: {self.detail}")
