"""`mcaframe bench scene`: what the 3D-viewer topics cost a recorded fetch-and-place run.

The scenario runs on the simulated clock, to its end, three times per round, interleaved over
rounds in one process: unrecorded, recorded without the viewer topics (ports, CAN frames), and
recorded with them (robot description and transforms, world entities, laser scans, occupancy
grid, the task runner's structure images with its nets and firings: the modules
`scene_producers()` lists). Reported per
variant, medians over rounds: the loop thread's CPU µs per 10 ms cycle (the cycle plus the
recorder's on_cycle; mean, p50, p99), of that the recorder's on_cycle alone (the row copy and
the side recordings, where the viewer topics are encoded; mean, p99), the writer thread's CPU
per cycle, the log's size; then recorded-with / recorded-without ratios. The structure images'
`dot` runs in a child process of a worker thread and is reported as images, not CPU.
"""

from __future__ import annotations

import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

PERIOD = 0.01
VARIANTS = ("unrecorded", "recorded", "scene")


def scene_producers() -> tuple[type, ...]:
    from mcaframe.modules.kinematics.robot_state import RobotStatePublisher
    from mcaframe.modules.platform.laser_sensor import LaserSensor
    from mcaframe.modules.platform.occupancy_mapper import OccupancyMapper
    from mcaframe.modules.world import MovingShapes, Person, Table, TwoHandsBottle
    from mcaframe.task.runner import TaskRunner

    return (RobotStatePublisher, TwoHandsBottle, Table, Person, MovingShapes, LaserSensor,
            OccupancyMapper, TaskRunner)


def _one_run(variant: str, folder: Path, limit_s: float) -> dict:
    from mcaframe.groups.scenarios.common.run import compile_group
    from mcaframe.groups.scenarios.fetch_and_place import scenario
    from mcaframe.log import Recorder

    root, parts = scenario.build()
    plan = compile_group(root)
    partition = next(iter(plan.partitions.values()))
    partition.time.period = partition.time.dt = PERIOD
    producers = scene_producers()
    recorder = None
    path = folder / f"{variant}.mcap"
    if variant != "unrecorded":
        keep = None if variant == "scene" else (lambda m: not isinstance(m, producers))
        recorder = Recorder(str(path), plan, side_topics=keep, overwrite=True)
    plan.start()
    cpu_us, record_us = [], []
    try:
        runner = parts["runner"]
        cycle = 0
        while cycle * PERIOD < limit_s and not runner.finished:
            t = partition.time
            t.now, t.dt, t.cycle = cycle * PERIOD, PERIOD, partition.cycle_count
            start = time.thread_time_ns()
            partition.cycle()
            between = time.thread_time_ns()
            if recorder is not None:
                recorder.on_cycle(partition, t.now)
            end = time.thread_time_ns()
            cpu_us.append((end - start) / 1e3)
            record_us.append((end - between) / 1e3)
            cycle += 1
    finally:
        plan.stop()
        if recorder is not None:
            recorder.close()
    writer_us = recorder.writer_cpu_s * 1e6 / len(cpu_us) if recorder is not None else 0.0
    return {
        "cycles": len(cpu_us),
        "cycle_cpu_mean_us": float(np.mean(cpu_us)),
        "cycle_cpu_p50_us": float(np.percentile(cpu_us, 50)),
        "cycle_cpu_p99_us": float(np.percentile(cpu_us, 99)),
        "record_cpu_mean_us": float(np.mean(record_us)),
        "record_cpu_p99_us": float(np.percentile(record_us, 99)),
        "writer_cpu_per_cycle_us": float(writer_us),
        "log_mb": path.stat().st_size / 1e6 if recorder is not None else 0.0,
    }


def measure(rounds: int = 3, limit_s: float = 40.0) -> dict:
    samples: dict[str, list[dict]] = {v: [] for v in VARIANTS}
    with tempfile.TemporaryDirectory(prefix="mcaframe-scene-bench-") as folder:
        for _ in range(rounds):
            for variant in VARIANTS:  # interleaved: every variant sees the same machine
                samples[variant].append(_one_run(variant, Path(folder), limit_s))
    result: dict = {v: {key: round(statistics.median(s[key] for s in runs), 2)
                        for key in runs[0]} for v, runs in samples.items()}
    scene, recorded = result["scene"], result["recorded"]
    result["ratio_scene_recorded"] = {
        key: round(scene[key] / recorded[key], 3)
        for key in ("cycle_cpu_mean_us", "cycle_cpu_p50_us", "cycle_cpu_p99_us",
                    "record_cpu_mean_us", "record_cpu_p99_us", "writer_cpu_per_cycle_us",
                    "log_mb")}
    result["rounds"] = rounds
    return result


def run(args) -> int:
    result = measure(args.rounds)
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"fetch-and-place, simulated clock, {args.rounds} rounds (medians); "
          "loop-thread CPU µs per 10 ms cycle")
    print(f"  {'':26} {'unrecorded':>11} {'recorded':>10} {'+ scene':>10} {'ratio':>7}")
    ratio = result["ratio_scene_recorded"]
    for key in ("cycles", "cycle_cpu_mean_us", "cycle_cpu_p50_us", "cycle_cpu_p99_us",
                "record_cpu_mean_us", "record_cpu_p99_us", "writer_cpu_per_cycle_us", "log_mb"):
        r = f"{ratio[key]:>7.3f}" if key in ratio else ""
        print(f"  {key:<26} {result['unrecorded'][key]:>11.1f} {result['recorded'][key]:>10.1f}"
              f" {result['scene'][key]:>10.1f} {r}")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "scene", help="the 3D-viewer topics: a recorded fetch-and-place with and without them")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds per variant")
    parser.set_defaults(func=run)
