"""`mcaframe bench parts`: what crossing a part boundary costs, and what a part buys.

1. Latency: one cross-part edge at 1 kHz between two processes on the real clock. `edge` is
   from the producer module's write (a monotonic stamp in its sensor output) to the sample's
   arrival in the consumer's process (a callback on the edge's key); `zenoh` is a raw Zenoh
   put -> callback between the same two processes in the same run, sent at the same point of
   each cycle. `edge_input` is from the write to the consumer's cycle boundary that makes the
   sample its input: a real-time part takes its samples there, on its loop thread, so this
   adds the wait for that boundary (up to one period, by design: the latest sample at the
   next cycle). `lost` counts the edge's samples that never arrived (reliable QoS: 0);
   `superseded` those that arrived but were replaced by a newer one before the consumer's
   boundary (latest-sample semantics, not a loss).
2. Isolation: the `bench rt` graph at 1 kHz on the real clock, sized so its own compute takes
   about 40 % of the period here (the size is reported), beside a CPU-heavy perception module
   (pure Python, holding the GIL) at 30 Hz: first in one process (two containers), then with
   the graph in its own `execution` part and perception in another part. `overruns_*` count
   the 1 kHz container's overruns over the same number of `cycles`. With two CPUs or more
   (unless `--no-pin`) both phases pin the 1 kHz loop to the last CPU and perception to the
   others (in one process: the containers' threads; as parts: the whole processes), which the
   report says under `pinned`.
3. Floor: the graph's CPU time as a bare spin at 1 kHz, alone, with the execution part's
   scheduling and CPU: `overruns_floor` are what the machine causes by itself (wake-ups that
   come late, CPU taken by a hypervisor or by other real-time tasks), which no framework can
   avoid. On a shared or virtual machine this, not the framework, bounds `overruns_parts`.

Each phase runs in fresh processes (`python -m mcaframe.parts.bench ROLE ...`).
"""

from __future__ import annotations

import argparse
import json
import os
import secrets
import struct
import subprocess
import sys
import time

import numpy as np

from mcaframe import Group, Module
from mcaframe.parts.deployment import Deployment, Part

TARGET_SHARE = 0.4
PERIOD_S = 1e-3


class Stamper(Module):
    """Writes the monotonic clock (ns) and a sequence number: the edge's payload."""

    sensor_outputs = ("stamp_ns", "seq")

    def sense(self) -> None:
        self.so[1] += 1.0
        self.so[0] = float(time.monotonic_ns())


class Sink(Module):
    """Reads what crosses the boundary."""

    def __init__(self, name: str, inputs: tuple[str, ...]):
        super().__init__(name, sensor_inputs=inputs, sensor_outputs=("last",))

    def sense(self) -> None:
        self.so[0] = self.si[0]


class Perception(Module):
    """A CPU-heavy perception step in pure Python (it holds the GIL), `work` iterations."""

    sensor_outputs = ("target",)

    def __init__(self, name: str, work: int):
        super().__init__(name)
        self.work = int(work)

    def sense(self) -> None:
        x = 1
        for _ in range(self.work):
            x = (x * 1103515245 + 12345) & 0x7FFFFFFF
        self.so[0] = x & 0xFF


class Spin(Module):
    """Burns `cpu_ns` of its thread's CPU time a cycle: the graph's compute without the graph.
    A preempted thread's CPU clock stands still, so CPU taken from the loop makes it late."""

    sensor_outputs = ("spins",)

    def __init__(self, name: str, cpu_ns: int):
        super().__init__(name)
        self.cpu_ns = int(cpu_ns)

    def sense(self) -> None:
        end = time.thread_time_ns() + self.cpu_ns
        while time.thread_time_ns() < end:
            pass
        self.so[0] += 1.0


def latency_group() -> tuple[Group, Deployment]:
    root = Group("latency")
    stamper = root.add(Stamper("stamper"))
    sink = root.add(Sink("sink", ("stamp_ns",)))
    root.sensor_edge(stamper, sink, {"stamp_ns": "stamp_ns"})
    deployment = Deployment("latency", (Part("producer", modules=("stamper",), rate_hz=1000,
                                             realtime=True),
                                        Part("consumer", rest=True, rate_hz=1000,
                                             realtime=True)))
    return root, deployment


def isolation_group(size: int, work: int, *, one_process: bool) -> tuple[Group, Deployment]:
    from mcaframe.bench.rt import build_graph

    root = Group("isolation")
    graph = root.add(build_graph(size))
    perception = Perception("perception", work)
    root.add(perception, container="perception" if one_process else None)
    sink = root.add(Sink("sink", ("target",)))
    root.sensor_edge(perception, sink)
    deployment = Deployment("isolation", (
        Part("execution", modules=(graph.name, "sink"), rate_hz=1000, realtime=True),
        Part("perception", rest=True, rate_hz=30)))
    return root, deployment


def calibrate_size(target_s: float = TARGET_SHARE * PERIOD_S,
                   cpus: list[int] | None = None) -> tuple[int, float]:
    """Modules of the rt graph whose cycle takes about `target_s` here, and that time.

    Each sample is one cycle at the start of its own period, on the loop's CPU (``cpus``), as
    the 1 kHz run executes them: back-to-back cycles keep the graph hot in the caches and
    measure it up to 2x cheaper than the run then finds it, which sized the graph past the
    period on some runs."""
    from mcaframe.bench.rt import build_graph

    def cycle_s(n: int) -> float:
        plan = build_graph(n).compile()
        plan.start()
        for _ in range(50):
            plan.cycle()
        samples = []
        for _ in range(300):
            started = time.perf_counter_ns()
            plan.cycle()
            ended = time.perf_counter_ns()
            samples.append(ended - started)
            time.sleep(max(0.0, PERIOD_S - (ended - started) / 1e9))
        plan.stop()
        return float(np.median(samples)) / 1e9

    previous = os.sched_getaffinity(0)
    if cpus:
        os.sched_setaffinity(0, cpus)
    try:
        size, measured = 100, cycle_s(100)
        for _ in range(6):  # the machine's load moves: scale, measure again
            size = max(10, int(round(size * target_s / measured)))
            measured = cycle_s(size)
            if abs(measured - target_s) < 0.1 * target_s:
                break
    finally:
        os.sched_setaffinity(0, previous)
    return size, measured


def calibrate_work(ms: float) -> int:
    module = Perception("probe", 200_000)
    t0 = time.perf_counter()
    module.sense()
    per = (time.perf_counter() - t0) / 200_000
    return max(1, int(ms / 1e3 / per))


# -- roles (each in its own process) --------------------------------------------------------------
def _role(argv: list[str]) -> dict:
    parser = argparse.ArgumentParser(prog="python -m mcaframe.parts.bench")
    parser.add_argument("role", choices=("producer", "consumer", "one", "execution",
                                          "perception", "floor"))
    parser.add_argument("--prefix", required=True)
    parser.add_argument("--listen", action="append", default=[])
    parser.add_argument("--connect", action="append", default=[])
    parser.add_argument("--duration", type=float, required=True)
    parser.add_argument("--size", type=int, default=0)
    parser.add_argument("--work", type=int, default=0)
    parser.add_argument("--spin-ns", type=int, default=0)
    parser.add_argument("--loop-cpus", default="", help="comma-separated CPUs of the 1 kHz loop")
    parser.add_argument("--other-cpus", default="", help="comma-separated CPUs of the rest")
    args = parser.parse_args(argv)
    if args.role in ("producer", "consumer"):
        return _latency_role(args)
    if args.role == "floor":
        return _floor_role(args)
    return _isolation_role(args)


def _link(args):
    from mcaframe.parts.transport import LinkConfig

    return LinkConfig(args.prefix, listen=tuple(args.listen), connect=tuple(args.connect))


def _cpus(text: str) -> frozenset[int] | None:
    return frozenset(int(c) for c in text.split(",") if c) or None


def _executor(plan, rates, observers, duration, realtime: bool = True,
              cpus: dict[str, frozenset[int]] | None = None):
    """Run; the executor and its set-up lines (what the OS granted, the warnings)."""
    from mcaframe.executor import Executor, RealtimeConfig

    config = RealtimeConfig(cpus=cpus) if realtime else RealtimeConfig.off()
    lines: list[str] = []
    executor = Executor(plan, rates, "real", observers=observers, realtime=config,
                        print_table=False, log=lines.append)
    executor.run(duration=duration)
    return executor, [line for line in lines if line.startswith(("realtime:", "warning:"))]


def _latency_role(args) -> dict:
    from mcaframe.parts.runtime import LINK_PRIORITY, PartRuntime

    root, deployment = latency_group()
    plan = root.compile(deployment=deployment)
    raw_key = f"{args.prefix}/raw"
    edge_key = f"{args.prefix}/data/latency/stamper"
    edge: list[int] = []  # write -> arrival in this process
    edge_input: list[int] = []  # write -> the boundary that makes it the consumer's input
    raw: list[int] = []
    arrived: list[int] = []
    taken: list[int] = []

    def on_input(path: str, payload: bytes, taken_ns: int) -> None:
        stamp, seq = struct.unpack_from("<2d", payload, 4)
        edge_input.append(taken_ns - int(stamp))
        taken.append(int(seq))

    def on_arrival(key: str, payload: bytes, attachment: bytes) -> None:
        now = time.monotonic_ns()
        stamp, seq = struct.unpack_from("<2d", payload, 4)
        edge.append(now - int(stamp))
        arrived.append(int(seq))

    runtime = PartRuntime(plan, args.role, _link(args), lockstep=False,
                          on_sample=on_input if args.role == "consumer" else None,
                          link_priority=LINK_PRIORITY)

    class Raw:
        """The raw Zenoh put (producer) or callback (consumer), on the same session; the
        consumer also times the edge's arrival with a callback of its own."""

        def __init__(self) -> None:
            self.puts: list = []

        def on_start(self, executor) -> None:
            transport = runtime.transport
            assert transport is not None  # the runtime, an earlier observer, opened it
            if args.role == "producer":
                self.puts.append(transport.publisher(raw_key))
            else:
                transport.subscribe(raw_key, lambda key, payload, attachment: raw.append(
                    time.monotonic_ns() - struct.unpack("<q", payload)[0]))
                transport.subscribe(edge_key, on_arrival)

        def on_cycle(self, partition, t) -> None:
            for put in self.puts:
                put(struct.pack("<q", time.monotonic_ns()), b"")

    _executor(plan, 1000.0, [runtime, Raw()], args.duration)
    runtime.close()
    lost = (max(arrived) - min(arrived) + 1 - len(set(arrived))) if arrived else -1
    superseded = len(set(arrived) - set(taken)) if taken else -1
    return {"edge_ns": edge, "edge_input_ns": edge_input, "zenoh_ns": raw, "lost": lost,
            "superseded": superseded, "received": len(arrived)}


def _isolation_role(args) -> dict:
    from mcaframe.parts.runtime import LINK_PRIORITY, PartRuntime

    loop_cpus, other_cpus = _cpus(args.loop_cpus), _cpus(args.other_cpus)
    threads: dict[str, int] = {}
    root, deployment = isolation_group(args.size, args.work, one_process=args.role == "one")
    if args.role == "one":
        if other_cpus:  # the main thread and whatever it starts; the containers choose below
            os.sched_setaffinity(0, other_cpus)
        cpus = {"main": loop_cpus, "perception": other_cpus} if loop_cpus and other_cpus \
            else None
        plan = root.compile()
        executor, lines = _executor(plan, {"main": 1000.0, "perception": 30.0}, [],
                                    args.duration, cpus=cpus)
    else:
        execution = args.role == "execution"  # perception is no real-time part
        mine = loop_cpus if execution else other_cpus
        if mine:  # the whole process, before Zenoh starts its threads
            os.sched_setaffinity(0, mine)
        plan = root.compile(deployment=deployment)
        runtime = PartRuntime(plan, args.role, _link(args), lockstep=False,
                              link_priority=LINK_PRIORITY if execution else None)

        class Threads:
            """Once the link is up: the policies of this process's threads (Zenoh's)."""

            def on_start(self, executor) -> None:
                threads.update(_thread_policies())

            def on_cycle(self, partition, t) -> None:
                pass

        executor, lines = _executor(plan, 1000.0 if execution else 30.0,
                                    [runtime, Threads()], args.duration, realtime=execution)
        runtime.close()
    summary = executor.stats()["containers"]["main"]
    return {"cycles": summary["cycles"], "overruns": summary["overruns"],
            "modules": len(plan.partitions["main"].modules),
            "exec_p50_us": summary["exec"]["p50_us"], "exec_p99_us": summary["exec"]["p99_us"],
            "exec": summary["exec"], "latency": summary["latency"],
            "threads_at_start": threads, "realtime": lines}


def _floor_role(args) -> dict:
    """The graph's CPU time a cycle as a bare spin at 1 kHz, alone, set up as the execution
    part is: the overruns the machine itself causes (late wake-ups, CPU taken by the
    hypervisor or other real-time tasks), which no framework avoids."""
    loop_cpus = _cpus(args.loop_cpus)
    if loop_cpus:
        os.sched_setaffinity(0, loop_cpus)
    root = Group("floor")
    root.add(Spin("spin", args.spin_ns))
    plan = root.compile()
    executor, _ = _executor(plan, 1000.0, [], args.duration)
    summary = executor.stats()["containers"]["main"]
    return {"cycles": summary["cycles"], "overruns": summary["overruns"],
            "exec": summary["exec"], "latency": summary["latency"]}


def _thread_policies() -> dict[str, int]:
    """How many of this process's threads run under each policy (what the part obtained)."""
    names = {os.SCHED_OTHER: "other", os.SCHED_FIFO: "fifo", os.SCHED_RR: "rr"}
    counts: dict[str, int] = {}
    reset = getattr(os, "SCHED_RESET_ON_FORK", 0)
    for tid in os.listdir("/proc/self/task"):
        try:
            policy = os.sched_getscheduler(int(tid)) & ~reset
        except OSError:  # ended meanwhile
            continue
        key = names.get(policy, str(policy))
        counts[key] = counts.get(key, 0) + 1
    return counts


# -- the benchmark ------------------------------------------------------------------------------
def _spawn(role: str, args: list[str]) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "mcaframe.parts.bench", role, *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONUNBUFFERED="1"))


def _pair(roles: tuple[str, str], common: list[str], timeout_s: float) -> dict[str, dict]:
    from mcaframe.parts.launch import free_port

    port = free_port()
    prefix = f"mcaframe/bench-{secrets.token_hex(4)}"
    endpoint = f"tcp/127.0.0.1:{port}"
    processes = {roles[0]: _spawn(roles[0], ["--prefix", prefix, "--listen", endpoint,
                                             *common]),
                 roles[1]: _spawn(roles[1], ["--prefix", prefix, "--connect", endpoint,
                                             *common])}
    return _collect(processes, timeout_s)


def _collect(processes: dict[str, subprocess.Popen], timeout_s: float) -> dict[str, dict]:
    results = {}
    try:
        for role, process in processes.items():
            out, err = process.communicate(timeout=timeout_s)
            if process.returncode != 0:
                raise RuntimeError(f"bench role {role} failed ({process.returncode}): "
                                   f"{err.strip()[-2000:]}")
            results[role] = json.loads(out.strip().splitlines()[-1])
    finally:
        for process in processes.values():
            if process.poll() is None:
                process.kill()
                process.wait(5)
    return results


def _percentile_us(values: list[int], q: float) -> float:
    return round(float(np.percentile(np.asarray(values, dtype=float), q)) / 1e3, 1) \
        if values else float("nan")


def _pinning(wanted: bool) -> dict[str, list[int]] | None:
    """The 1 kHz loop on the last CPU this process may use, the rest on the others."""
    cpus = sorted(os.sched_getaffinity(0))
    if not wanted or len(cpus) < 2:
        return None
    return {"loop": cpus[-1:], "other": cpus[:-1]}


def run(args) -> int:
    timeout = args.duration * 3 + 60
    pinned = _pinning(not args.no_pin)
    size, cycle_s = calibrate_size(cpus=pinned["loop"] if pinned else None)
    work = calibrate_work(args.load_ms)
    pair = _pair(("producer", "consumer"), ["--duration", repr(args.duration)], timeout)
    consumer = pair["consumer"]
    isolation = ["--duration", repr(args.duration), "--size", str(size), "--work", str(work)]
    if pinned is not None:
        isolation += ["--loop-cpus", ",".join(map(str, pinned["loop"])),
                      "--other-cpus", ",".join(map(str, pinned["other"]))]
    one = _collect({"one": _spawn("one", ["--prefix", "unused", *isolation])}, timeout)["one"]
    parts = _pair(("execution", "perception"), isolation, timeout)
    execution = parts["execution"]
    floor = _collect({"floor": _spawn("floor", ["--prefix", "unused", *isolation, "--spin-ns",
                                                str(int(cycle_s * 1e9))])}, timeout)["floor"]
    report = {
        "edge_p50_us": _percentile_us(consumer["edge_ns"], 50),
        "edge_p99_us": _percentile_us(consumer["edge_ns"], 99),
        "zenoh_p50_us": _percentile_us(consumer["zenoh_ns"], 50),
        "zenoh_p99_us": _percentile_us(consumer["zenoh_ns"], 99),
        "edge_input_p50_us": _percentile_us(consumer["edge_input_ns"], 50),
        "edge_input_p99_us": _percentile_us(consumer["edge_input_ns"], 99),
        "lost": consumer["lost"],
        "superseded": consumer["superseded"],
        "edge_samples": consumer["received"],
        "modules": size,
        "graph_cycle_us": round(cycle_s * 1e6, 1),
        "graph_share_of_period": round(cycle_s / PERIOD_S, 3),
        "perception_load_ms": args.load_ms,
        "overruns_one_process": one["overruns"],
        "overruns_parts": execution["overruns"],
        "cycles": min(one["cycles"], execution["cycles"]),
        "cycles_one_process": one["cycles"],
        "cycles_parts": execution["cycles"],
        "overruns_floor": floor["overruns"],
        "cycles_floor": floor["cycles"],
        "exec_p99_us_one_process": one["exec_p99_us"],
        "exec_p99_us_parts": execution["exec_p99_us"],
        "pinned": pinned,
        "realtime_parts": execution["realtime"],
        "execution_threads_at_start": execution["threads_at_start"],
        "load_average": [round(x, 2) for x in os.getloadavg()],
    }
    report["overruns_parts_share"] = round(report["overruns_parts"] / max(1, report["cycles"]),
                                           5)
    report["edge_over_zenoh_p99"] = round(report["edge_p99_us"] / report["zenoh_p99_us"], 2)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(f"one cross-part edge at 1 kHz ({report['edge_samples']} samples): "
              f"edge p50 {report['edge_p50_us']} us, p99 {report['edge_p99_us']} us; raw Zenoh "
              f"p50 {report['zenoh_p50_us']} us, p99 {report['zenoh_p99_us']} us "
              f"(edge/zenoh p99 {report['edge_over_zenoh_p99']}); lost {report['lost']}")
        print(f"the edge into the consumer's input at its next boundary: p50 "
              f"{report['edge_input_p50_us']} us, p99 {report['edge_input_p99_us']} us; "
              f"superseded {report['superseded']}")
        where = (f"loop on CPU {pinned['loop']}, perception on {pinned['other']}"
                 if pinned else "not pinned")
        print(f"rt graph of {size} modules ({report['graph_cycle_us']} us a cycle, "
              f"{100 * report['graph_share_of_period']:.0f} % of 1 ms) beside {args.load_ms:g} "
              f"ms of perception at 30 Hz ({where}): overruns one process {one['overruns']} of "
              f"{one['cycles']}, as parts {execution['overruns']} of {execution['cycles']}; "
              f"a bare spin of the same CPU time (the machine's floor) {floor['overruns']} of "
              f"{floor['cycles']}; load average {report['load_average'][0]}")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("parts", help="cross-part edge latency vs raw Zenoh; "
                                   "overruns of a 1 kHz graph in one process and as a part",
                                   description=__doc__,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration", type=float, default=5.0,
                        help="seconds of each phase (default 5)")
    parser.add_argument("--load-ms", type=float, default=20.0,
                        help="perception CPU per 30 Hz cycle, ms (default 20)")
    parser.add_argument("--no-pin", action="store_true",
                        help="leave CPU affinity alone (default: the 1 kHz loop on the last "
                        "CPU, perception on the others)")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.set_defaults(func=run)


if __name__ == "__main__":
    print(json.dumps(_role(sys.argv[1:])))
