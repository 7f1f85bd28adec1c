"""`mcaframe bench record`: what recording all port traffic costs a 100-module graph.

The graph runs in simulated time (as fast as possible, t = k * 1 ms) without and with a
Recorder; the difference per cycle is the recording overhead the loop pays (the writer thread's
share included, because it competes for the same interpreter). Bytes per cycle come from the
file size, replay speed from reading every port topic back with `mcaframe.log.open`.
`--compare` measures every granularity and writer arrangement side by side (and the reference
`mcap.Writer.add_message` path), which is how the defaults were chosen.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from typing import TYPE_CHECKING, Protocol

import numpy as np

from mcaframe import Group, Module
from mcaframe.progress import TaskBar

if TYPE_CHECKING:
    from mcaframe.partition import Partition
    from mcaframe.plan import Plan

WIDTHS = (3, 7, 1, 7, 2, 6, 4)  # elements per vector, varied like real modules
DT = 0.001


class BenchModule(Module):
    """Moves its inputs a little towards a moving target: a few numpy calls per pass."""

    def __init__(self, name: str, width: int, phase: float):
        names = [f"e{k}" for k in range(width)]
        super().__init__(name, sensor_inputs=names, sensor_outputs=names,
                         controller_inputs=names, controller_outputs=names)
        self._phase = phase

    def sense(self) -> None:
        np.multiply(self.si, 0.5, out=self.so)
        self.so += np.sin(self.time.now + self._phase)

    def control(self) -> None:
        np.multiply(self.ci, 0.9, out=self.co)
        self.co += self.so


def build_graph(n_modules: int = 100, per_group: int = 10) -> Group:
    """n modules in groups of `per_group`, chained by sensor edges up and control edges down."""
    root = Group("robot")
    count = 0
    g = 0
    while count < n_modules:
        group = root.add(Group(f"sub{g}"))
        previous = None
        for _ in range(min(per_group, n_modules - count)):
            width = WIDTHS[count % len(WIDTHS)]
            module = group.add(BenchModule(f"m{count}", width, phase=0.1 * count))
            if previous is not None:
                common = min(len(previous.SO), len(module.SI))
                group.sensor_edge(previous, module, src_start=0, count=common, dst_start=0)
                group.control_edge(module, previous, src_start=0, count=common, dst_start=0)
            previous = module
            count += 1
        g += 1
    return root


def started_plan(n_modules: int) -> Plan:
    """The benchmark graph of `n_modules` modules, compiled and started (the record and live
    benchmarks measure the same graph)."""
    import logging

    logging.getLogger("mcaframe.plan").setLevel(logging.ERROR)  # unconnected ends are on purpose
    plan = build_graph(n_modules).compile()
    plan.start()
    return plan


class _ClosingObserver(Protocol):
    def on_cycle(self, partition: Partition, t_intended: float) -> None: ...

    def close(self) -> None: ...


class BlockRunner:
    """Runs a plan's single partition block by block in simulated time (t = k * DT)."""

    def __init__(self, plan: Plan, observer: _ClosingObserver | None = None) -> None:
        self.partition = next(iter(plan.partitions.values()))
        self.partition.time.dt = DT
        self.observer = observer
        self.k = 0
        self.wall = 0.0
        self.cpu = 0.0
        self.samples: list[int] = []

    def run(self, cycles: int) -> None:
        partition, clock, observer = self.partition, self.partition.time, self.observer
        ns = time.perf_counter_ns
        wall0, cpu0 = time.perf_counter(), time.thread_time()
        for k in range(self.k, self.k + cycles):
            clock.now = k * DT
            clock.cycle = k
            partition.cycle()
            if observer is not None:
                if k % 7 == 0:
                    t0 = ns()
                    observer.on_cycle(partition, k * DT)
                    self.samples.append(ns() - t0)
                else:
                    observer.on_cycle(partition, k * DT)
        self.k += cycles
        self.wall += time.perf_counter() - wall0
        self.cpu += time.thread_time() - cpu0

    def close(self) -> None:
        if self.observer is not None:
            wall0, cpu0 = time.perf_counter(), time.thread_time()
            self.observer.close()
            self.wall += time.perf_counter() - wall0
            self.cpu += time.thread_time() - cpu0


class _McapWriterObserver:
    """Reference path: one `mcap.Writer.add_message` per topic per cycle (module topics)."""

    def __init__(self, path: str, plan, granularity: str):
        from mcap.writer import Writer

        from mcaframe.log.schema import CDR_HEADER, topic_layouts

        self._stream = open(path, "wb")  # noqa: SIM115 - closed in close()
        self._writer = Writer(self._stream)
        self._writer.start()
        self._buffer = plan.buffer
        self._header = CDR_HEADER
        self._topics = []
        for layout in topic_layouts(plan.structure(), granularity):
            sid = self._writer.register_schema(layout.schema_name, "ros2msg",
                                               layout.schema_text.encode())
            cid = self._writer.register_channel(layout.topic, "cdr", sid)
            idx = layout.indices
            span = (int(idx[0]), int(idx[-1]) + 1) if len(idx) and \
                idx[-1] - idx[0] + 1 == len(idx) else None
            self._topics.append((cid, span, idx))

    def on_cycle(self, partition, t: float) -> None:
        t_ns = int(t * 1e9)
        buffer, header, add = self._buffer, self._header, self._writer.add_message
        for cid, span, idx in self._topics:
            data = buffer[span[0]:span[1]] if span else buffer[idx]
            add(cid, t_ns, header + data.tobytes(), t_ns)

    def close(self) -> None:
        self._writer.finish()
        self._stream.close()


def _replay_speed(path: str, cycles: int) -> float:
    from mcaframe.log import open_log

    start = time.perf_counter()
    rows = 0
    with open_log(path) as log:
        for block in log.iter_blocks():
            rows += sum(len(data) for data in block.values())
    elapsed = time.perf_counter() - start
    return cycles * DT / elapsed if rows else 0.0


def measure(n_modules: int = 100, cycles: int = 10_000, granularity: str = "group",
            writer_thread: bool = True, compression: str = "lz4", reference: bool = False,
            directory: str | None = None) -> dict:
    from mcaframe.log import Recorder

    with tempfile.TemporaryDirectory(dir=directory) as tmp:
        path = os.path.join(tmp, "bench.mcap")
        plain = BlockRunner(started_plan(n_modules))
        plan = started_plan(n_modules)
        if reference:
            observer = _McapWriterObserver(path, plan, granularity)
        else:
            observer = Recorder(path, plan, granularity=granularity,
                                writer_thread=writer_thread, compression=compression)
        recording = BlockRunner(plan, observer)
        plain.run(200)  # warm-up, not counted
        plain.wall = plain.cpu = 0.0
        plain.k = 0
        block = 500  # interleave plain and recording blocks: machine load drifts alike for both
        done = 0
        arrangement = "reference" if reference else "thread" if writer_thread else "in loop"
        with TaskBar(cycles, desc=f"record {granularity} {compression} {arrangement}",
                     unit="cycle") as bar:  # stderr, on a terminal only; outside the timing
            while done < cycles:
                n = min(block, cycles - done)
                plain.run(n)
                recording.run(n)
                done += n
                bar.advance(n)
        recording.close()
        writer_cpu = getattr(observer, "writer_cpu_s", 0.0)
        size = os.path.getsize(path)
        replay = _replay_speed(path, cycles) if not reference else None
        topics = len(observer.layouts) if hasattr(observer, "layouts") else len(
            observer._topics)
        samples = sorted(recording.samples)
        plain_us = plain.wall / cycles * 1e6
        recording_us = recording.wall / cycles * 1e6
        return {
            "modules": n_modules,
            "cycles": cycles,
            "granularity": granularity,
            "arrangement": "mcap.Writer per message" if reference else (
                "writer thread" if writer_thread else "in loop"),
            "compression": "zstd" if reference else compression,
            "topics": topics,
            "plain_us": round(plain_us, 2),
            "recording_us": round(recording_us, 2),
            "overhead_us": round(recording_us - plain_us, 2),
            "overhead_cpu_us": round((recording.cpu + writer_cpu - plain.cpu) / cycles * 1e6, 2),
            "writer_thread_cpu_us": round(writer_cpu / cycles * 1e6, 2),
            "on_cycle_p50_us": round(samples[len(samples) // 2] / 1e3, 2),
            "on_cycle_p99_us": round(samples[int(len(samples) * 0.99)] / 1e3, 2),
            "on_cycle_max_us": round(samples[-1] / 1e3, 2),
            "bytes_per_cycle": round(size / cycles, 1),
            "replay_x_realtime": round(replay, 1) if replay is not None else None,
        }


def paced(n_modules: int, period_s: float, seconds: float, arrangement: str) -> dict:
    """A real-time loop (absolute-time sleeps) with the recorder in-loop, threaded or absent:
    how often the recorder makes a cycle overrun its period, and on_cycle's tail latency."""
    from mcaframe.log import Recorder

    with tempfile.TemporaryDirectory() as tmp:
        plan = started_plan(n_modules)
        partition = next(iter(plan.partitions.values()))
        recorder = None
        if arrangement != "none":
            recorder = Recorder(os.path.join(tmp, "paced.mcap"), plan,
                                writer_thread=arrangement == "writer thread")
        cycles = int(seconds / period_s)
        overruns = 0
        samples = []
        start = time.monotonic() + 0.05
        for k in range(cycles):
            deadline = start + k * period_s
            delay = deadline - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            partition.time.now = k * period_s
            partition.cycle()
            if recorder is not None:
                t0 = time.perf_counter_ns()
                recorder.on_cycle(partition, k * period_s)
                samples.append(time.perf_counter_ns() - t0)
            if time.monotonic() > deadline + period_s:
                overruns += 1
        if recorder is not None:
            recorder.close()
    samples.sort()
    return {"arrangement": arrangement, "modules": n_modules, "period_ms": period_s * 1e3,
            "cycles": cycles, "overruns": overruns,
            "on_cycle_p99_us": round(samples[int(len(samples) * 0.99)] / 1e3, 1)
            if samples else None,
            "on_cycle_max_us": round(samples[-1] / 1e3, 1) if samples else None}


def run(args) -> int:
    if args.paced:
        rows = [paced(args.modules, 0.002, 3.0, arrangement)
                for _ in range(2) for arrangement in ("none", "in loop", "writer thread")]
        if args.json:
            print(json.dumps(rows, indent=2))
        else:
            for row in rows:
                print("  ".join(f"{k}={v}" for k, v in row.items()))
        return 0
    if args.compare:
        rows = []
        for granularity in ("vector", "module", "group", "partition"):
            for compression in ("zstd", "lz4"):
                for thread in (False, True):
                    rows.append(measure(args.modules, args.cycles, granularity, thread,
                                        compression))
            rows.append(measure(args.modules, min(args.cycles, 2000), granularity,
                                reference=True))
        if args.json:
            print(json.dumps(rows, indent=2))
        else:
            keys = ("granularity", "arrangement", "compression", "topics", "plain_us",
                    "recording_us", "overhead_us", "overhead_cpu_us", "on_cycle_p99_us",
                    "on_cycle_max_us", "bytes_per_cycle", "replay_x_realtime")
            print("  ".join(keys))
            for row in rows:
                print("  ".join(str(row[k]) for k in keys))
        return 0
    results = [measure(args.modules, args.cycles, args.granularity, not args.in_loop,
                       args.compression)
               for _ in range(args.repeat)]
    # the median run (by wall-clock overhead): one noisy run neither flatters nor condemns
    best = sorted(results, key=lambda r: r["overhead_us"])[len(results) // 2]
    if args.repeat > 1:
        for key in ("overhead_us", "overhead_cpu_us", "replay_x_realtime"):
            best[f"{key}_all"] = [r[key] for r in results]
    if args.json:
        print(json.dumps(best, indent=2))
    else:
        print(f"recording {best['modules']} modules, {best['cycles']} cycles, "
              f"{best['granularity']} topics ({best['topics']}), {best['arrangement']}")
        print(f"  plain        {best['plain_us']:9.2f} µs/cycle")
        print(f"  recording    {best['recording_us']:9.2f} µs/cycle")
        print(f"  overhead     {best['overhead_us']:9.2f} µs/cycle   (target <= 50)")
        print(f"  overhead CPU {best['overhead_cpu_us']:9.2f} µs/cycle   (loop + writer thread "
              f"CPU time, less sensitive to machine load)")
        print(f"  on_cycle     p50 {best['on_cycle_p50_us']} µs, p99 {best['on_cycle_p99_us']} "
              f"µs, max {best['on_cycle_max_us']} µs (loop thread)")
        print(f"  bytes/cycle  {best['bytes_per_cycle']:9.1f}")
        print(f"  replay read  {best['replay_x_realtime']:9.1f} x real time at 1 kHz "
              "(target >= 20)")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "record", help="cost of recording all port traffic (100 modules, simulated time)")
    parser.add_argument("--json", action="store_true", help="machine-readable result")
    parser.add_argument("--modules", type=int, default=100)
    parser.add_argument("--cycles", type=int, default=10_000)
    parser.add_argument("--granularity", default="group",
                        choices=("vector", "module", "group", "partition"))
    parser.add_argument("--in-loop", action="store_true",
                        help="build chunks in the loop thread instead of the writer thread")
    parser.add_argument("--compression", default="lz4", choices=("zstd", "lz4", "none"))
    parser.add_argument("--repeat", type=int, default=1,
                        help="runs; the median is reported, all values listed")
    parser.add_argument("--paced", action="store_true",
                        help="real-time 500 Hz loop: overruns and on_cycle tail per writer "
                        "arrangement (use --modules 50 on a 2-core machine)")
    parser.add_argument("--compare", action="store_true",
                        help="every granularity x arrangement, plus mcap.Writer per message")
    parser.set_defaults(func=run)
