"""The per-frame path of python-can's VirtualBus, without its generic overhead.

Why: on these machines `VirtualBus.send` + `BusABC.recv` cost ~10 us per frame (copy.deepcopy
with its memo and keep-alive list, `Queue.put`/`get` with their conditions) and a poll of an
empty queue ~3.5 us (`Queue.get(timeout=0)` raises and catches `queue.Empty`): about a fifth
of a simulated robot cycle. For a plain VirtualBus (the class itself, no filters, unbounded
receive queue) `sender`/`poller` do what those calls do, cheaper: one fresh frame per other
receiver on the channel with the send time as timestamp (or the frame's own with
`preserve_timestamps`), the channel id and `is_rx`; a receiver blocked in `recv(timeout)` is
woken as before; a closed bus raises CanOperationError as before. Any other bus (socketcan, a
FaultyBus wrapper, a subclass, filters set) goes through its own `send`/`recv`.
"""

from __future__ import annotations

import queue
import time
from collections.abc import Callable

import can
from can.interfaces.virtual import VirtualBus

from .frames import Frame, new_frame

_CLOSED = "Cannot operate on a closed bus"
_BusABC_recv = can.BusABC.recv
_clock = time.time

# send(arbitration_id, data, timestamp, fd) -> the frame it built, or None when it built only
# the receivers' copies (then nothing but the receivers holds a frame)
Send = Callable[[int, bytes, float, bool], "Frame | None"]
Poll = Callable[[], "can.Message | None"]


def is_plain_virtual(bus: can.BusABC) -> bool:
    """A VirtualBus whose send/recv are python-can's own (no subclass, nothing patched in)."""
    if type(bus) is not VirtualBus:
        return False
    own = vars(bus)
    if "send" in own or "recv" in own or "_recv_internal" in own:
        return False
    rx = getattr(bus, "queue", None)
    return (type(rx) is queue.Queue and rx.maxsize <= 0
            and hasattr(rx.not_empty, "_waiters")
            and isinstance(getattr(bus, "channel", None), list))


def sender(bus: can.BusABC) -> Send:
    if not is_plain_virtual(bus):
        def send(arbitration_id: int, data: bytes, timestamp: float, fd: bool) -> Frame:
            frame = new_frame(arbitration_id, data, timestamp, fd)
            bus.send(frame)
            return frame
        return send

    receivers: list[queue.Queue] = bus.channel  # the channel's live list: joins and leaves count
    own = bus.queue
    new = object.__new__

    def send_virtual(arbitration_id: int, data: bytes, timestamp: float, fd: bool) -> None:
        if not bus._open:
            raise can.CanOperationError(_CLOSED)
        stamp = timestamp if bus.preserve_timestamps else _clock()
        channel_id = bus.channel_id
        echo = bus.receive_own_messages
        dlc = len(data)
        for rx in receivers:
            if rx is own and not echo:
                continue
            frame = new(Frame)  # what Frame.__deepcopy__ of new_frame(...) would give
            frame.timestamp = stamp
            frame.arbitration_id = arbitration_id
            frame.is_extended_id = False
            frame.is_remote_frame = False
            frame.is_error_frame = False
            frame.channel = channel_id
            frame.dlc = dlc
            frame.data = bytearray(data)
            frame.is_fd = fd
            frame.is_rx = rx is not own
            frame.bitrate_switch = fd
            frame.error_state_indicator = False
            # Queue.put(frame) for an unbounded queue, waking a receiver only when one waits
            # (a waiter registers under the mutex, so checking under it misses none)
            mutex = rx.mutex
            mutex.acquire()  # cheaper than `with` here
            try:
                rx.queue.append(frame)
                rx.unfinished_tasks += 1
                if rx.not_empty._waiters:
                    rx.not_empty.notify()
            finally:
                mutex.release()
        return None

    return send_virtual


def poller(bus: can.BusABC) -> Poll:
    """poll() = bus.recv(0.0): the next pending message or None, never waiting."""
    if not is_plain_virtual(bus):
        def poll() -> can.Message | None:
            return bus.recv(0.0)
        return poll

    pending = bus.queue.queue  # the Queue's deque; this bus's owner is its only consumer
    popleft = pending.popleft

    def poll_virtual() -> can.Message | None:
        if not bus._open:
            raise can.CanOperationError(_CLOSED)
        if bus._filters is not None:
            return _BusABC_recv(bus, 0.0)
        if pending:
            try:
                return popleft()
            except IndexError:  # taken by another reader between the test and the pop
                return None
        return None

    return poll_virtual
