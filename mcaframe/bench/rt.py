"""`mcaframe bench rt`: wake-up latency of a real controller graph on the real-time clock,
side by side with cyclictest (the machine's floor: the same kind of loop in C).

Both run in the same invocation, at the same time, with the same priority, interval and
duration (SCHED_FIFO, mlockall), so the other load on a shared machine hits both alike; the
figure of merit is the p99 ratio executor / cyclictest. `--sequential` runs cyclictest after
the executor instead (each alone, twice the wall time).

The default graph is 100 modules: 10 arm groups of 10 modules each, 7 joints wide, a sense
chain (driver, filter, differentiator, limits, estimator, monitor) and a control chain
(trajectory, PD, saturation, scaling back into the driver), the shape of one ARMAR arm
controller. A graph of N modules keeps that shape (the last group possibly shorter).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

from mcaframe import Group, Module, Parameter
from mcaframe.errors import MCAFrameError

JOINTS = 7


def _names(prefix: str) -> list[str]:
    return [f"{prefix}{i}" for i in range(JOINTS)]


class SimDriver(Module):
    """Joint driver with a double-integrator plant: positions and velocities from torques."""

    def __init__(self, name):
        super().__init__(name, sensor_outputs=_names("q") + _names("dq"),
                         controller_inputs=_names("tau"))
        self.plant = np.zeros(2 * JOINTS)
        self.q = self.plant[:JOINTS]
        self.dq = self.plant[JOINTS:]
        self.scratch = np.zeros(JOINTS)

    def sense(self):
        np.copyto(self.so, self.plant)

    def control(self):  # semi-implicit Euler with the true dt of this cycle
        dt = self.time.dt
        np.multiply(self.ci, dt, out=self.scratch)
        self.dq += self.scratch
        np.multiply(self.dq, dt, out=self.scratch)
        self.q += self.scratch


class LowPass(Module):
    """First-order filter of the measured positions (encoder noise)."""

    alpha = Parameter(0.2, range=(0.0, 1.0), doc="weight of the new sample")

    def __init__(self, name, inputs, outputs):
        super().__init__(name, sensor_inputs=inputs, sensor_outputs=outputs)

    def sense(self):
        self.so += self.alpha * (self.si - self.so)


class Differentiator(Module):
    """Velocity estimate from filtered positions, with the true dt of the cycle."""

    def __init__(self, name):
        super().__init__(name, sensor_inputs=_names("qf"), sensor_outputs=_names("v"))
        self.previous = np.zeros(JOINTS)

    def sense(self):
        np.subtract(self.si, self.previous, out=self.so)
        self.so *= 1.0 / (self.time.dt or 1e-3)
        np.copyto(self.previous, self.si)


def _clip(values: np.ndarray, limit: float, out: np.ndarray) -> None:
    """np.clip's Python wrapper costs several us on 7 floats; two ufuncs cost a fraction."""
    np.minimum(values, limit, out=out)
    np.maximum(out, -limit, out=out)


class Clip(Module):
    """Clamps a vector to joint limits (sensor side) or torque limits (controller side)."""

    limit = Parameter(3.0, range=(0.0, 100.0), doc="symmetric bound")

    def __init__(self, name, vector, inputs, outputs):
        kinds = {"so": ("sensor_inputs", "sensor_outputs"),
                 "co": ("controller_inputs", "controller_outputs")}[vector]
        super().__init__(name, **{kinds[0]: inputs, kinds[1]: outputs})
        self.vector = vector

    def sense(self):
        if self.vector == "so":
            _clip(self.si, self.limit, self.so)

    def control(self):
        if self.vector == "co":
            _clip(self.ci, self.limit, self.co)


class Energy(Module):
    """Kinetic energy estimate (unit inertia): what a supervisor watches."""

    def __init__(self, name):
        super().__init__(name, sensor_inputs=_names("v"), sensor_outputs=["energy"])

    def sense(self):
        self.so[0] = 0.5 * np.dot(self.si, self.si)


class Monitor(Module):
    """Flags any joint beyond 90 % of its limit."""

    def __init__(self, name):
        super().__init__(name, sensor_inputs=_names("ql"), sensor_outputs=["near_limit"])
        self.magnitude = np.zeros(JOINTS)

    def sense(self):
        np.abs(self.si, out=self.magnitude)
        self.so[0] = self.magnitude.max() > 2.7


class Trajectory(Module):
    """Sinusoidal joint targets: the set-point generator of a motion primitive."""

    def __init__(self, name):
        super().__init__(name, controller_outputs=_names("qd"))
        self.phase = np.linspace(0.0, 1.0, JOINTS)

    def control(self):
        np.add(self.phase, self.time.now, out=self.co)
        np.sin(self.co, out=self.co)


class PD(Module):
    """Joint PD controller as one gain matrix: u = Kp (qd - q) - Kd v, for all joints at once."""

    kp = Parameter(20.0, range=(0.0, 1000.0), doc="stiffness")
    kd = Parameter(2.0, range=(0.0, 100.0), doc="damping")

    def __init__(self, name):
        super().__init__(name, controller_inputs=_names("qd") + _names("ql") + _names("v"),
                         controller_outputs=_names("u"))
        self.gains = np.zeros((JOINTS, 3 * JOINTS))
        self.parameters_changed("kp")

    def parameters_changed(self, name):
        eye = np.eye(JOINTS)
        self.gains = np.hstack([self.kp * eye, -self.kp * eye, -self.kd * eye])

    def control(self):
        np.dot(self.gains, self.ci, out=self.co)


class Scale(Module):
    """Motor constant: torque command to driver units."""

    def __init__(self, name, vector, inputs, outputs):
        kinds = {"so": ("sensor_inputs", "sensor_outputs"),
                 "co": ("controller_inputs", "controller_outputs")}[vector]
        super().__init__(name, **{kinds[0]: inputs, kinds[1]: outputs})
        self.vector = vector

    def sense(self):
        if self.vector == "so":
            np.multiply(self.si, 1.0, out=self.so)

    def control(self):
        if self.vector == "co":
            np.multiply(self.ci, 0.5, out=self.co)


def _arm(name: str, size: int) -> Group:
    """One arm group of `size` (<= 10) modules, wired as described in the module docstring."""
    arm = Group(name)
    drv = arm.add(SimDriver("driver"))
    parts: list[Module] = [drv]
    makers = [
        lambda: LowPass("filter", _names("q"), _names("qf")),
        lambda: Differentiator("velocity"),
        lambda: Clip("limits", "so", _names("qf"), _names("ql")),
        lambda: Energy("energy"),
        lambda: Monitor("monitor"),
        lambda: Trajectory("trajectory"),
        lambda: PD("pd"),
        lambda: Clip("saturation", "co", _names("u"), _names("us")),
        lambda: Scale("motor", "co", _names("us"), _names("tau")),
    ]
    for make in makers[: size - 1]:
        parts.append(arm.add(make()))
    have = {m.name: m for m in parts}

    def edge(kind, a, b, mapping=None):
        if a in have and b in have:
            getattr(arm, kind)(have[a], have[b], mapping)

    edge("sensor_edge", "driver", "filter", dict(zip(_names("q"), _names("q"), strict=True)))
    edge("sensor_edge", "filter", "velocity")
    edge("sensor_edge", "filter", "limits")
    edge("sensor_edge", "velocity", "energy")
    edge("sensor_edge", "limits", "monitor")
    edge("control_edge", "trajectory", "pd")
    if "pd" in have:
        for src in ("limits", "velocity"):
            if src in have:
                arm.cross_edge(have[src], "so", have["pd"], "ci")
    edge("control_edge", "pd", "saturation")
    edge("control_edge", "saturation", "motor")
    edge("control_edge", "motor", "driver")
    return arm


def build_graph(modules: int) -> Group:
    """A robot of ceil(modules / 10) arm groups, `modules` leaf modules in total."""
    if modules < 1:
        raise MCAFrameError(f"--modules must be >= 1, got {modules}")
    robot = Group("robot")
    for index in range(math.ceil(modules / 10)):
        robot.add(_arm(f"arm{index}", min(10, modules - 10 * index)))
    return robot


# -- cyclictest ---------------------------------------------------------------------------------
def _cyclictest_command(rate: float, duration: float, priority: int, json_path: str) -> list:
    interval_us = max(1, round(1e6 / rate))
    return ["cyclictest", "-m", "-q", "-t", "1", "-p", str(priority), "-i", str(interval_us),
            "-D", f"{max(1, round(duration))}", "-h", "100000", f"--json={json_path}"]


def _histogram_percentiles(histogram: dict[int, int], cycles: int, overflows: int) -> dict:
    """Nearest-rank percentiles (us) from cyclictest's 1-us histogram."""
    buckets = sorted(histogram.items())
    result = {}
    for key, p in (("p50_us", 50.0), ("p99_us", 99.0), ("p999_us", 99.9)):
        rank = math.ceil(p / 100 * cycles)
        seen = 0
        value = float("inf") if overflows else float("nan")
        for latency, count in buckets:
            seen += count
            if seen >= rank:
                value = float(latency)
                break
        result[key] = value
    return result


def _parse_cyclictest(json_path: str) -> dict:
    with open(json_path) as handle:
        data = json.load(handle)
    thread = data["thread"]["0"]
    histogram = {int(k): int(v) for k, v in thread["histogram"].items()}
    cycles = int(thread["cycles"])
    overflows = cycles - sum(histogram.values())
    result = _histogram_percentiles(histogram, cycles, overflows)
    result.update({"max_us": float(thread["max"]), "cycles": cycles, "overflows": overflows})
    return result


def _start_cyclictest(args, json_path: str) -> subprocess.Popen | None:
    if args.no_cyclictest or shutil.which("cyclictest") is None:
        return None
    return subprocess.Popen(_cyclictest_command(args.rate, args.duration, args.priority,
                                                json_path),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _finish_cyclictest(process: subprocess.Popen | None, json_path: str,
                       duration: float) -> tuple[dict | None, str | None]:
    if process is None:
        return None, None
    try:
        _, err = process.communicate(timeout=duration + 30)
    except subprocess.TimeoutExpired:
        process.kill()
        return None, "cyclictest did not finish"
    if process.returncode != 0 or not os.path.exists(json_path):
        return None, f"cyclictest failed (exit {process.returncode}): {err.strip()[-300:]}"
    return _parse_cyclictest(json_path), None


# -- the benchmark ------------------------------------------------------------------------------
def run(args) -> int:
    from mcaframe.executor import Executor, RealClock, RealtimeConfig

    robot = build_graph(args.modules)
    plan = robot.compile()
    cpus = frozenset(int(c) for c in args.cpus.split(",")) if args.cpus else None
    realtime = RealtimeConfig(priority=args.priority, cpus=cpus)
    clock = RealClock(spin_margin_s=args.spin_margin_us * 1e-6, sleep=args.sleep)
    lines: list[str] = []

    def log(line: str) -> None:  # warnings go to stderr also with --json (stdout stays JSON)
        lines.append(line)
        print(f"mcaframe: {line}", file=sys.stderr, flush=True)

    executor = Executor(plan, args.rate, clock, realtime=realtime, log=log,
                        print_table=not args.json, module_sample_every=args.sample_every)
    with tempfile.TemporaryDirectory(prefix="mcaframe-bench-rt-") as tmp:
        json_path = os.path.join(tmp, "cyclictest.json")
        cyclictest = None
        if not args.sequential:
            cyclictest = _start_cyclictest(args, json_path)
        result = executor.run(duration=args.duration)
        if args.sequential:
            cyclictest = _start_cyclictest(args, json_path)
        reference, problem = _finish_cyclictest(cyclictest, json_path, args.duration)
    stats = executor.stats()["containers"]["main"]
    latency = stats["latency"]
    report = {
        "rate": args.rate,
        "duration": args.duration,
        "modules": len(plan.leaves),
        "p50_us": round(latency["p50_us"], 2),
        "p99_us": round(latency["p99_us"], 2),
        "p999_us": round(latency["p999_us"], 2),
        "max_us": round(latency["max_us"], 2),
        "overruns": stats["overruns"],
        "missed": stats["missed"],
        "overruns_on_sampled_cycles": stats["overruns_on_sampled_cycles"],
        "sampled_every": stats["sampled_every"],
        "cycles": stats["cycles"],
        "exec_p50_us": round(stats["exec"]["p50_us"], 2),
        "exec_p99_us": round(stats["exec"]["p99_us"], 2),
        "priority": args.priority,
        "clock": clock.describe(),
        "mode": "sequential" if args.sequential else "concurrent",
        "realtime": next((line for line in lines if line.startswith("realtime:")), None),
    }
    if reference is not None:
        report.update({
            "cyclictest_p50_us": reference["p50_us"],
            "cyclictest_p99_us": reference["p99_us"],
            "cyclictest_p999_us": reference["p999_us"],
            "cyclictest_max_us": reference["max_us"],
            "cyclictest_cycles": reference["cycles"],
            "p99_ratio": round(latency["p99_us"] / reference["p99_us"], 3)
            if reference["p99_us"] else None,
        })
    elif problem:
        report["cyclictest_error"] = problem
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        _print_side_by_side(report)
    return 0 if result.exit_code == 0 else result.exit_code


def _print_side_by_side(report: dict) -> None:
    print(f"\nwake-up latency at {report['rate']:g} Hz for {report['duration']:g} s, "
          f"{report['modules']} modules, SCHED_FIFO {report['priority']} ({report['mode']}), "
          f"{report['clock']}")
    has_ref = "cyclictest_p99_us" in report
    print(f"{'':<12}{'executor':>12}" + (f"{'cyclictest':>12}{'ratio':>8}" if has_ref else ""))
    for key, title in (("p50_us", "p50 us"), ("p99_us", "p99 us"), ("p999_us", "p99.9 us"),
                       ("max_us", "max us")):
        row = f"{title:<12}{report[key]:>12.1f}"
        if has_ref:
            ref = report[f"cyclictest_{key}"]
            ratio = report[key] / ref if ref else float("nan")
            row += f"{ref:>12.1f}{ratio:>8.2f}"
        print(row)
    print(f"{'exec p50/p99':<12}{report['exec_p50_us']:>7.1f}/{report['exec_p99_us']:<6.1f}us "
          "(one cycle's work: modules, copies, hand-over)")
    print(f"{'cycles':<12}{report['cycles']:>12}"
          + (f"{report['cyclictest_cycles']:>12}" if has_ref else ""))
    share = 100.0 * report["overruns"] / max(1, report["cycles"])
    print(f"{'overruns':<12}{report['overruns']:>12} ({share:.3f} % of cycles, "
          f"{report['missed']} slots missed; {report['overruns_on_sampled_cycles']} on the "
          f"cycles timing every module, 1 in {report['sampled_every']})")
    if "cyclictest_error" in report:
        print(f"cyclictest: {report['cyclictest_error']}")
    elif not has_ref:
        print("cyclictest not run (not installed or --no-cyclictest): no floor to compare with")


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "rt", help="real-time wake-up latency of a 100-module graph vs cyclictest")
    parser.add_argument("--rate", type=float, default=1000.0, help="cycle rate in Hz")
    parser.add_argument("--duration", type=float, default=10.0, help="seconds")
    parser.add_argument("--modules", type=int, default=100, help="modules in the graph")
    parser.add_argument("--priority", type=int, default=80, help="SCHED_FIFO priority (both)")
    parser.add_argument("--cpus", default=None, help="CPU affinity of the executor, e.g. 1")
    parser.add_argument("--spin-margin-us", type=float, default=0.0,
                        help="wake this early and busy-wait to the deadline")
    parser.add_argument("--sleep", default="auto",
                        choices=("auto", "clock_nanosleep", "time.sleep"),
                        help="how the executor sleeps to the absolute deadline")
    parser.add_argument("--sample-every", type=int, default=None,
                        help="time every module on every k-th cycle (default: ~10 per second)")
    parser.add_argument("--sequential", action="store_true",
                        help="run cyclictest after the executor rather than at the same time")
    parser.add_argument("--no-cyclictest", action="store_true", help="skip the cyclictest run")
    parser.add_argument("--json", action="store_true",
                        help="print rate, duration, p50_us, p99_us, p999_us, max_us, overruns, "
                             "cycles, cyclictest_p99_us as JSON")
    parser.set_defaults(func=run)
