"""A python-can bus wrapper that breaks things on purpose, reproducibly (seeded).

Put it between the driver and its bus (`JointDriver(..., bus=FaultyBus(can.Bus(...)))`) to test
that the driver notices and survives: random frame loss in both directions, a board that stops
answering, a board that reboots, corrupted payloads (wrong length, values out of range) and bus
errors (send failures, receive failures, error frames). Faults act at the bus, so they exercise
exactly the code paths real faults on socketcan would.
"""

from __future__ import annotations

import random
from collections.abc import Sequence

import can

from mcaframe.modules.can.faults import CanDriverError

from . import protocol as p
from .frames import new_frame
from .spec import JointSpec


class FaultyBus(can.BusABC):
    """Wraps `bus`; `joints` maps boards to their joints for the board-level faults."""

    def __init__(
        self,
        bus: can.BusABC,
        joints: Sequence[JointSpec] = (),
        *,
        loss: float = 0.0,
        seed: int = 0,
    ):
        self.inner = bus
        self.loss = loss
        self._random = random.Random(seed)
        self._slots_of = {node: sum(1 for j in joints if j.board == node)
                          for node in {j.board for j in joints}}
        self._silent_boards: set[int] = set()
        self._blocked_ids: set[int] = set()
        self._corrupt: list[list] = []  # [kind, board or None, slot, count]
        self._failing_sends = 0
        self._failing_receives = 0
        self._error_frames = 0
        self.dropped = 0
        self.corrupted = 0
        self.injected_errors = 0
        super().__init__(channel=getattr(bus, "channel_info", "faulty"))
        self.channel_info = f"faulty({getattr(bus, 'channel_info', bus)})"

    # ---- fault controls ----
    def silence_board(self, node: int, silent: bool = True) -> None:
        """Drop every frame the board sends (as if it hung), until called with silent=False."""
        (self._silent_boards.add if silent else self._silent_boards.discard)(node)

    def block_ids(self, ids: set[int] | frozenset[int], blocked: bool = True) -> None:
        """Drop every frame with these identifiers in both directions (e.g. HEARTBEAT_ID)."""
        (self._blocked_ids.update if blocked else self._blocked_ids.difference_update)(ids)

    def reset_board(self, node: int) -> None:
        """Reboot a board through the bus (COMMAND RESET), as a watchdog or brown-out would."""
        self.inner.send(new_frame(p.COMMAND_ID, p.encode_command(p.Command.RESET, node)))

    def corrupt(self, kind: str, count: int = 1, board: int | None = None, slot: int = 0) -> None:
        """Corrupt the next `count` received STATE frames (of `board`, or of any board).

        kind "length": the frame arrives with a wrong number of bytes; kind "range": in `slot`
        the position, velocity or status becomes a value no healthy board sends (full-scale
        position or velocity, an unknown status code).
        """
        if kind not in ("length", "range"):
            raise CanDriverError(f"corruption kind must be 'length' or 'range', got {kind!r}")
        self._corrupt.append([kind, board, slot, count])

    def fail_sends(self, count: int) -> None:
        """The next `count` send() calls raise can.CanOperationError (bus-off, full TX queue)."""
        self._failing_sends += count

    def fail_receives(self, count: int) -> None:
        """The next `count` recv() calls raise can.CanOperationError."""
        self._failing_receives += count

    def inject_error_frames(self, count: int) -> None:
        """Deliver `count` CAN error frames before the next received frames."""
        self._error_frames += count

    # ---- BusABC ----
    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if self._failing_sends > 0:
            self._failing_sends -= 1
            self.injected_errors += 1
            raise can.CanOperationError("injected send failure (FaultyBus)")
        if msg.arbitration_id in self._blocked_ids or (
                self.loss and self._random.random() < self.loss):
            self.dropped += 1
            return
        self.inner.send(msg, timeout)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        if self._failing_receives > 0:
            self._failing_receives -= 1
            self.injected_errors += 1
            raise can.CanOperationError("injected receive failure (FaultyBus)")
        if self._error_frames > 0:
            self._error_frames -= 1
            self.injected_errors += 1
            return can.Message(is_error_frame=True, arbitration_id=0, is_extended_id=False), True
        while True:
            message = self.inner.recv(timeout)
            if message is None:
                return None, False
            if self._dropped(message):
                self.dropped += 1
                timeout = 0.0  # keep draining what is already there, never wait twice
                continue
            self._maybe_corrupt(message)
            return message, False

    def _dropped(self, message: can.Message) -> bool:
        arbitration_id = message.arbitration_id
        if arbitration_id in self._blocked_ids:
            return True
        if self._silent_boards:
            if p.STATE_BASE < arbitration_id <= p.STATE_BASE + p.MAX_NODE:
                if arbitration_id - p.STATE_BASE in self._silent_boards:
                    return True
            elif p.BOARD_STATUS_BASE < arbitration_id <= p.BOARD_STATUS_BASE + p.MAX_NODE:
                if arbitration_id - p.BOARD_STATUS_BASE in self._silent_boards:
                    return True
        return bool(self.loss) and self._random.random() < self.loss

    def _maybe_corrupt(self, message: can.Message) -> None:
        if not self._corrupt:
            return
        node = message.arbitration_id - p.STATE_BASE
        if not 1 <= node <= p.MAX_NODE:
            return
        for index, entry in enumerate(self._corrupt):
            kind, wanted, slot, count = entry
            if wanted is not None and wanted != node:
                continue
            data = message.data
            if kind == "length":
                wrong = [n for n in range(1, 65) if n != len(data)]
                length = self._random.choice(wrong)
                message.data = (data + bytes(64))[:length]
                message.dlc = length
            else:
                at = 8 * slot
                field = self._random.choice(("position", "velocity", "status"))
                if field == "position":
                    data[at:at + 3] = b"\xff\xff\x7f"  # +8.388607 rad, full scale
                elif field == "velocity":
                    data[at + 3:at + 5] = b"\xff\x7f"  # +32.767 rad/s, full scale
                else:
                    data[at + 7] = (data[at + 7] & 0xF0) | 0x0F  # status 15: no such code
            self.corrupted += 1
            if count <= 1:
                del self._corrupt[index]
            else:
                entry[3] = count - 1
            return

    def shutdown(self) -> None:
        super().shutdown()
        self.inner.shutdown()
