"""Crash safety: a killed recorder leaves its partial file readable up to its last flushed chunk
(and the target untouched); SIGINT finishes the file; a file cut at any byte reads its complete
chunks with a warning."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from test_log_graphs import build, run

import mcaframe.log as mlog
from mcaframe.log.errors import TruncatedLogWarning
from mcaframe.log.schema import topic_layouts

TESTS = Path(__file__).resolve().parent
FLUSH_S = 0.1
RECORDER_SCRIPT = """
import sys, time
import test_log_graphs as graphs
from mcaframe.log import Recorder

plan = graphs.build().compile()
partition = plan.partitions["main"]
plan.start()
with Recorder(sys.argv[1], plan, flush_period_s={flush}) as recorder:
    k = 0
    while True:
        partition.time.dt = 0.001
        partition.time.now = k * 0.001
        partition.time.cycle = k
        partition.cycle()
        recorder.on_cycle(partition, k * 0.001)
        print(k, time.monotonic(), flush=True)
        k += 1
        time.sleep(0.001)
"""


def _start(tmp_path, path):
    script = tmp_path / "record_forever.py"
    script.write_text(RECORDER_SCRIPT.format(flush=FLUSH_S))
    env = dict(os.environ, PYTHONPATH=str(TESTS) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    process = subprocess.Popen([sys.executable, str(script), str(path)], stdout=subprocess.PIPE,
                               stderr=subprocess.DEVNULL, text=True, env=env)
    progress: dict[int, float] = {}

    def reader():
        for line in process.stdout:
            k, stamp = line.split()
            progress[int(k)] = float(stamp)

    thread = threading.Thread(target=reader, daemon=True)
    thread.start()
    return process, progress, thread


def _wait_for(progress, cycles, process, limit_s=60.0):
    deadline = time.monotonic() + limit_s
    while len(progress) < cycles:
        assert process.poll() is None, "recording subprocess died"
        assert time.monotonic() < deadline, "recording subprocess too slow"
        time.sleep(0.02)


def _expected(cycles):
    plan = build().compile()
    return plan, np.array(run(plan, None, cycles))


def test_sigkill_loses_at_most_the_flush_window(tmp_path):
    path = tmp_path / "killed.mcap"
    process, progress, thread = _start(tmp_path, path)
    _wait_for(progress, 600, process)
    process.send_signal(signal.SIGKILL)
    killed_at = time.monotonic()
    process.wait()
    thread.join(5)
    assert not path.exists()  # only a complete log is ever renamed into place
    partial = path.with_name(path.name + ".partial")
    with pytest.warns(TruncatedLogWarning, match="truncated"):
        log = mlog.open(str(partial))
    with log:
        assert log.truncated
        data = log.read("/robot/arm")
        recorded = len(data)
        assert data.sequences.tolist() == list(range(recorded))  # a prefix, no holes
        plan, snapshots = _expected(recorded)
        layout = next(lay for lay in topic_layouts(plan.structure(), "group")
                      if lay.topic == "/robot/arm")
        assert data.values.tobytes() == snapshots[:, layout.indices].tobytes()
    done = max(progress)
    assert recorded <= done + 1
    # the first cycle that was lost ran this long before the kill: bounded by the flush window
    # plus the time a starved writer thread needs for one chunk; the margin is generous so a
    # loaded CI machine cannot fail it, while a recorder that never flushed still would
    first_lost = progress.get(recorded, killed_at)
    assert killed_at - first_lost <= FLUSH_S + 0.5, (recorded, done)
    assert recorded > 0


def test_sigint_finishes_the_file(tmp_path):
    path = tmp_path / "interrupted.mcap"
    process, progress, thread = _start(tmp_path, path)
    _wait_for(progress, 200, process)
    process.send_signal(signal.SIGINT)
    assert process.wait(30) != 0  # KeyboardInterrupt ends the script
    thread.join(5)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        log = mlog.open(str(path))
    assert not path.with_name(path.name + ".partial").exists()
    with log:
        assert not log.truncated and log.statistics is not None
        data = log.read("/robot/arm")
        assert len(data) >= max(progress) and data.sequences.tolist() == list(range(len(data)))


def test_any_cut_reads_a_prefix_of_complete_chunks(tmp_path):
    path = tmp_path / "full.mcap"
    plan = build().compile()
    with mlog.Recorder(str(path), plan, flush_period_s=60, writer_thread=False) as recorder:
        snapshots = []
        plan.start()
        partition = plan.partitions["main"]
        for k in range(400):
            partition.time.now = k * 0.001
            partition.time.dt = 0.001
            partition.cycle()
            recorder.on_cycle(partition, k * 0.001)
            snapshots.append(plan.buffer.copy())
            if k % 50 == 49:
                recorder.flush()  # several chunks, independent of machine speed
    snapshots = np.array(snapshots)
    layout = next(lay for lay in recorder.layouts if lay.topic == "/robot/arm")
    whole = path.read_bytes()
    with mlog.open(str(path)) as log:
        chunk_ends = sorted(ref.index_end for ref in log.chunks)
        assert len(chunk_ends) == 8  # only the explicit flushes made chunks
        record_ends = [ref.offset + ref.length for ref in log.chunks]
        first_chunk = min(ref.offset for ref in log.chunks)
    cuts = sorted({len(whole) - 1, len(whole) - 40, *chunk_ends, *(e - 7 for e in chunk_ends),
                   *(e + 5 for e in chunk_ends), first_chunk + 30})
    for cut in cuts:
        piece = tmp_path / f"cut_{cut}.mcap"
        piece.write_bytes(whole[:cut])
        with pytest.warns(TruncatedLogWarning) as caught:
            log = mlog.open(str(piece))
        message = str(caught[0].message)
        assert "truncated" in message and "readable data ends" in message
        with log:
            data = log.read("/robot/arm")
            assert data.values.tobytes() == snapshots[:len(data), layout.indices].tobytes()
            # a chunk whose record is whole is read even if its message index was cut off
            complete = sum(1 for e in record_ends if e <= cut)
            assert len(data) == 50 * complete
