"""What the executor calls on the objects in `Executor(observers=...)` (a Recorder is one).

`on_cycle` is the one required method. `on_start(executor)`, before the first cycle,
`on_ready(executor)`, on the real clock once every container thread has finished its set-up
(scheduling, memory locking) and just before the run's t0 is chosen (a start barrier: the
parts of a deployment begin their first cycles together),
`on_report(level, source, message, t)`, for a warning or error the executor reports while
running (an overrun, an escalation; `t` the run time of the cycle it concerns), and `close()`,
after the stop hooks, are called when an observer has them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from mcaframe.partition import Partition


class CycleObserver(Protocol):
    """Called after every cycle of every container, from that container's thread (or the
    simulated loop); `t_intended` is the cycle's grid time in s since the run's t0."""

    def on_cycle(self, partition: Partition, t_intended: float) -> None: ...
