"""What every scenario shares: running a plan to a verdict, the firing log, the stop rule.

A scenario is a function `run(sim, record, duration, seed, quiet) -> dict`. It builds its world
and robot as one group, compiles it, and hands the plan to `run_scenario`, which runs it on the
simulated (lockstep, deterministic) or the real-time clock until the scenario's own `done`
predicate says the task is over (or the duration runs out), optionally recording everything to
MCAP, and collects the coordination nets' firings in order. The scenario then turns what its
monitors measured into the verdict: `scenario`, `success`, `interrupted` (the signal that
stopped the run early, else None), `metrics`, `firings`, `duration_s`, `reason` (empty on
success), `failures` (each module failure's path, phase, cycle, time, file and line; any
failure makes the verdict a FAILURE) — the keys `mcaframe run --scenario --json` prints.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from mcaframe.coordination import CoordinationModule
from mcaframe.executor import Executor, RunResult
from mcaframe.parts import Deployment, PartError
from mcaframe.parts.boundary import LocalBoundary
from mcaframe.parts.runtime import PartSpec
from mcaframe.parts.side_topics import side_observers
from mcaframe.progress import RunProgress

DEFAULT_RATE_HZ = 100.0


@dataclass
class Firing:
    """One transition firing as the scenario saw it."""

    t: float
    net: str
    transition: str
    event: str | None


@dataclass
class Outcome:
    """How a scenario run went, before the scenario judges it."""

    result: RunResult
    firings: list[Firing]
    duration_s: float
    wall_s: float
    finished: bool
    stop_reason: str
    record: str | None = None
    stats: dict = field(default_factory=dict)
    clock: str = "sim"
    part: dict | None = None  # the part's link report when this process ran one part

    @property
    def names(self) -> list[str]:
        return [f.transition for f in self.firings]


class _FiringLog:
    """Listener on each coordination module: keeps every firing for the verdict."""

    def __init__(self, nets: Sequence[CoordinationModule]):
        self.firings: list[Firing] = []
        for module in nets:
            module.add_listener(self._listener(module))

    def _listener(self, module: CoordinationModule):
        def on_firing(firing) -> None:
            t = module.time.now
            self.firings.append(Firing(t, module.path, firing.name, firing.event))

        return on_firing


class _StopWhen:
    """Executor observer: stops the run at the first cycle boundary where `done()` holds."""

    def __init__(self, done: Callable[[], bool | str], partition: str):
        self.done = done
        self.partition = partition
        self.executor = None
        self.t = 0.0
        self.finished = False
        self.reason = ""

    def on_start(self, executor) -> None:
        self.executor = executor

    def on_cycle(self, partition, t_intended: float) -> None:
        if partition.name != self.partition or self.finished:
            return
        self.t = t_intended + partition.time.period
        verdict = self.done()
        if verdict:
            self.finished = True
            self.reason = verdict if isinstance(verdict, str) else "scenario complete"
            self.executor.stop(self.reason)


def run_scenario(plan, *, nets: Sequence[CoordinationModule], done: Callable[[], bool | str],
                 duration: float, sim: bool = True, record: str | None = None,
                 rates: float | dict[str, float] = DEFAULT_RATE_HZ, quiet: bool = False,
                 config: dict | None = None, net_pnml: str | None = None,
                 partition: str | None = None,
                 before_run: Callable[[], None] | None = None,
                 part: PartSpec | None = None) -> Outcome:
    """Run `plan` until `done()` is true (a str return is the stop reason) or `duration`.

    `before_run` is called after the plan's start hooks (buses open) and before the first
    cycle: where a fault injector wraps a driver's bus. A plan compiled with a deployment runs
    its part boundaries as one-cycle delays in this process; with `part` this process runs
    only that part, linked to the others (lock-step on the simulated clock; mcaframe.parts)."""
    observers: list = []
    recorder = None
    runtime = None
    realtime = None
    if part is not None:
        runtime = part.runtime(plan, lockstep=sim)
        if record and not runtime.recording:
            raise PartError(f"part '{part.name}' does not record: the deployment's recording "
                            "part does")
        observers.append(runtime)  # before the recorder: it writes the other parts' values
        if not sim:  # on the real clock each part keeps its own rate and scheduling
            rates = part.rate_hz or rates
            realtime = part.realtime_config()
    elif plan.assignment is not None:
        observers.append(LocalBoundary(plan))
    if record:
        from mcaframe.log import Recorder

        if plan.assignment is not None:  # which part ran each module
            config = {**(config or {}),
                      **plan.assignment.log_config(leaf.path for leaf in plan.leaves)}
        # in a deployed run each module's side topics come from the part that runs it
        recorder = Recorder(record, plan, config=config, net_pnml=net_pnml,
                            side_topics=_none if runtime is not None else None)
        observers.append(recorder)
        if runtime is not None:
            runtime.log = recorder
    if runtime is not None:  # side topics to the recording part (mcaframe.parts.side_topics)
        at = observers.index(runtime) + 1
        observers[at:at] = side_observers(runtime, plan, recorder)
    firing_log = _FiringLog(nets)  # the recorder logs the firings itself
    stopper = _StopWhen(done, partition or next(iter(plan.partitions)))
    observers.insert(0, stopper)  # first: a part link passes this cycle's stop on
    # a line on stderr while it runs, on a terminal only (stdout and --json are untouched)
    observers.append(RunProgress(duration, desc=plan.root.path, status=lambda: _last_firing(
        firing_log.firings), partition=stopper.partition, limit=True))
    try:
        executor = Executor(plan, rates, "sim" if sim else "real", observers=observers,
                            print_table=not quiet, log=(lambda line: None) if quiet else None,
                            realtime=realtime)
        if before_run is not None:
            plan.start()
            before_run()
    except BaseException:
        if recorder is not None:
            recorder.discard()  # the run never started: no log, and nothing replaced
        raise
    started = time.perf_counter()
    result = executor.run(duration=duration)
    wall = time.perf_counter() - started
    return Outcome(result=result, firings=firing_log.firings,
                   duration_s=stopper.t, wall_s=wall, finished=stopper.finished,
                   stop_reason=result.reason, record=record, stats=executor.stats(),
                   clock="sim" if sim else "real",
                   part=runtime.report() if runtime is not None else None)



def _none(module) -> bool:
    return False


def _last_firing(firings: Sequence[Firing]) -> str:
    if not firings:
        return "no firing yet"
    return f"{len(firings)} firings, last {firings[-1].transition}"


def compile_group(root, *, deployment: Deployment | None = None):
    """Compile the scenario group (with a deployment, each edge between two of its parts is a
    one-cycle delay). What a scenario leaves undriven on purpose it declares
    (`open_inputs.py`), so the kernel's warning about unconnected inputs, which stays on,
    names only inputs nobody meant to leave open."""
    return root.compile(deployment=deployment)


def timing(outcome: Outcome) -> dict:
    """Cycles and period per container; on the real clock also execution times (p50, p99,
    max) and overruns."""
    result = {}
    for name, summary in outcome.stats.get("containers", {}).items():
        entry = {"cycles": summary["cycles"], "period_ms": round(1e3 / summary["rate_hz"], 6)}
        if outcome.clock == "real":  # the simulated clock measures no execution time
            entry["exec_p50_ms"] = round(summary["exec"]["p50_us"] / 1e3, 3)
            entry["exec_p99_ms"] = round(summary["exec"]["p99_us"] / 1e3, 3)
            entry["exec_max_ms"] = round(summary["exec"]["max_us"] / 1e3, 3)
            entry["overruns"] = summary["overruns"]
            entry["missed"] = summary["missed"]
        result[name] = entry
    return result


def verdict(scenario: str, outcome: Outcome, metrics: dict, failures: Sequence[str]) -> dict:
    """The scenario's result dict; `failures` are the unmet criteria, in words. A run a signal
    stopped before the task finished is neither a success nor a failure: `interrupted` names
    the signal (None otherwise) and the reason says so."""
    interrupted = outcome.result.signal_name if not outcome.finished else None
    if interrupted:
        reasons = [f"interrupted by {interrupted} after {outcome.duration_s:.2f} s, before the "
                   "task finished"]
    else:
        reasons = list(failures)
    if outcome.result.errors:
        reasons.append("module errors: " + "; ".join(str(e) for e in outcome.result.errors))
    if not outcome.finished and not reasons:
        reasons.append(f"the task did not finish within {outcome.duration_s:.1f} s")
    return {
        "scenario": scenario,
        "success": not reasons,
        "interrupted": interrupted,
        "metrics": {**metrics, "timing": timing(outcome)},
        "firings": outcome.names,
        "duration_s": round(outcome.duration_s, 4),
        "reason": "; ".join(reasons),
        "failures": [error.to_dict() for error in outcome.result.errors],
    }


def percentile(values: Sequence[float], q: float) -> float:
    """The q-th percentile (0..100) of the values, nan for none (no samples to judge)."""
    import numpy as np

    if len(values) == 0:
        return float("nan")
    return float(np.percentile(np.asarray(values, dtype=float), q))
