"""`mcaframe bench live`: what the live view costs the loop, with clients watching.

- plain_us / live_us / overhead_us: µs per cycle of 100 modules (the recording benchmark's
  graph), simulated time, without an observer and with a live view that one client (a separate
  process, `probe.py`) subscribes to on every topic; blocks of both interleaved in one process.
  The publisher sends while a live block runs (what it takes from the loop counts) and drains
  the rest before the next plain block; its own CPU per cycle is `publisher_cpu_us`.
- overruns_plain / overruns_live: `--rt-modules` (default 20) of the same modules at 1 kHz in
  real time with a live view and no client, and with three clients subscribed to everything,
  same length, alternated in rounds, the view at its default rate (DEFAULT_RATE_HZ); and
  `overruns_live_full_rate` with three clients and every cycle sent (`--live-rate full`).
  (100 of them can take longer than 1 ms a cycle on a busy 2-core machine: their overruns
  would measure the plan, not the view.)
- dropped: messages lost in the default-rate runs with clients: cycles the live view's rings
  dropped, plus what the SDK dropped from a client's backlog (handed to the SDK for a client,
  `Live.sent_per_client`, minus what that client received); `dropped_full_rate` the same at
  full rate. Cycles left out by the rate cap are `decimated`, not dropped.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

from mcaframe.bench.record import BlockRunner, started_plan
from mcaframe.live import probe
from mcaframe.live.server import DEFAULT_RATE_HZ


class _Clients:
    """`n` probe processes subscribed to every topic of the server at `url`."""

    def __init__(self, url: str, n: int):
        # the probe is stdlib only: run as a file it starts without importing mcaframe
        self.processes = [subprocess.Popen([sys.executable, probe.__file__, url],
                                           stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                           text=True) for _ in range(n)]
        for process in self.processes:
            assert process.stdout is not None
            line = process.stdout.readline().strip()
            if line != "ready":
                raise RuntimeError(f"a benchmark client did not subscribe (said {line!r})")

    def close(self) -> list[int]:
        """Each client's count of message-data frames received (after the server closed)."""
        counts = []
        for process in self.processes:
            out, _ = process.communicate(timeout=30)
            counts.append(int(out.split()[-1]) if out.split() else 0)
        return counts


def _wait_subscribed(live, timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while len(live.stats()["subscribed_partitions"]) < len(live.plan.partitions):
        if time.monotonic() > deadline:
            raise RuntimeError("the clients did not subscribe within 10 s")
        time.sleep(0.01)


def _median(values: list[float]) -> float:
    ordered = sorted(values)
    return ordered[len(ordered) // 2]


def _drained(live, timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while live.stats()["queued"] and time.monotonic() < deadline:
        time.sleep(0.005)


def per_cycle(n_modules: int, cycles: int) -> dict:
    from mcaframe.live import Live

    plain = BlockRunner(started_plan(n_modules))
    plan = started_plan(n_modules)
    live = Live(plan, port=0)
    clients = _Clients(live.url, 1)
    try:
        _wait_subscribed(live)
        watched = BlockRunner(plan, live)
        plain.run(200)
        watched.run(200)
        plain.wall = watched.wall = plain.cpu = watched.cpu = 0.0
        block, done = 250, 0
        pairs: list[tuple[float, ...]] = []  # plain, live wall and CPU µs per cycle, per pair
        while done < cycles:
            n = min(block, cycles - done)
            before = (plain.wall, watched.wall, plain.cpu, watched.cpu)
            first, second = (plain, watched) if len(pairs) % 2 == 0 else (watched, plain)
            first.run(n)  # alternate which goes first: a block after a pause runs colder
            second.run(n)  # while the live one runs the publisher sends: what it takes counts
            pairs.append(tuple((after - start) / n * 1e6 for after, start in zip(
                (plain.wall, watched.wall, plain.cpu, watched.cpu), before, strict=True)))
            done += n
            _drained(live)  # the rest it sends before the next plain block (its CPU: below)
        stats = live.stats()
    finally:
        live.close()
        received = clients.close()
    samples = sorted(watched.samples)
    # medians over the block pairs: a block that a neighbour process slowed down is one vote
    plain_us, live_us = _median([p[0] for p in pairs]), _median([p[1] for p in pairs])
    return {"plain_us": round(plain_us, 2), "live_us": round(live_us, 2),
            "overhead_us": round(_median([p[1] - p[0] for p in pairs]), 2),
            "overhead_cpu_us": round(_median([p[3] - p[2] for p in pairs]), 2),
            "publisher_cpu_us": round(live.publisher_cpu_s / cycles * 1e6, 2),
            "on_cycle_p50_us": round(samples[len(samples) // 2] / 1e3, 2),
            "on_cycle_p99_us": round(samples[int(len(samples) * 0.99)] / 1e3, 2),
            "published": stats["published"], "received": received,
            "dropped_per_cycle_run": stats["dropped"]}


def realtime(n_modules: int, seconds: float, clients: int,
             max_rate_hz: float | None = None) -> dict:
    """`n_modules` of the benchmark's modules in real time at 1 kHz with a live view and
    `clients` subscribed to every topic (sent every cycle, or at `max_rate_hz`)."""
    from mcaframe.executor import Executor
    from mcaframe.live import Live

    plan = started_plan(n_modules)
    plan.stop()
    live = Live(plan, port=0, max_rate_hz=max_rate_hz)
    probes = _Clients(live.url, clients) if clients else None
    try:
        if probes is not None:
            _wait_subscribed(live)
        executor = Executor(plan, 1000.0, "real", observers=[live], print_table=False,
                            handle_signals=False, log=lambda line: None)
        executor.run(duration=seconds)
        container = executor.stats()["containers"]
        _drained(live)
        time.sleep(0.5)  # what the SDK still holds for a client reaches it
        stats = live.stats()
    finally:
        live.close()
        received = probes.close() if probes is not None else []
    overruns = sum(c["overruns"] for c in container.values())
    sent = sum(stats["sent_per_client"].values())
    return {"overruns": overruns, "cycles": sum(c["cycles"] for c in container.values()),
            "dropped": stats["dropped"] + max(0, sent - sum(received)),
            "decimated": stats["decimated"], "received": received}


# (clients, live rate cap in Hz): no client and three at the default rate, three at full rate
CASES = ((0, DEFAULT_RATE_HZ), (3, DEFAULT_RATE_HZ), (3, None))


def _rounds(n_modules: int, seconds: float, rounds: int) -> list[dict]:
    """Real-time runs of each case in turn (the order rotating every round, so a load that
    drifts weighs on all alike), summed per case."""
    totals: list[dict] = [{} for _ in CASES]
    for k in range(rounds):
        order = list(range(len(CASES)))
        order = order[k % len(order):] + order[:k % len(order)]
        for case in order:
            clients, rate = CASES[case]
            row = realtime(n_modules, seconds / rounds, clients, rate)
            total = totals[case]
            for key in ("overruns", "cycles", "dropped", "decimated"):
                total[key] = total.get(key, 0) + row[key]
            total["received"] = [a + b for a, b in zip(total.get("received", [0] * clients),
                                                       row["received"], strict=True)]
    return totals


def run(args) -> int:
    cost = per_cycle(args.modules, args.cycles)
    alone, watched, full = _rounds(args.rt_modules, args.seconds, args.rounds)
    result = {
        "modules": args.modules, "clients": 3, "dropped": watched["dropped"],
        "rt_modules": args.rt_modules, "live_rate_hz": DEFAULT_RATE_HZ,
        "plain_us": cost["plain_us"], "live_us": cost["live_us"],
        "overhead_us": cost["overhead_us"], "overhead_cpu_us": cost["overhead_cpu_us"],
        "publisher_cpu_us": cost["publisher_cpu_us"],
        "overruns_plain": alone["overruns"], "overruns_live": watched["overruns"],
        "overruns_live_full_rate": full["overruns"], "dropped_full_rate": full["dropped"],
        "decimated": watched["decimated"],
        "realtime_cycles": [alone["cycles"], watched["cycles"], full["cycles"]],
        "on_cycle_p50_us": cost["on_cycle_p50_us"], "on_cycle_p99_us": cost["on_cycle_p99_us"],
        "messages_received_per_client": watched["received"],
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"live view, {args.modules} modules")
    print(f"  plain        {result['plain_us']:9.2f} µs/cycle")
    print(f"  live         {result['live_us']:9.2f} µs/cycle   (one client on every topic)")
    print(f"  overhead     {result['overhead_us']:9.2f} µs/cycle   (target <= 30)")
    print(f"  overhead CPU {result['overhead_cpu_us']:9.2f} µs/cycle   (loop thread CPU time)")
    print(f"  publisher    {result['publisher_cpu_us']:9.2f} µs/cycle   (its own thread's CPU)")
    print(f"  on_cycle     p50 {result['on_cycle_p50_us']} µs, p99 {result['on_cycle_p99_us']} "
          "µs (loop thread)")
    print(f"  {args.rt_modules} modules at 1 kHz, {args.seconds:g} s each: "
          f"{result['overruns_plain']} overruns "
          f"without clients, {result['overruns_live']} with 3 clients at "
          f"{DEFAULT_RATE_HZ:g} Hz "
          f"(dropped {result['dropped']}, "
          f"received {result['messages_received_per_client']} messages per client); "
          f"{result['overruns_live_full_rate']} with 3 clients and --live-rate full "
          f"(dropped {result['dropped_full_rate']})")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "live", help="cost of the live view to the loop, with Foxglove clients subscribed")
    parser.add_argument("--json", action="store_true", help="machine-readable result")
    parser.add_argument("--modules", type=int, default=100)
    parser.add_argument("--cycles", type=int, default=10_000)
    parser.add_argument("--seconds", type=float, default=5.0,
                        help="length of the 1 kHz real-time runs of each case, in total")
    parser.add_argument("--rt-modules", type=int, default=20,
                        help="modules of the 1 kHz real-time runs")
    parser.add_argument("--rounds", type=int, default=3,
                        help="alternating rounds the real-time runs are split into")
    parser.set_defaults(func=run)
