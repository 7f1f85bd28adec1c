"""`mcaframe bench net`: coordination-net engine speed and analysis scaling.

Firings per second of the paper's Table 2 net under the seeded random policy, on the bit-set
fast path (`NetState.run`) and, side by side, through the general one-call-per-firing
`NetState.step`; then the time to build and fully analyse the n-subsystem generalisation of
Table 2 (2n places, n + 2^n - 1 transitions) for n = 8, 10, 12; then the analysis budgets: a
ring of 2,000 places (2,000 states, read as a P/T net as files from other tools are) answered
in full, and 1,000 independent toggles (2^1000 states) stopped at a memory budget. Targets:
>= 1,000,000 firings/s; n = 12 in < 1 s; the ring in < 10 s. Best of ``--repeat`` runs, since
the machines are shared (the toggle run once: it takes as long as its budget lasts).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from mcaframe.petri import Net, NetBuilder, RandomPolicy, analyse

TARGET_FIRINGS_PER_S = 1_000_000
TARGET_N12_SECONDS = 1.0
TARGET_RING_SECONDS = 10.0


def ring_net(n: int, *, mode: str = "pt") -> Net:
    """One token circling n places: n states, one enabled transition in each."""
    builder = NetBuilder(f"ring{n}", mode=mode)
    for i in range(n):
        builder.place(f"p{i}", initial=1 if i == 0 else 0)
    for i in range(n):
        builder.transition(f"t{i}", [f"p{i}"], [f"p{(i + 1) % n}"])
    return builder.build()


def toggles_net(n: int, *, mode: str = "ce") -> Net:
    """n independent off/on switches: 2^n states, n enabled transitions in each."""
    builder = NetBuilder(f"toggles{n}", mode=mode)
    for i in range(n):
        builder.place(f"off{i}", initial=1).place(f"on{i}")
    for i in range(n):
        builder.transition(f"up{i}", [f"off{i}"], [f"on{i}"])
        builder.transition(f"down{i}", [f"on{i}"], [f"off{i}"])
    return builder.build()


def measure_firings(firings: int, repeat: int, seed: int = 0) -> dict:
    from mcaframe.nets.table2 import table2_net
    net = table2_net(events=False)
    best_run = best_step = 0.0
    for r in range(repeat):
        state = net.new_state(policy=RandomPolicy(seed + r))
        state.run(1000)  # warm the per-marking memo
        began = time.perf_counter()
        fired = state.run(firings)
        best_run = max(best_run, fired / (time.perf_counter() - began))
        state = net.new_state(policy=RandomPolicy(seed + r))
        steps = max(1, firings // 20)
        began = time.perf_counter()
        for _ in range(steps):
            state.step()
        best_step = max(best_step, steps / (time.perf_counter() - began))
    return {"firings_per_s": round(best_run), "firings_per_s_step": round(best_step),
            "fast_path_ratio": round(best_run / best_step, 2)}


def measure_analysis(sizes: list[int], repeat: int) -> list[dict]:
    from mcaframe.nets.table2 import generalised_table2
    rows = []
    for n in sizes:
        best = None
        for _ in range(repeat):
            began = time.perf_counter()
            net = generalised_table2(n)
            report = analyse(net)
            seconds = time.perf_counter() - began
            if best is None or seconds < best["seconds"]:
                best = {"n": n, "places": len(net.places), "transitions": len(net.transitions),
                        "states": report.states, "edges": report.graph.n_edges,
                        "live": report.live, "safe": report.safe,
                        "reversible": report.reversible, "seconds": round(seconds, 4)}
        rows.append(best)
    return rows


def measure_budgets(ring: int, toggles: int, toggle_memory: int, repeat: int) -> dict:
    """The ring analysed in full (best of ``repeat``), the toggles up to their memory budget."""
    best = None
    for _ in range(repeat):
        net = ring_net(ring)
        began = time.perf_counter()
        report = analyse(net)
        seconds = time.perf_counter() - began
        if best is None or seconds < best["seconds"]:
            best = {"places": ring, "states": report.states, "result": report.result,
                    "seconds": round(seconds, 4)}
    net = toggles_net(toggles)
    began = time.perf_counter()
    report = analyse(net, max_memory=toggle_memory)
    return {"ring": best, "toggles": {
        "toggles": toggles, "max_memory": toggle_memory, "states": report.states,
        "stopped_by": report.stopped_by, "memory_bytes": report.graph.memory_bytes,
        "result": report.result, "seconds": round(time.perf_counter() - began, 4)}}


def run(args) -> int:
    result = measure_firings(args.firings, args.repeat)
    result["analysis"] = measure_analysis(sorted(args.n), args.repeat)
    result["budgets"] = measure_budgets(args.ring, args.toggles, args.toggle_memory,
                                        args.repeat)
    result["targets"] = {"firings_per_s": TARGET_FIRINGS_PER_S,
                         "n12_seconds": TARGET_N12_SECONDS,
                         "ring_seconds": TARGET_RING_SECONDS}
    if args.json:
        json.dump(result, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    print(f"Table 2 net, random policy: {result['firings_per_s']:,} firings/s (run, fast path), "
          f"{result['firings_per_s_step']:,} firings/s (step), ratio "
          f"{result['fast_path_ratio']}x; target >= {TARGET_FIRINGS_PER_S:,}")
    print("n-subsystem generalisation, build + full analysis:")
    for row in result["analysis"]:
        print(f"  n={row['n']:>2}: {row['places']} places, {row['transitions']} transitions, "
              f"{row['states']} states, {row['edges']} edges: {row['seconds'] * 1e3:.1f} ms")
    ring, toggles = result["budgets"]["ring"], result["budgets"]["toggles"]
    print(f"ring of {ring['places']} places (P/T): {ring['states']} states, {ring['result']}: "
          f"{ring['seconds'] * 1e3:.1f} ms; target < {TARGET_RING_SECONDS:g} s")
    print(f"{toggles['toggles']} toggles, {toggles['max_memory'] >> 20} MiB budget: "
          f"{toggles['result']}, stopped by {toggles['stopped_by']} after {toggles['states']:,} "
          f"states: {toggles['seconds']:.1f} s")
    return 0


def _mebibytes(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number of MiB: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1 MiB, got {value}")
    return value << 20


def register(subparsers) -> None:
    parser = subparsers.add_parser("net", help="Petri net firing rate and analysis scaling")
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument("--firings", type=int, default=2_000_000,
                        help="firings per fast-path measurement")
    parser.add_argument("--repeat", type=int, default=3, help="runs per case (best is kept)")
    parser.add_argument("--n", type=int, nargs="+", default=[8, 10, 12],
                        help="subsystem counts of the Table 2 generalisation")
    parser.add_argument("--ring", type=int, default=2000, help="places of the ring net")
    parser.add_argument("--toggles", type=int, default=1000, help="switches of the toggle net")
    parser.add_argument("--toggle-memory", type=_mebibytes, default=256 << 20, metavar="MIB",
                        help="memory budget of the toggle net in MiB (default 256)")
    parser.set_defaults(func=run)
