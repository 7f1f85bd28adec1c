"""Closing a recorder while its writer thread is logging the executor's statistics finishes
the log: the thread ends before the recorder counts as closed, so its last statistics are
written instead of failing the recording as "written after close"."""

from __future__ import annotations

import threading
import time

from test_log_graphs import build

from mcaframe.log import Recorder
from mcaframe.log import open as open_log


class SlowStatsExecutor:
    """Stands in for the executor: `stats()` from the writer thread is still running when the
    main thread starts closing the recorder."""

    def __init__(self) -> None:
        self.closing = threading.Event()
        self.in_writer = threading.Event()

    def stats(self) -> dict:
        if threading.current_thread().name == "mcaframe-recorder" and self.closing.is_set():
            self.in_writer.set()
            time.sleep(0.2)  # the main thread is inside close() meanwhile
        return {"containers": {}, "modules": {}}


def test_close_waits_for_statistics_being_logged_by_the_writer(tmp_path):
    plan = build().compile()
    path = tmp_path / "run.mcap"
    recorder = Recorder(str(path), plan, stats_period_s=0.01, flush_period_s=0.02)
    executor = SlowStatsExecutor()
    recorder.on_start(executor)
    partition = plan.partitions["main"]
    for k in range(20):
        partition.time.now = k * 0.01
        plan.cycle()
        recorder.on_cycle(partition, k * 0.01)
    executor.closing.set()
    assert executor.in_writer.wait(5.0)  # the writer is inside stats() now
    recorder.close()  # must not raise "recorder ... is closed"
    assert recorder.failure is None and path.exists()
    with open_log(str(path)) as log:
        assert len(log.read_json("/mcaframe/stats")) >= 2
