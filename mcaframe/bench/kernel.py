"""`mcaframe bench kernel`: one compiled-plan cycle against a hand-written loop, interleaved.

Both run the same module objects on the same memory. The hand loop copies what the plan copies
(with numpy slice assignment, as a user would) and lets a module read its source in place where
the plan does; the ratio plan/hand is what the framework costs; target <= 1.3 at N = 100, 1000.
"""

from __future__ import annotations

import json
import statistics
import time

import numpy as np

from mcaframe.bench.kernel_workloads import build_chain, build_tree, hand_loop


def time_per_call(fn, calls: int) -> float:
    """µs per call of `fn`, over `calls` back-to-back calls."""
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - start) / calls * 1e6


def measure(shape: str, n: int, rounds: int = 15, budget_s: float = 0.02) -> dict:
    """Median µs per cycle of the plan and the hand loop, measured in alternating rounds."""
    group, order = (build_chain if shape == "chain" else build_tree)(n)
    plan = group.compile()
    plan.start()
    partition = plan.partitions["main"]
    hand = hand_loop(order, plan.buffer)
    plan.cycle()
    reference = [module.so.copy() for module, _ in order]
    plan.buffer[:] = 0.0
    hand()
    if not all(np.array_equal(r, module.so) for r, (module, _) in zip(reference, order,
                                                                       strict=True)):
        raise AssertionError("hand loop and plan disagree; the benchmark would compare apples "
                             "with pears")
    calls = max(10, int(budget_s / max(time_per_call(partition.cycle, 5) * 1e-6, 1e-7)))
    plan_us, hand_us = [], []
    for _ in range(rounds):
        plan_us.append(time_per_call(partition.cycle, calls))
        hand_us.append(time_per_call(hand, calls))
    plan_median = statistics.median(plan_us)
    hand_median = statistics.median(hand_us)
    return {
        "shape": shape,
        "n": len(plan.leaves),
        "plan_us": round(plan_median, 3),
        "hand_us": round(hand_median, 3),
        "ratio": round(plan_median / hand_median, 3),
    }


def run(args) -> int:
    sizes = [int(s) for s in args.n.split(",")]
    cases = [measure(shape, n) for n in sizes for shape in ("chain", "tree")]
    if args.json:
        print(json.dumps(cases, indent=2))
        return 0
    print(f"{'shape':<6} {'N':>5} {'plan µs/cycle':>14} {'hand µs/cycle':>14} {'ratio':>6}")
    for case in cases:
        print(f"{case['shape']:<6} {case['n']:>5} {case['plan_us']:>14.2f} "
              f"{case['hand_us']:>14.2f} {case['ratio']:>6.3f}")
    print("ratio = plan / hand-written loop, same modules, same memory, interleaved rounds")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("kernel", help="compiled plan vs hand-written loop")
    parser.add_argument("--json", action="store_true", help="print the cases as JSON")
    parser.add_argument("--n", default="10,100,1000", help="comma-separated module counts")
    parser.set_defaults(func=run)
