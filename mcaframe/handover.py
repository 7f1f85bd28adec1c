"""Hand-over of values between thread containers of different rates."""

from __future__ import annotations

import threading

import numpy as np

from mcaframe.copies import Link


class Handover:
    """Latest complete value from one container to another; never a torn vector.

    The producer copies its outputs into a staging array at the end of its cycle and the
    consumer copies them out at the start of its cycle, both under one lock, so a consumer
    sees either the whole previous publication or the whole new one.
    """

    def __init__(self, buffer: np.ndarray, src_part: str, dst_part: str, links: list[Link]):
        self.src_part = src_part
        self.dst_part = dst_part
        self._buffer = buffer
        self._src = np.array([lk.src for lk in links], dtype=np.intp)
        self._dst = np.array([lk.dst for lk in links], dtype=np.intp)
        self._staging = np.zeros(len(links))
        self._lock = threading.Lock()
        self.publications = 0

    def clear(self) -> None:
        """Forget what was published (a reset plan starts from zeros, as a fresh one)."""
        with self._lock:
            self._staging[:] = 0.0
            self.publications = 0

    def publish(self) -> None:
        with self._lock:
            self._staging[:] = self._buffer[self._src]
            self.publications += 1

    def fetch(self) -> None:
        with self._lock:
            self._buffer[self._dst] = self._staging
