"""`mcaframe bench servo`: servo arms of N joints, batched against one call per module.

Each joint is the example's servo group (simulated axis -> low-pass filter -> PD controller)
under one setpoint generator. The same arm is compiled twice, `batch=True` (the filters and PD
controllers of all joints as one numpy call per level) and `batch=False`, checked to give
bit-identical buffers, then both cycles are timed in interleaved rounds; the median per cycle
and the ratio batched / alone are reported (below 1: batching pays). The classes ask for five
members before they batch (`batch_min_members`), so smaller arms run alone in both plans.
"""

from __future__ import annotations

import json
import statistics


def _arm(joints: int):
    from mcaframe import Group
    from mcaframe.groups.example import build_axis
    from mcaframe.modules.servo import SetpointGenerator

    root = Group("arm")
    setpoints = root.add(SetpointGenerator("setpoints", high=0.8, period_s=0.5))
    for k in range(joints):
        axis = root.add(build_axis(f"joint{k}", inertia=0.05 * (k + 1)))
        root.control_edge(setpoints, axis)
    return root


def measure(joints: int, rounds: int = 15, calls: int = 1000) -> dict:
    import numpy as np

    from mcaframe.bench.kernel import time_per_call

    plans = {}
    for batched in (True, False):
        plan = _arm(joints).compile(batch=batched)
        plan.start()
        plan.partitions["main"].time.dt = 0.001
        plans[batched] = plan
    for _ in range(50):
        for plan in plans.values():
            plan.cycle()
    if not np.array_equal(plans[True].buffer, plans[False].buffer):
        raise AssertionError("batched and per-module plans disagree")
    times: dict[bool, list[float]] = {True: [], False: []}
    for _ in range(rounds):
        for batched, plan in plans.items():
            times[batched].append(time_per_call(plan.partitions["main"].cycle, calls))
    batched_us, alone_us = statistics.median(times[True]), statistics.median(times[False])
    return {"joints": joints,
            "batches": len(plans[True].partitions["main"].describe_batches()),
            "batched_us": round(batched_us, 2), "alone_us": round(alone_us, 2),
            "ratio": round(batched_us / alone_us, 3)}


def _run(args) -> int:
    sizes = [int(s) for s in args.joints.split(",")]
    cases = [measure(n) for n in sizes]
    if args.json:
        print(json.dumps(cases, indent=2))
        return 0
    print(f"{'joints':>6} {'batches':>7} {'batched µs':>11} {'alone µs':>9} {'ratio':>6}")
    for case in cases:
        print(f"{case['joints']:>6} {case['batches']:>7} {case['batched_us']:>11.2f} "
              f"{case['alone_us']:>9.2f} {case['ratio']:>6.3f}")
    print("ratio = batched / one call per module, per cycle, interleaved rounds, median")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("servo", help="servo arms: batched modules vs one call each")
    parser.add_argument("--json", action="store_true", help="print the cases as JSON")
    parser.add_argument("--joints", default="2,5,7,23", help="joint counts, comma-separated")
    parser.set_defaults(func=_run)
