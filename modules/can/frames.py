"""CAN frame objects that are cheap to make and to copy, and listeners that record them.

python-can's virtual bus deep-copies every frame once per receiver; `Message.__deepcopy__` runs
the full constructor and costs ~13 us, `Frame.__deepcopy__` ~3 us. A Frame is a `can.Message`,
so every interface (socketcan included) and every python-can listener (BLFWriter, Printer, ...)
takes it unchanged.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import can

from mcaframe.modules.can.faults import CanDriverError


class Frame(can.Message):
    """An 11-bit data frame (classic or FD) with a fast copy."""

    __slots__ = ()

    def __deepcopy__(self, memo) -> Frame:
        copy = object.__new__(Frame)
        copy.timestamp = self.timestamp
        copy.arbitration_id = self.arbitration_id
        copy.is_extended_id = self.is_extended_id
        copy.is_remote_frame = self.is_remote_frame
        copy.is_error_frame = self.is_error_frame
        copy.channel = self.channel
        copy.dlc = self.dlc
        copy.data = bytearray(self.data)
        copy.is_fd = self.is_fd
        copy.is_rx = self.is_rx
        copy.bitrate_switch = self.bitrate_switch
        copy.error_state_indicator = self.error_state_indicator
        return copy


def new_frame(arbitration_id: int, data: bytes, timestamp: float = 0.0, fd: bool = False) -> Frame:
    """A transmit frame without Message.__init__'s generic argument handling; `fd` marks a
    CAN FD frame (sent with bit-rate switch, as FD boards expect)."""
    frame = object.__new__(Frame)
    frame.timestamp = timestamp
    frame.arbitration_id = arbitration_id
    frame.is_extended_id = False
    frame.is_remote_frame = False
    frame.is_error_frame = False
    frame.channel = None
    frame.dlc = len(data)
    frame.data = bytearray(data)
    frame.is_fd = fd
    frame.is_rx = False
    frame.bitrate_switch = fd
    frame.error_state_indicator = False
    return frame


FrameCallback = Callable[[can.Message], None]


def as_callback(listener: can.Listener | FrameCallback) -> FrameCallback:
    """Accept a python-can Listener (BLFWriter, Printer, ...) or a plain callable."""
    if isinstance(listener, can.Listener):
        return listener.on_message_received
    if callable(listener):
        return listener
    raise CanDriverError(f"frame listener {listener!r} is neither a can.Listener nor callable")


@dataclass(frozen=True)
class CapturedFrame:
    """One frame as seen by the driver: `rx` False for frames it sent."""

    timestamp: float
    arbitration_id: int
    data: bytes
    rx: bool


class FrameCapture:
    """Keeps the last `maxlen` frames in memory: for tests, inspection and a recorder topic."""

    def __init__(self, maxlen: int | None = 100_000):
        self.frames: deque[CapturedFrame] = deque(maxlen=maxlen)

    def __call__(self, message: can.Message) -> None:
        self.frames.append(
            CapturedFrame(
                message.timestamp, message.arbitration_id, bytes(message.data), message.is_rx
            )
        )

    def __len__(self) -> int:
        return len(self.frames)


class RecorderFrames:
    """Driver frame listener that writes the bus into a run's MCAP, one message per cycle.

    Each batch of frames goes to `recorder.log_frames(t, frames, bus)` (the Recorder's
    raw-frames topic `/can/<bus>`). Pass it to the Executor as an observer too, listed before
    the Recorder: it then flushes after every cycle and once more at the end of the run, after
    the stop hooks (which brake the boards) and before the Recorder closes its file. Without
    the executor a new frame timestamp (the cycle time) starts a new batch; call `flush()`.
    """

    def __init__(self, recorder, bus: str):
        self.recorder = recorder
        self.bus = bus
        self._time: float | None = None
        self._batch: list[tuple[int, bytes, bool]] = []

    def __call__(self, message: can.Message) -> None:
        if message.timestamp != self._time:
            self.flush()
            self._time = message.timestamp
        self._batch.append((message.arbitration_id, bytes(message.data), message.is_rx))

    def flush(self) -> None:
        if self._batch:
            self.recorder.log_frames(self._time, self._batch, self.bus)
            self._batch = []

    def on_cycle(self, partition, t_intended: float) -> None:
        self.flush()

    def close(self) -> None:
        self.flush()
