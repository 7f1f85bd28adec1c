"""`mcaframe bench peers`: mcaframe against the frameworks a user would pick instead, in one run.

Workloads (mcaframe.bench.peer_workloads): "chain", a constant source -> N discrete gains on a
7-vector -> sink, and "robot", five ARMAR-like arm groups driver -> filter -> kinematics ->
controller -> driver. Frameworks: mcaframe, a hand-written loop, a numpy lower bound, bdsim,
PathSim, Drake with C++ primitives and Drake with Python LeafSystems (one file each,
mcaframe/bench/peer_*.py, whose docstrings say how each peer is written and stepped), and with
`--batched` "mcaframe-batched": the same robot modules run through their batched forms, each
level's five same-class modules as one numpy call (mcaframe.batch).

Method: every case is built, then checked against mcaframe (same numbers after the same steps,
else it is not timed), then all cases are timed in interleaved rounds in this one process; the
median over rounds is reported. Missing peers are skipped with one line saying how to install
them. The machine is shared: compare ratios within one run, never absolute times across runs.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
import json
import os
import statistics
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from mcaframe.bench.peer_workloads import blocks, reference_chain, reference_robot, robot_spec
from mcaframe.errors import MCAFrameError

FRAMEWORKS = ("mcaframe", "hand-loop", "numpy", "bdsim", "pathsim", "drake-cpp", "drake-python")
EXTRAS = ("mcaframe-batched",)
_MODULES = {
    "mcaframe": "peer_mcaframe",
    "hand-loop": "peer_handloop",
    "numpy": "peer_numpy",
    "bdsim": "peer_bdsim",
    "pathsim": "peer_pathsim",
    "drake-cpp": "peer_drake_cpp",
    "drake-python": "peer_drake_python",
    "mcaframe-batched": "peer_batched",
}
_DISTRIBUTIONS = {"bdsim": "bdsim", "pathsim": "pathsim", "pydrake": "drake"}
CHECK_STEPS = 3
RTOL = 1e-9


class PeerBenchError(MCAFrameError):
    """Bad arguments to `mcaframe bench peers`, or mcaframe itself computing wrong numbers."""


@dataclass
class Timed:
    workload: str
    n: int
    framework: str
    case: object
    steps: int = 1
    samples: list[float] = field(default_factory=list)


def peer_module(framework: str):
    return importlib.import_module(f"mcaframe.bench.{_MODULES[framework]}")


def missing_requirement(framework: str) -> str | None:
    """Why the framework cannot run here (the line printed when it is skipped), or None."""
    module = peer_module(framework)
    for requirement in module.REQUIRES:
        if importlib.util.find_spec(requirement) is None:
            dist = _DISTRIBUTIONS.get(requirement, requirement)
            return (f"{framework}: skipped, '{requirement}' is not installed "
                    f"(pip install 'mcaframe[bench]', or pip install {dist})")
    return None


def versions() -> dict[str, str]:
    found = {}
    for dist in ("numpy", "bdsim", "pathsim", "drake"):
        try:
            found[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            continue
    return found


def build(framework: str, workload: str, n: int, spec):
    """A fresh case, or None if the framework has no form of this workload."""
    module = peer_module(framework)
    builder = getattr(module, f"build_{workload}", None)
    if builder is None:
        return None
    return builder(n) if workload == "chain" else builder(spec)


def expected(workload: str, n: int, spec, steps: int) -> np.ndarray:
    return reference_chain(n) if workload == "chain" else reference_robot(spec, steps)


def agrees(result: np.ndarray, wanted: np.ndarray) -> tuple[bool, float]:
    result = np.asarray(result, dtype=float)
    if result.shape != wanted.shape:
        return False, float("inf")
    error = float(np.max(np.abs(result - wanted) / (np.abs(wanted) + 1e-12)))
    return bool(np.allclose(result, wanted, rtol=RTOL, atol=1e-12)), error


def prepare(frameworks, workloads, sizes, say) -> list[Timed]:
    """Build every case and check its numbers against mcaframe; drop (with a line) what fails."""
    spec = robot_spec()
    cases: list[Timed] = []
    skipped: set[str] = set()
    for framework in frameworks:
        reason = missing_requirement(framework)
        if reason:
            say(reason)
            skipped.add(framework)
    for workload in workloads:
        for n in (sizes if workload == "chain" else [len(spec.arms)]):
            reference = None
            for framework in frameworks:
                if framework in skipped:
                    continue
                try:
                    case = build(framework, workload, n, spec)
                    if case is None:
                        continue
                    case.run(CHECK_STEPS)
                    result = np.asarray(case.result(), dtype=float)
                except Exception as error:  # noqa: BLE001 - a broken peer is reported, not fatal
                    if framework == "mcaframe":
                        raise PeerBenchError(
                            f"mcaframe's own {workload} workload (N={n}) failed: "
                            f"{type(error).__name__}: {error}") from error
                    say(f"{framework}: skipped {workload} N={n}, it failed: "
                        f"{type(error).__name__}: {error}")
                    continue
                if framework == "mcaframe":
                    ok, err = agrees(result, expected(workload, n, spec, CHECK_STEPS))
                    if not ok:
                        raise PeerBenchError(
                            f"mcaframe computes the {workload} workload wrong (N={n}, relative "
                            f"error {err:.2e} against plain numpy); nothing would be meaningful")
                    reference = result
                elif reference is None:
                    say(f"{framework}: skipped {workload} N={n}, no mcaframe result to compare")
                    continue
                else:
                    ok, err = agrees(result, reference)
                    if not ok:
                        say(f"{framework}: skipped {workload} N={n}, its numbers differ from "
                            f"mcaframe's (relative error {err:.2e}); a wrong program is not timed")
                        continue
                cases.append(Timed(workload, n, framework, case))
    return cases


def _seconds(case, steps: int) -> float:
    start = time.perf_counter()
    case.run(steps)
    return time.perf_counter() - start


def calibrate(timed: Timed, budget_s: float) -> None:
    """Steps per batch so that one batch takes about budget_s (at least one step)."""
    steps = 1
    elapsed = _seconds(timed.case, steps)
    while elapsed < budget_s / 4 and steps < 1_000_000:
        steps *= 4
        elapsed = _seconds(timed.case, steps)
    timed.steps = max(1, int(steps * budget_s / max(elapsed, 1e-9)))


def _sample_us(timed: Timed) -> float:
    """µs per step of one batch; for peers whose every run restarts with a fixed set-up cost
    (bdsim's `run` always starts at t = 0), the slope between a run of k and one of 2k steps."""
    if getattr(timed.case, "restarts", False):
        single = _seconds(timed.case, timed.steps)
        double = _seconds(timed.case, 2 * timed.steps)
        return max(double - single, 0.0) / timed.steps * 1e6
    return _seconds(timed.case, timed.steps) / timed.steps * 1e6


def measure(cases: list[Timed], rounds: int, budget_s: float) -> None:
    for timed in cases:
        calibrate(timed, budget_s)
    for _ in range(rounds):
        for timed in cases:
            timed.samples.append(_sample_us(timed))


def summarise(cases: list[Timed]) -> list[dict]:
    mcaframe = {(c.workload, c.n): c for c in cases if c.framework == "mcaframe"}
    base = {key: statistics.median(c.samples) for key, c in mcaframe.items()}
    rows = []
    for c in cases:
        median = statistics.median(c.samples)
        paired = statistics.median(  # same-round ratios: cancels load drifts between rounds
            s / b for s, b in zip(c.samples, mcaframe[(c.workload, c.n)].samples, strict=True))
        q1, _, q3 = statistics.quantiles(c.samples, n=4) if len(c.samples) > 1 else [median] * 3
        count = blocks(c.workload, c.n)
        rows.append({
            "workload": c.workload,
            "n": c.n,
            "framework": c.framework,
            "us_per_step": round(median, 3),
            "ratio_to_mcaframe": round(median / base[(c.workload, c.n)], 3),
            "ratio_paired": round(paired, 3),
            "us_per_block": round(median / count, 4),
            "blocks": count,
            "iqr_us_per_step": [round(q1, 3), round(q3, 3)],
            "steps_per_batch": c.steps,
            "rounds": len(c.samples),
        })
    return rows


def print_table(rows: list[dict], out=None) -> None:
    out = out or sys.stdout
    print(f"{'workload':<8} {'N':>5} {'framework':<17} {'µs/step':>10} {'µs/block':>9} "
          f"{'x mcaframe':>10} {'paired':>7} {'IQR µs/step':>19}", file=out)
    for r in rows:
        iqr = f"{r['iqr_us_per_step'][0]:.1f}-{r['iqr_us_per_step'][1]:.1f}"
        print(f"{r['workload']:<8} {r['n']:>5} {r['framework']:<17} {r['us_per_step']:>10.2f} "
              f"{r['us_per_block']:>9.3f} {r['ratio_to_mcaframe']:>10.2f} "
              f"{r['ratio_paired']:>7.2f} {iqr:>19}", file=out)
    print("x mcaframe = framework's median µs per step / mcaframe's, same workload and N "
          "(> 1: mcaframe is faster; per block it is the same ratio); paired = median over "
          "rounds of the same-round ratio, less sensitive to load changing between rounds.",
          file=out)


def _parse_sizes(text: str) -> list[int]:
    try:
        sizes = [int(s) for s in text.split(",") if s.strip()]
    except ValueError as error:
        raise PeerBenchError(f"--n {text!r}: expected comma-separated integers") from error
    if not sizes or min(sizes) < 1:
        raise PeerBenchError(f"--n {text!r}: sizes must be positive integers")
    return sizes


def _parse_list(text: str, allowed: tuple[str, ...], option: str) -> list[str]:
    chosen = [s.strip() for s in text.split(",") if s.strip()]
    unknown = [s for s in chosen if s not in allowed]
    if unknown or not chosen:
        raise PeerBenchError(f"{option} {text!r}: unknown {', '.join(unknown) or 'empty list'};"
                             f" choose from {', '.join(allowed)}")
    return chosen


def run(args) -> int:
    sizes = _parse_sizes(args.n)
    frameworks = _parse_list(args.frameworks, FRAMEWORKS + EXTRAS, "--frameworks")
    frameworks = ["mcaframe"] + [f for f in frameworks if f != "mcaframe"]  # the base first
    if args.batched:
        frameworks += [f for f in EXTRAS if f not in frameworks]
    workloads = _parse_list(args.workloads, ("chain", "robot"), "--workloads")
    if args.rounds < 1:
        raise PeerBenchError("--rounds must be at least 1")
    notes = sys.stderr if args.json else sys.stdout

    def say(line: str) -> None:
        print(line, file=notes, flush=True)

    load_before = os.getloadavg()
    cases = prepare(frameworks, workloads, sizes, say)
    measure(cases, args.rounds, args.budget_ms / 1000.0)
    rows = summarise(cases)
    load_after = os.getloadavg()
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print_table(rows)
    found = ", ".join(f"{k} {v}" for k, v in versions().items())
    print(f"{len(rows)} cases, {args.rounds} interleaved rounds, median reported; {found}; "
          f"Python {sys.version.split()[0]}; {os.cpu_count()} CPUs, load average "
          f"{load_before[0]:.2f} before, {load_after[0]:.2f} after (shared machine: "
          "absolute times vary between runs, ratios much less).")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "peers", help="mcaframe vs hand loop, numpy, bdsim, PathSim, Drake (C++ and Python)")
    parser.add_argument("--json", action="store_true", help="print the cases as JSON")
    parser.add_argument("--n", default="10,100,1000", help="chain lengths, comma-separated")
    parser.add_argument("--frameworks", default=",".join(FRAMEWORKS),
                        help="comma-separated subset (mcaframe always runs: it is the base)")
    parser.add_argument("--batched", action="store_true",
                        help="also time " + ", ".join(EXTRAS)
                        + " (the robot's modules through their Module.batch_method forms)")
    parser.add_argument("--workloads", default="chain,robot", help="chain, robot or both")
    parser.add_argument("--rounds", type=int, default=15, help="interleaved timing rounds")
    parser.add_argument("--budget-ms", type=float, default=40.0,
                        help="target duration of one timed batch of steps")
    parser.set_defaults(func=run)
