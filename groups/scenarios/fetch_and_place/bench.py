"""`mcaframe bench mapping`: what the platform's active map costs in the fetch-and-place run.

The scenario runs on the simulated clock twice per round, interleaved over rounds in one
process: with the occupancy grid updated from the lasers (mapping on, as always) and with it
frozen at the prior (the map module's `mapping` parameter off: the lasers still scan, see the
person and guard the drive, the planner still plans on the grid). Reported per variant, medians
over rounds: the thread's CPU µs per whole cycle (mean, p99) and the CPU µs per cycle of the
lasers, the map module and the navigator (the partition's own per-module timing,
`Partition.cycle_timed`, copies into each module included; p99 too for the map and the
navigator); then the on/off ratios.
With `--unmapped-obstacle` the crate is put on the path in both variants (mapping off, the
lasers alone stop the base in front of it, so that run ends without placing).
"""

from __future__ import annotations

import json
import statistics
import time

import numpy as np

PLATFORM_MODULES = ("front_laser", "rear_laser", "map", "task/navigator")
PERIOD = 0.01


def _one_run(mapping: bool, unmapped_obstacle: bool, limit_s: float) -> dict:
    from mcaframe.groups.scenarios.common.run import compile_group
    from mcaframe.groups.scenarios.fetch_and_place import faults, scenario

    root, parts = scenario.build()
    plan = compile_group(root)
    partition = next(iter(plan.partitions.values()))
    partition.time.period = partition.time.dt = PERIOD
    position = {module.path: k for k, module in enumerate(partition.modules)}
    rows = [position[parts["robot"].find(f"platform/{name}").path] for name in PLATFORM_MODULES]
    spent = np.zeros(len(partition.modules), dtype=np.int64)
    plan.start()
    try:
        robot = parts["robot"]
        robot.find("platform/map").set_parameter("mapping", mapping)
        placer = faults.CratePlacer(parts["world"], robot) if unmapped_obstacle else None
        cpu_us = []
        module_us = {name: [] for name in PLATFORM_MODULES}
        runner = parts["runner"]
        cycle = 0
        while cycle * PERIOD < limit_s and not runner.finished:
            t = partition.time
            t.now, t.dt, t.cycle = cycle * PERIOD, PERIOD, partition.cycle_count
            spent[:] = 0
            start = time.thread_time_ns()
            partition.cycle_timed(spent)
            cpu_us.append((time.thread_time_ns() - start) / 1e3)
            for name, row in zip(PLATFORM_MODULES, rows, strict=True):
                module_us[name].append(spent[row] / 1e3)
            cycle += 1
            if placer is not None:
                placer()
        cycles = len(cpu_us)
        return {
            "cycles": cycles,
            "cycle_cpu_mean_us": float(np.mean(cpu_us)),
            "cycle_cpu_p99_us": float(np.percentile(cpu_us, 99)),
            **{f"{name}_us": float(np.mean(module_us[name])) for name in PLATFORM_MODULES},
            **{f"{name}_p99_us": float(np.percentile(module_us[name], 99))
               for name in ("map", "task/navigator")},
        }
    finally:
        plan.stop()


def measure(rounds: int = 3, unmapped_obstacle: bool = False, limit_s: float = 40.0) -> dict:
    samples: dict[str, list[dict]] = {"on": [], "off": []}
    for _ in range(rounds):
        for variant in ("on", "off"):  # interleaved: both see the same machine
            samples[variant].append(_one_run(variant == "on", unmapped_obstacle, limit_s))
    result = {variant: {key: round(statistics.median(s[key] for s in runs), 1)
                        for key in runs[0]} for variant, runs in samples.items()}
    on, off = result["on"], result["off"]
    result["ratio_on_off"] = {
        key: round(on[key] / off[key], 3) for key in ("cycle_cpu_mean_us", "cycle_cpu_p99_us")}
    result["map_share_of_cycle"] = round(on["map_us"] / on["cycle_cpu_mean_us"], 3)
    result["rounds"] = rounds
    return result


def run(args) -> int:
    result = measure(args.rounds, args.unmapped_obstacle)
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"fetch-and-place, simulated clock, {args.rounds} rounds (medians); "
          f"µs per 10 ms cycle")
    print(f"  {'':22} {'mapping on':>11} {'mapping off':>12}")
    for key in ("cycles", "cycle_cpu_mean_us", "cycle_cpu_p99_us",
                *(f"{name}_us" for name in PLATFORM_MODULES), "map_p99_us",
                "task/navigator_p99_us"):
        print(f"  {key:<22} {result['on'][key]:>11.1f} {result['off'][key]:>12.1f}")
    ratio = result["ratio_on_off"]
    print(f"  on / off: cycle CPU mean {ratio['cycle_cpu_mean_us']:.3f}, "
          f"p99 {ratio['cycle_cpu_p99_us']:.3f}; the map module is "
          f"{100 * result['map_share_of_cycle']:.1f} % of the cycle")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "mapping", help="the platform's occupancy grid: fetch-and-place with mapping on vs off")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds per variant")
    parser.add_argument("--unmapped-obstacle", action="store_true",
                        help="put the crate on the path in both variants")
    parser.set_defaults(func=run)
