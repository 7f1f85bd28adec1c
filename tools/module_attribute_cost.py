"""ns per `self.so` read, per attribute write and per element write inside a module method,
for this checkout's Module and, side by side in the same process, another checkout's; with
`--armar`, also the busy ARMAR robot's CPU time per cycle with and without the vector
rebinding guard (Module.__setattr__ removed for the "without" rounds), interleaved.

    python tools/module_attribute_cost.py --other /path/to/other/checkout [--armar]

The other checkout's `mcaframe/module.py` is loaded under another name (its imports resolve
to this checkout's kernel). Rounds alternate between the classes; each figure is the minimum
over rounds minus an empty loop's, so machine noise mostly cancels. Modules are measured as
constructed: a compiled module's vectors are instance attributes of the same kind (views).
"""

from __future__ import annotations

import argparse
import importlib.util
import time
from pathlib import Path

LOOP = 20_000
UNROLL = 5


def _load_other(checkout: Path):
    spec = importlib.util.spec_from_file_location("other_mcaframe_module",
                                                  checkout / "mcaframe" / "module.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.Module


def _probe(base):
    class Probe(base):
        sensor_outputs = ("a", "b", "c")

        def __init__(self, name):
            super().__init__(name)
            self.count = 0.0

        def reads(self, n):
            for _ in range(n):
                self.so  # noqa: B018 - the read is what is measured
                self.so  # noqa: B018 - the read is what is measured
                self.so  # noqa: B018 - the read is what is measured
                self.so  # noqa: B018 - the read is what is measured
                self.so  # noqa: B018 - the read is what is measured

        def writes(self, n):
            for _ in range(n):
                self.count = 1.0
                self.count = 1.0
                self.count = 1.0
                self.count = 1.0
                self.count = 1.0

        def element_writes(self, n):
            for _ in range(n):
                self.so[0] = 1.0
                self.so[0] = 1.0
                self.so[0] = 1.0
                self.so[0] = 1.0
                self.so[0] = 1.0

        def empty(self, n):
            for _ in range(n):
                pass

    return Probe


def measure(classes: dict[str, type], rounds: int) -> dict[str, dict[str, float]]:
    objects = {name: cls("m") for name, cls in classes.items()}
    best: dict[tuple[str, str], float] = {}
    for _ in range(rounds):
        for name, obj in objects.items():
            for case in ("reads", "writes", "element_writes", "empty"):
                method = getattr(obj, case)
                start = time.perf_counter_ns()
                method(LOOP)
                ns = (time.perf_counter_ns() - start) / LOOP
                best[(name, case)] = min(best.get((name, case), float("inf")), ns)
    return {name: {case: (best[(name, case)] - best[(name, "empty")]) / UNROLL
                   for case in ("reads", "writes", "element_writes")} for name in objects}


def armar_guard_cost(rounds: int = 30, block: int = 40) -> tuple[float, float]:
    """Median CPU µs per busy ARMAR cycle (bench armar's workload) with and without the guard,
    in alternating blocks of cycles so both sample the whole trajectory."""
    import statistics

    from mcaframe.groups.armar import build_robot
    from mcaframe.groups.armar.bench import PERIOD, _script, busy_map
    from mcaframe.groups.armar.sim import SimulatedRun
    from mcaframe.module import Module

    guard = Module.__dict__["__setattr__"]
    run = SimulatedRun(build_robot(known_map=busy_map(), start=(-2.0, 0.0, 0.0)), PERIOD)
    partition = next(iter(run.plan.partitions.values()))
    samples: dict[bool, list[int]] = {True: [], False: []}
    k = 0

    def cycles(n: int, out: list[int] | None) -> None:
        nonlocal k
        for _ in range(n):
            _script(run, k)
            start = time.thread_time_ns()
            partition.cycle()
            if out is not None:
                out.append(time.thread_time_ns() - start)
            k += 1

    try:
        cycles(100, None)
        for _ in range(rounds):
            for guarded in (True, False):
                if guarded:
                    Module.__setattr__ = guard
                else:
                    del Module.__setattr__
                cycles(10, None)  # the interpreter re-specialises after the class changed
                cycles(block, samples[guarded])
    finally:
        Module.__setattr__ = guard
        run.stop()
    return (statistics.median(samples[True]) / 1e3, statistics.median(samples[False]) / 1e3)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--other", type=Path, required=True, help="another checkout's root")
    parser.add_argument("--rounds", type=int, default=60)
    parser.add_argument("--armar", action="store_true",
                        help="also the ARMAR cycle with and without the rebinding guard")
    args = parser.parse_args()
    from mcaframe.module import Module

    classes = {"this": _probe(Module), "other": _probe(_load_other(args.other))}
    result = measure(classes, args.rounds)
    print(f"{'ns per operation':<26} {'other':>8} {'this':>8} {'this/other':>10}")
    for case, label in (("reads", "self.so read"), ("writes", "self.count = 1.0"),
                        ("element_writes", "self.so[0] = 1.0")):
        other, this = result["other"][case], result["this"][case]
        print(f"{label:<26} {other:>8.1f} {this:>8.1f} {this / other:>10.2f}")
    if args.armar:
        guarded, bare = armar_guard_cost()
        print(f"busy ARMAR cycle, median CPU µs: without guard {bare:.1f}, with guard "
              f"{guarded:.1f}, ratio {guarded / bare:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
