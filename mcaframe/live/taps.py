"""Per-partition staging rings of the live view: the loop copies, the publisher sends.

One producer (the partition's thread, inside `on_cycle`) and one consumer (the publisher
thread). The producer never waits: when the ring is full the row is dropped and counted. Under
the GIL the two counters are plain ints each side writes alone, so no lock is needed.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import TYPE_CHECKING

import numpy as np

from mcaframe.log.recorder import CLOCK_FIELDS

if TYPE_CHECKING:
    from mcaframe.log.schema import TopicLayout
    from mcaframe.partition import Partition


def _copier(buffer: np.ndarray, index: np.ndarray, row: np.ndarray) -> Callable[[], None]:
    """One call copying buffer[index] into row: a slice copy when index is one run."""
    if len(index) == 0:
        return lambda: None
    start = int(index[0])
    if np.array_equal(index, np.arange(start, start + len(index))):
        src, dst = buffer[start:start + len(index)], row[:len(index)]
        return partial(np.copyto, dst, src)
    dst = row[:len(index)]

    def take() -> None:
        np.take(buffer, index, out=dst)

    return take


class LiveTap:
    """The rows of one partition's port topics and clock, `capacity` cycles deep."""

    def __init__(self, name: str, layouts: list[TopicLayout], buffer: np.ndarray,
                 capacity: int, max_rate_hz: float | None = None):
        self.name = name
        self.layouts = layouts
        self.columns: list[tuple[int, int]] = []
        start = 0
        for layout in layouts:
            self.columns.append((start, start + len(layout.indices)))
            start += len(layout.indices)
        self.width = start
        self.clock_columns = (start, start + len(CLOCK_FIELDS))
        self.capacity = int(capacity)
        self.values = np.zeros((self.capacity, start + len(CLOCK_FIELDS)))
        self.times = [0.0] * self.capacity
        index = (np.concatenate([lay.indices for lay in layouts]) if layouts
                 else np.zeros(0, dtype=np.int64))
        self.copiers = [_copier(buffer, index, row) for row in self.values]
        self.written = 0  # producer only
        self.taken = 0  # consumer only
        self.dropped = 0  # producer only
        self.decimated = 0  # producer only: cycles between two sent ones at max_rate_hz
        self.wanted = False  # some client subscribes to one of this partition's topics
        self.frozen: np.ndarray | None = None  # columns NaN from a module failure on
        self.min_interval_s = 0.0 if max_rate_hz is None else 1.0 / max_rate_hz
        self.next_t = -1.0  # the next cycle at or after this log time is sent (max_rate_hz)

    def push(self, partition: Partition, t_intended: float) -> bool:
        """Copy this cycle (loop thread); a full ring drops it, never waits. True if copied."""
        if t_intended < self.next_t:
            self.decimated += 1  # between two sent cycles at max_rate_hz (counted, not lost)
            return False
        self.next_t = t_intended + self.min_interval_s - 1e-9
        written = self.written
        if written - self.taken >= self.capacity:
            self.dropped += 1
            return False
        slot = written % self.capacity
        self.copiers[slot]()
        row = self.values[slot]
        if self.frozen is not None:
            row[self.frozen] = np.nan
        clock = partition.time
        base = self.width
        row[base] = clock.now
        row[base + 1] = clock.dt
        row[base + 2] = clock.missed
        row[base + 3] = clock.cycle
        self.times[slot] = t_intended
        self.written = written + 1
        return True

    def pending(self) -> tuple[int, int]:
        """[taken, written) as the consumer sees it now."""
        return self.taken, self.written
