"""TimingMonitor: the executor's statistics of a container as an ordinary sensor output vector.

MCA2 made everything a port so that every tool (recorder, GUI, replay) sees it without special
cases. Add a TimingMonitor to a group and the container it runs in publishes its timing
statistics through it: the recorder logs them with the other ports, and a supervisor module
can read them with a plain sensor edge (e.g. degrade when `overruns` grows).
"""

from __future__ import annotations

import numpy as np

from mcaframe.executor.stats import VECTOR_FIELDS
from mcaframe.module import Module


class TimingMonitor(Module):
    """Sensor outputs = the statistics vector (`VECTOR_FIELDS`) of the container it runs in.

    The values are those at the start of this cycle: its wake-up latency, cycle count and
    intended time; execution time, overruns and missed slots up to the previous cycle. Outside
    an executor (plain plan.cycle()) the outputs stay zero.
    """

    sensor_outputs = VECTOR_FIELDS

    def __init__(self, name: str = "timing"):
        super().__init__(name)
        self._source: np.ndarray | None = None

    def bind(self, vector: np.ndarray) -> None:
        """Called by the Executor with its container's live statistics vector."""
        self._source = vector

    def sense(self) -> None:
        if self._source is not None:
            np.copyto(self.so, self._source)
