"""`mcaframe bench tracking`: what hearing and fusion cost in each person-tracking cycle.

The whole scenario (robot, world, perception, net) is stepped in simulated time, 10 ms per
cycle, as fast as the machine allows, timing every module in every cycle. Reported: the
cycle's p50/p99, and for each module of the acoustic chain and the fusion — the simulated
microphones (the world's side), the GCC-PHAT localiser, the front/back resolver, the bearing
filter — its p50/p99 per cycle and its share of the whole cycle's time, side by side from one
run. The machines are shared: a preempted module's time includes the wait, which the p50s
mostly escape and the shares (sums over the run) spread evenly, so those are the robust
figures; the µs are also given scaled to the quiet machine's speed of the design notes
(np.copyto of 7 floats = 200 ns).
"""

from __future__ import annotations

import json
import logging
import time

import numpy as np

PERIOD = 0.01
CHAIN = ("microphones", "localiser", "front_back", "bearing")


def measure(seconds: float = 30.0) -> dict:
    from mcaframe.groups.armar.bench import REFERENCE_COPYTO_NS, reference_ns
    from mcaframe.groups.armar.sim import SimulatedRun
    from mcaframe.groups.scenarios.person_tracking import scenario as tracking

    before = reference_ns()
    root, parts = tracking.build(1)
    plan_log = logging.getLogger("mcaframe.plan")
    level = plan_log.level
    plan_log.setLevel(logging.ERROR)  # the scenario leaves some robot inputs unwritten
    try:
        run = SimulatedRun(root, PERIOD)
    finally:
        plan_log.setLevel(level)
    cycles = int(round(seconds / PERIOD))
    try:
        partition = next(iter(run.plan.partitions.values()))
        index = {m.path: k for k, m in enumerate(partition.modules)}
        rows = [index[parts[name].path] for name in CHAIN]
        scratch = np.zeros(len(partition.modules), dtype=np.int64)
        per_module = np.zeros((cycles, len(CHAIN)))
        cycle_us = np.zeros(cycles)
        for k in range(cycles):
            t = partition.time
            t.now, t.dt, t.cycle = run.now, PERIOD, partition.cycle_count
            scratch[:] = 0
            start = time.perf_counter_ns()
            partition.cycle_timed(scratch)
            cycle_us[k] = (time.perf_counter_ns() - start) / 1000.0
            per_module[k] = scratch[rows] / 1000.0
            run.cycles += 1
    finally:
        run.stop()
    scale = REFERENCE_COPYTO_NS / (0.5 * (before + reference_ns()))
    total = float(cycle_us.sum())
    modules = {}
    for j, name in enumerate(CHAIN):
        column = per_module[:, j]
        modules[name] = {
            "p50_us": round(float(np.percentile(column, 50)), 1),
            "p99_us": round(float(np.percentile(column, 99)), 1),
            "share": round(float(column.sum()) / total, 4),
            "p50_us_at_reference_speed": round(float(np.percentile(column, 50)) * scale, 1),
        }
    chain_p50 = sum(m["p50_us"] for m in modules.values())
    return {
        "cycles": cycles,
        "cycle_p50_us": round(float(np.percentile(cycle_us, 50)), 1),
        "cycle_p99_us": round(float(np.percentile(cycle_us, 99)), 1),
        "modules": modules,
        "chain_p50_us": round(chain_p50, 1),  # the sum of the four p50s
        "chain_share": round(float(per_module.sum()) / total, 4),
        "chain_p50_us_at_reference_speed": round(chain_p50 * scale, 1),
        "budget_share_p50": round(chain_p50 / (PERIOD * 1e6), 4),
    }


def run(args) -> int:
    result = measure(args.seconds)
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"person tracking, {result['cycles']} cycles of {PERIOD * 1e3:.0f} ms: cycle p50 "
          f"{result['cycle_p50_us']} us, p99 {result['cycle_p99_us']} us")
    print(f"{'module':<14}{'p50 us':>9}{'p99 us':>9}{'share':>8}{'p50 at ref':>12}")
    for name, m in result["modules"].items():
        print(f"{name:<14}{m['p50_us']:>9}{m['p99_us']:>9}{m['share']:>8.1%}"
              f"{m['p50_us_at_reference_speed']:>12}")
    print(f"{'all four':<14}{result['chain_p50_us']:>9}{'':>9}{result['chain_share']:>8.1%}"
          f"{result['chain_p50_us_at_reference_speed']:>12}   "
          f"({result['budget_share_p50']:.1%} of the 10 ms cycle)")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "tracking", help="cost of hearing and fusion per person-tracking cycle")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--seconds", type=float, default=30.0,
                        help="simulated seconds of the scenario to measure (its script lasts "
                             "28.6 s, then the robot idles)")
    parser.set_defaults(func=run)
