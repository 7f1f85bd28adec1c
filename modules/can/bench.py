"""`mcaframe bench can`: one full CAN request/reply cycle of a 23-joint robot, virtual bus.

A cycle is what the driver does on hardware: its control pass sends 23 SETPOINTs and a
HEARTBEAT, the boards (8 simulated boards in their own real-time thread, as on a real bus)
answer each at once, and its sense pass takes the 23 STATEs. Measured from the first send to
the last reply accepted; the driver's own CPU time (its thread only) per joint; and, for a
ratio that survives noisy machines, the same frames as one single-frame round trip. The
in-thread `step` mode (boards advanced inside sense(), as under the simulated clock) is
reported alongside. Target: the full cycle's p99 below 1 ms.
"""

from __future__ import annotations

import gc
import json
import os
import statistics
import time

import can

from mcaframe.modules.can.faults import CanDriverError


def _percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(q * (len(ordered) - 1))))]


def _names(joints: int) -> list[str]:
    return [f"joint_{k:02d}" for k in range(joints)]


def _round_trip_us(cycles: int) -> float:
    """p50 of one frame out, one frame back, responder thread: the bus's own floor."""
    import threading

    from mcaframe.modules.can.frames import new_frame

    channel = "mcaframe-bench-roundtrip"
    pc = can.Bus(interface="virtual", channel=channel)
    echo = can.Bus(interface="virtual", channel=channel)
    stop = threading.Event()

    def respond() -> None:
        while not stop.is_set():
            message = echo.recv(0.05)
            if message is not None:
                echo.send(new_frame(message.arbitration_id + 1, message.data))

    thread = threading.Thread(target=respond, daemon=True)
    thread.start()
    samples = []
    try:
        for _ in range(cycles):
            start = time.perf_counter_ns()
            pc.send(new_frame(0x100, bytes(8)))
            pc.recv(1.0)
            samples.append((time.perf_counter_ns() - start) / 1e3)
            time.sleep(0.0005)
    finally:
        stop.set()
        thread.join()
        pc.shutdown()
        echo.shutdown()
    return statistics.median(samples)


def measure(joints: int = 23, cycles: int = 2000, board_timing: str = "thread",
            period: float = 0.001) -> dict:
    """Per-cycle wall time (µs) of send-all + receive-all and the driver's CPU µs per joint."""
    from mcaframe.modules.can import JointDriver, joint_layout

    driver = JointDriver("bench", joint_layout(_names(joints), 3), board_timing=board_timing,
                         reply_wait=0.005 if board_timing == "thread" else 0.0)
    driver.time.period = driver.time.dt = period
    gc.collect()  # before the boards' thread starts: a long pause would trip their watchdog
    driver.start()
    enable = driver.CI.enable
    wall_us: list[float] = []
    cpu_us: list[float] = []
    board_ns = [0]
    boards = driver.boards
    if board_timing == "step":
        advance = boards.advance

        def timed_advance(dt: float, host_stall: float = 0.0) -> None:  # not the driver's CPU
            start = time.thread_time_ns()
            advance(dt, host_stall)
            board_ns[0] += time.thread_time_ns() - start

        boards.advance = timed_advance
    board_us: list[float] = []
    try:
        driver.ci[enable] = 1.0
        for k in range(50):  # arm the boards, warm up caches
            driver.time.cycle = k
            driver.control()
            driver.sense()
        gc.freeze()
        next_cycle = time.perf_counter() + period
        for k in range(cycles):
            driver.time.cycle = 50 + k
            driver.time.now = (50 + k) * period
            for j in range(joints):
                driver.ci[j] = 0.2 * ((k // 200) % 2)
            delay = next_cycle - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            next_cycle += period
            board_ns[0] = 0
            wall0 = time.perf_counter_ns()
            cpu0 = time.thread_time_ns()
            driver.control()
            driver.sense()
            cpu = time.thread_time_ns() - cpu0 - board_ns[0]
            wall_us.append((time.perf_counter_ns() - wall0) / 1e3)
            cpu_us.append(cpu / 1e3)
            board_us.append(board_ns[0] / 1e3)
        fresh = sum(1 for j in range(joints) if driver.so[4 * joints + j] == 0.0)
        faults = driver.so[5 * joints]
    finally:
        gc.unfreeze()
        driver.stop()
    if fresh != joints or faults:
        raise CanDriverError(f"bench run unhealthy: {fresh}/{joints} joints fresh, fault={faults}: "
                           f"{[str(e) for e in driver.errors()][:3]}")
    result = {
        "joints": joints,
        "boards": len(driver.nodes),
        "p50_us": round(statistics.median(wall_us), 1),
        "p99_us": round(_percentile(wall_us, 0.99), 1),
        "cpu_us_per_joint": round(statistics.median(cpu_us) / joints, 2),
        "board_timing": board_timing,
        "cycles": cycles,
        "missing_replies": driver.counters.missing,
    }
    if board_timing == "step":
        result["board_cpu_us"] = round(statistics.median(board_us), 1)
    return result


def _realtime_on():
    """The set-up a deployed controller gets (SCHED_FIFO, mlockall, short GIL switch interval),
    tried before the boards' thread starts so it inherits the policy; refusals are reported."""
    from mcaframe.executor.realtime import (
        ProcessSetup,
        RealtimeConfig,
        apply_thread_setup,
        summary_line,
    )

    config = RealtimeConfig(priority=70, freeze_gc=False)
    process = ProcessSetup(config)
    process.apply_before_start()
    thread = apply_thread_setup(config, "bench", 0)
    return process, summary_line(process.results, {"bench": thread})


def _realtime_off(process) -> None:
    process.undo()
    try:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    except (OSError, AttributeError):
        pass


def run(args) -> int:
    process, realtime = _realtime_on() if args.realtime else (None, "realtime: off")
    try:
        threaded = measure(args.joints, args.cycles, "thread")
        step = measure(args.joints, max(200, args.cycles // 4), "step")
        single = _round_trip_us(max(200, args.cycles // 4))
    finally:
        if process is not None:
            _realtime_off(process)
    result = dict(threaded)
    result["target_p99_us"] = 1000.0
    result["meets_target"] = threaded["p99_us"] < 1000.0
    result["single_frame_round_trip_p50_us"] = round(single, 1)
    result["cycle_vs_single_round_trip"] = round(threaded["p50_us"] / single, 2)
    result["step_mode"] = {k: step[k] for k in ("p50_us", "p99_us", "cpu_us_per_joint",
                                                "board_cpu_us")}
    result["realtime"] = realtime
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"CAN request/reply cycle, {result['joints']} joints on 8 boards, virtual bus, "
          f"boards in their own thread ({result['cycles']} cycles at 1 kHz)")
    print(f"  {realtime}")
    print(f"  full cycle     p50 {result['p50_us']:8.1f} µs   p99 {result['p99_us']:8.1f} µs"
          f"   (target p99 < 1000 µs: {'met' if result['meets_target'] else 'NOT met'})")
    print(f"  driver CPU     {result['cpu_us_per_joint']:.2f} µs per joint")
    print(f"  one frame out and back p50 {single:.1f} µs; cycle / round trip = "
          f"{result['cycle_vs_single_round_trip']}")
    s = result["step_mode"]
    print(f"  step mode (boards inside the cycle): p50 {s['p50_us']} µs, p99 {s['p99_us']} µs, "
          f"driver {s['cpu_us_per_joint']} µs/joint, boards {s['board_cpu_us']} µs")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("can", help="CAN joint driver request/reply cycle")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--joints", type=int, default=23, help="joints on the bus (<= 32)")
    parser.add_argument("--cycles", type=int, default=2000, help="measured cycles")
    parser.add_argument("--no-realtime", dest="realtime", action="store_false",
                        help="skip SCHED_FIFO/mlockall (measure as an ordinary process)")
    parser.set_defaults(func=run)
