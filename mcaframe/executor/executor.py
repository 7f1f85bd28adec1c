"""The executor: runs a compiled plan's partitions as containers, each at its own rate.

Real time: one thread per partition, each on its own absolute grid, after the real-time set-up
(`realtime.py`). Simulated: one loop steps every container in global time order (ties in
declaration order of `plan.partitions`), as fast as possible and bit-for-bit repeatable.

Hand-over between containers is the kernel's (`mcaframe.handover.Handover`): a producer publishes
the elements other containers read at the end of each completed cycle, a consumer fetches them
at the start of its cycle, both under one lock per (producer, consumer) pair. The rule:
a consumer cycle sees the values of the producer's latest cycle that had *completed* when the
consumer cycle started, all elements from that same cycle (never a torn vector); zeros before
the producer's first cycle; a producer cycle that failed publishes nothing. Under the
simulated clock "completed before" means "started earlier in global time order, or at the same
instant and declared earlier": data moves at a cycle's start instant, virtual cost only moves
the container's own timeline.
"""

from __future__ import annotations

import math
import os
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from mcaframe.errors import LifecycleError, ModuleError
from mcaframe.executor.attach import attachments
from mcaframe.executor.clock import NS_PER_S, Clock, Grid, PacedSimClock, SimClock, make_clock
from mcaframe.executor.container import Container
from mcaframe.executor.errors import ExecutorError, OverrunEscalation, RunFailedError
from mcaframe.executor.monitor import TimingMonitor
from mcaframe.executor.observer import CycleObserver
from mcaframe.executor.overrun import Decision, OverrunPolicy, SkipToNextSlot
from mcaframe.executor.realtime import (
    ProcessSetup,
    RealtimeConfig,
    apply_thread_setup,
    summary_line,
    warnings_for,
)
from mcaframe.executor.shutdown import DEFAULT_GRACE_S, ShutdownSignals, signal_name
from mcaframe.executor.stats import VECTOR_FIELDS, ContainerStats, format_table

if TYPE_CHECKING:
    from mcaframe.finite_guard import HeldValue
    from mcaframe.log.output import LogOutput, OutputReport
    from mcaframe.log.record_options import RecordOptions
    from mcaframe.log.recorder import Recorder
    from mcaframe.partition import Partition
    from mcaframe.plan import Plan

SLEEP_CHUNK_NS = 50_000_000  # a sleeping container looks at stop requests at least this often
START_DELAY_NS = 5_000_000  # t0 lies this far after set-up, so every first wake-up is on time
JOIN_TIMEOUT_S = 5.0
SAMPLES_PER_S = 10  # per-module timing samples per second and container (default sampling)
OVERLOAD_FRACTION = 0.1  # a container whose cycles overran more often than this is reported


def _stderr_line(line: str) -> None:
    print(f"mcaframe: {line}", file=sys.stderr, flush=True)


@dataclass
class RunResult:
    """How a run ended.

    `exit_code`: 128 + signal when a signal interrupted the run (130 SIGINT, 143 SIGTERM, 129
    SIGHUP: the shell's convention); else 1 when it failed: any module failed (`errors`; with
    keep_going too, where the run went on without the failed group), an internal error ended
    it, an overrun escalation brought the robot to its safe state (`escalations`), or the
    finite guard held non-finite values from reaching a driver (`held`); else 0.
    `overloaded` lists the containers whose cycles overran more often than the executor's
    `overload_fraction`: reported, and failing only under an escalating policy.
    `recording`: how the executor's own recording (`Executor(record=...)`) ended, None without
    one; an incomplete log fails the run (data was lost).
    """

    reason: str
    signal: int | None = None
    failed: bool = False
    errors: list[ModuleError] = field(default_factory=list)
    escalations: list[str] = field(default_factory=list)
    overloaded: list[dict] = field(default_factory=list)
    held: list[dict] = field(default_factory=list)
    recording: OutputReport | None = None

    @property
    def interrupted(self) -> bool:
        """A signal ended the run before its own end."""
        return self.signal is not None

    @property
    def signal_name(self) -> str | None:
        return signal_name(self.signal) if self.signal is not None else None

    @property
    def exit_code(self) -> int:
        if self.signal is not None:
            return 128 + self.signal
        lost = self.recording is not None and not self.recording.complete
        return 1 if self.failed or self.held or lost else 0

    def failure_message(self) -> str:
        """Why the run is not a success, in one line ('' when it is)."""
        if self.signal is not None:
            return f"the run was interrupted by {self.signal_name} ({self.reason})"
        if self.errors:
            first = self.errors[0]
            when = f", t = {first.time:.6g} s" if first.time is not None else ""
            where = f" (raised at {first.location})" if first.location is not None else ""
            more = len(self.errors) - 1
            return (f"module '{first.path}' failed in {first.phase}() at cycle {first.cycle}"
                    f"{when}: {type(first.cause).__name__}: {first.cause}{where}"
                    + (f"; {more} more failure(s) in RunFailedError.result.errors"
                       if more else ""))
        if self.escalations:
            return f"overrun escalation: {self.escalations[0]}"
        if self.held:
            row = self.held[0]
            return (f"the finite guard held {row['count']} non-finite value(s) from "
                    f"'{row['module']}.ci.{row['element']}' (from {row['producer']}, first at "
                    f"cycle {row['first_cycle']})")
        if self.recording is not None and not self.recording.complete:
            return self.recording.error or "the log is incomplete"
        if self.failed:
            return f"the run failed: {self.reason}"
        return ""


class Executor:
    """Run `plan` with `rates` (Hz; one value for every partition or a dict per partition name).

    clock: "sim" (default), "real", or a Clock instance (e.g. RealClock(spin_margin_s=...),
      SimClock(cost_ns=...)).
    overrun: an OverrunPolicy for every container, or a dict partition name -> policy.
    realtime: RealtimeConfig for the real clock (default RealtimeConfig()); ignored by the
      simulated clock, which needs none.
    observers: objects with on_cycle(partition, t_intended) called after every cycle of every
      container (from that container's thread; t_intended in s since t0), close() at the end,
      and optionally on_start(executor) before the first cycle.
    log: where report lines go (default: stderr). Real-time threads never write themselves;
      the main thread forwards their lines, so a slow terminal cannot delay a cycle.
    phases: offset (s) of a container's grid from t0, e.g. {"coord": 0.0005}, or "auto": every
      container but the fastest starts half a fastest period late. Containers share the GIL:
      with aligned grids a slow container waking with the fast one delays it; phased, the slow
      work falls into the fast container's idle time. The same offsets apply under both
      clocks, so data flow stays identical between simulation and real time.
    module_sample_every: time every module on every k-th cycle (Partition.cycle_timed); the
      default k gives about 10 samples per second per container (1 kHz: every 100th cycle), as
      timing every step costs a few hundred ns per module.
    keep_going: what a module failure does. False (default): the failing cycle is finished
      without the failed module's top-level group, then the run stops (every stop hook runs).
      True: only that group stops (its stop hooks run at once), the others run on to the end.
      Either way the failure is reported and the run fails (exit code 1).
    shutdown_grace_s: after a second SIGINT/SIGTERM/SIGHUP the stop hooks get at most this
      long before the process exits hard (a third signal exits at once; see shutdown.py).
    overload_fraction: a container whose overrun cycles exceed this fraction of its cycles is
      reported at the end (`RunResult.overloaded`, a warning line).
    record: record the run to MCAP: a file name, or `mcaframe.log.RecordOptions(path,
      granularity=..., compression=..., overwrite=...)`. Checked here, opened when the run
      starts, finished when it ends; `self.recorder` is the Recorder, `RunResult.recording`
      says whether the log is complete.
    """

    def __init__(self, plan: Plan, rates: dict[str, float] | float, clock: str | Clock = "sim",
                 *, overrun: OverrunPolicy | dict[str, OverrunPolicy] | None = None,
                 realtime: RealtimeConfig | None = None,
                 observers: Iterable[CycleObserver] = (),
                 log: Callable[[str], None] | None = None, handle_signals: bool = True,
                 print_table: bool = True, stats_capacity: int = 1 << 18,
                 module_sample_every: int | None = None,
                 phases: dict[str, float] | str | None = None, keep_going: bool = False,
                 shutdown_grace_s: float = DEFAULT_GRACE_S,
                 overload_fraction: float = OVERLOAD_FRACTION,
                 record: RecordOptions | str | os.PathLike[str] | LogOutput | None = None
                 ) -> None:
        partitions = getattr(plan, "partitions", None)
        if not partitions:
            raise ExecutorError(f"{plan!r} has no partitions: pass a compiled Plan")
        self.plan = plan
        attached = attachments()  # what a command attached to the runs it starts (attach.py)
        for attachment in attached:
            if attachment.pace is not None and clock == "sim":
                clock = PacedSimClock(attachment.pace)
        self.clock = make_clock(clock)
        self.realtime = realtime if realtime is not None else (
            RealtimeConfig.off() if self.clock.simulated else RealtimeConfig())
        self.observers: list[CycleObserver] = list(observers)
        for attachment in attached:
            if attachment.make_observer is not None:
                observer = attachment.make_observer(plan, self.observers)
                if observer is not None:
                    self.observers.append(observer)
        self.log = log or _stderr_line
        self.handle_signals = handle_signals
        if not shutdown_grace_s > 0.0:
            raise ExecutorError(f"shutdown_grace_s must be > 0 s, got {shutdown_grace_s!r}")
        if not 0.0 <= overload_fraction <= 1.0:
            raise ExecutorError(f"overload_fraction must be in [0, 1], got {overload_fraction!r}")
        self.shutdown_grace_s = float(shutdown_grace_s)
        self.overload_fraction = float(overload_fraction)
        self.print_table = print_table
        self.keep_going = bool(keep_going)
        self._pending: deque[str] = deque()
        # the main thread sleeps on this (lines to print, a stop, a container ended) rather than
        # polling: each poll would take the GIL from a container, and a SCHED_OTHER main
        # thread preempted while holding the GIL stalls the real-time threads behind it
        self._attention = threading.Event()
        self._stop = threading.Event()
        self._ended: list[str] = []
        self._stop_reason: str | None = None
        self._failed = False
        self._signal: int | None = None
        self._escalations: list[str] = []
        self._escalation_stop = False
        self._safe_stop = False  # stop(safe_state=True): safe_state() hooks before the stop hooks
        self._safe_stated: set[str] = set()  # containers whose safe_state() hooks were called
        self._overloaded: list[dict] = []
        self._held: dict[tuple[str, str], dict] = {}
        self._held_lock = threading.Lock()
        self._ran = False
        self._running = False
        # wall clock (ns since the Unix epoch) at the run's t0; None under the simulated clock,
        # whose time is no instant of the wall clock (a recording then picks its own epoch)
        self.t0_unix_ns: int | None = None
        self._thread_failure: BaseException | None = None
        rate_of = self._rates(partitions, rates)
        policy_of = self._policies(partitions, overrun)
        phase_of = self._phases(rate_of, phases)
        self.containers: dict[str, Container] = {}
        for index, (name, partition) in enumerate(partitions.items()):
            grid = Grid(rate_of[name])
            partition.time.period = grid.period_ns / NS_PER_S
            every = module_sample_every or max(1, round(rate_of[name] / SAMPLES_PER_S))
            stats = ContainerStats(name, rate_of[name], tuple(m.path for m in partition.modules),
                                   capacity=stats_capacity, module_sample_every=every)
            self.containers[name] = Container(name, index, partition, grid, policy_of[name],
                                              stats, self.clock, self._emit)
            self.containers[name].phase_ns = phase_of[name]
            for module in partition.modules:
                if isinstance(module, TimingMonitor):
                    module.bind(stats.vector)
        self.recorder: Recorder | None = None
        self._record: tuple[RecordOptions, LogOutput] | None = None
        if record is not None:  # checked last: the file is created only when the run starts
            from mcaframe.log.record_options import RecordOptions

            options = RecordOptions.of(record)
            self._record = (options, options.output())

    # -- configuration -------------------------------------------------------------------------
    @staticmethod
    def _rates(partitions: Mapping[str, Partition],
               rates: dict[str, float] | float) -> dict[str, float]:
        if isinstance(rates, int | float):
            return dict.fromkeys(partitions, float(rates))
        unknown = sorted(set(rates) - set(partitions))
        missing = [name for name in partitions if name not in rates]
        if unknown or missing:
            raise ExecutorError(
                f"rates must name every container exactly: plan has {list(partitions)}"
                + (f", unknown {unknown}" if unknown else "")
                + (f", missing {missing}" if missing else "")
            )
        return {name: float(rates[name]) for name in partitions}

    @staticmethod
    def _phases(rate_of: dict[str, float], phases: dict[str, float] | str | None
                ) -> dict[str, int]:
        if phases is None:
            return dict.fromkeys(rate_of, 0)
        if phases == "auto":
            fastest = max(rate_of, key=lambda name: rate_of[name])
            half = int(NS_PER_S / rate_of[fastest] / 2)
            return {name: 0 if name == fastest else half for name in rate_of}
        if not isinstance(phases, dict):
            raise ExecutorError(f"phases must be None, 'auto' or a dict, got {phases!r}")
        unknown = sorted(set(phases) - set(rate_of))
        if unknown:
            raise ExecutorError(f"phases for unknown containers {unknown}; plan has "
                                f"{list(rate_of)}")
        result = {}
        for name, rate in rate_of.items():
            phase = float(phases.get(name, 0.0))
            if not 0.0 <= phase < 1.0 / rate:
                raise ExecutorError(f"phase of container '{name}' must be in [0, {1.0 / rate:g})"
                                    f" s (its period), got {phase:g}")
            result[name] = int(round(phase * NS_PER_S))
        return result

    @staticmethod
    def _policies(partitions: Mapping[str, Partition],
                  overrun: OverrunPolicy | dict[str, OverrunPolicy] | None
                  ) -> dict[str, OverrunPolicy]:
        if overrun is None or not isinstance(overrun, dict):
            policy = overrun or SkipToNextSlot()
            return dict.fromkeys(partitions, policy)
        unknown = sorted(set(overrun) - set(partitions))
        if unknown:
            raise ExecutorError(f"overrun policies for unknown containers {unknown}; plan has "
                                f"{list(partitions)}")
        return {name: overrun.get(name, SkipToNextSlot()) for name in partitions}

    # -- public --------------------------------------------------------------------------------
    stats_fields = VECTOR_FIELDS

    @property
    def running(self) -> bool:
        return self._running

    @property
    def stopping(self) -> bool:
        """A stop was asked for: the run ends at this cycle boundary (observers that tell other
        processes, such as part links, pass it on)."""
        return self._stop.is_set()

    @property
    def stop_reason(self) -> str | None:
        """Why the run stops (the first stop() call's reason), None while it runs on."""
        return self._stop_reason

    def stop(self, reason: str = "stop() called", *, safe_state: bool = False) -> None:
        """Ask every container to stop at its next cycle boundary (any thread, signal-safe).
        `safe_state=True` (an operator's stop) calls every group's and module's safe_state()
        hook once the containers have stopped, before the stop hooks."""
        if safe_state:
            self._safe_stop = True
        if self._stop_reason is None:
            self._stop_reason = reason
        self._stop.set()
        self._attention.set()

    def stats_vector(self, container: str) -> np.ndarray:
        """The container's live statistics vector (element names: `stats_fields`), updated in
        place every cycle; a TimingMonitor module in the plan publishes it as a port."""
        return self._container(container).stats.vector

    @property
    def stats_vectors(self) -> dict[str, np.ndarray]:
        return {name: c.stats.vector for name, c in self.containers.items()}

    def stats(self) -> dict:
        """Per container and per module timing statistics so far (JSON-able)."""
        modules: dict[str, dict] = {}
        for container in self.containers.values():
            modules.update(container.stats.module_summary())
        return {
            "clock": self.clock.describe(),
            "containers": {name: c.stats.summary() for name, c in self.containers.items()},
            "modules": modules,
        }

    def table(self) -> str:
        s = self.stats()
        return format_table(s["containers"], s["modules"])

    def run(self, duration: float | None = None, cycles: int | None = None, *,
            check: bool = False) -> RunResult:
        """Start the plan, run until `duration` s of clock time or `cycles` slots of the fastest
        container have passed (whichever first; neither: until stop() or a signal), then run
        the stop hooks, close the observers and print the statistics table.

        check: a run that did not succeed (exit code not 0: a module failed, an escalation, a
        held non-finite value, a lost recording, a signal) raises RunFailedError once it has
        stopped cleanly, naming the failed module, its phase, cycle and time, with the module's
        exception as `__cause__`. False (default, like `subprocess.run`): the RunResult says
        so (`exit_code`, `errors`) and the failure was reported on the log lines."""
        if self._ran:
            raise ExecutorError("an Executor runs once; make a new one for another run")
        if duration is not None and not (math.isfinite(duration) and duration > 0):
            raise ExecutorError(f"run(duration={duration!r}): give a finite number of seconds "
                                "> 0, or None to run until stop() or a signal")
        if cycles is not None and not (isinstance(cycles, int) and cycles > 0):
            raise ExecutorError(f"run(cycles={cycles!r}): give a whole number > 0, or None")
        self._ran = True
        if self._record is not None:
            options, output = self._record
            self.recorder = options.recorder(output, self.plan, {
                "clock": self.clock.describe(),
                "rates": {name: c.grid.rate_hz for name, c in self.containers.items()}})
            self.observers.append(self.recorder)
        process = ProcessSetup(self.realtime)
        self._running = True
        # the handlers stay installed through the stop hooks: a second signal bounds the wait
        guard = getattr(self.plan, "finite_guard", None)
        if guard is not None:
            guard.add_listener(self._on_held)
        with ShutdownSignals(self._on_signal, enabled=self.handle_signals,
                             grace_s=self.shutdown_grace_s):
            try:
                if not any(leaf.lifecycle == "running" for leaf in self.plan.leaves):
                    self._start_plan()
                for observer in self.observers:
                    if hasattr(observer, "on_start"):
                        observer.on_start(self)
                if self.clock.simulated:
                    self._run_simulated(duration, cycles)
                else:
                    self._run_real(duration, cycles, process)
            finally:
                self._running = False
                process.undo()
                if guard is not None:
                    guard.remove_listener(self._on_held)
                self._finish()
        if self._thread_failure is not None:
            raise self._thread_failure
        errors = [e for c in self.containers.values() for e in c.errors]
        result = RunResult(self._stop_reason or "end", self._signal, self._failed, errors,
                           list(self._escalations), list(self._overloaded),
                           [dict(row) for row in self._held.values()],
                           self.recorder.report() if self._record is not None
                           and self.recorder is not None else None)
        if check and result.exit_code != 0:
            failure = errors[0] if errors and result.signal is None else None
            error = RunFailedError(f"run of '{self.plan.root.path}' "
                                   f"{'ended' if failure is None else 'failed'}: "
                                   f"{result.failure_message()}; it stopped cleanly (stop "
                                   "hooks run, observers and log closed)", result, failure)
            raise error from (failure.cause if failure is not None else None)
        return result

    # -- shared ----------------------------------------------------------------------------
    def _container_of(self, error: ModuleError) -> Container:
        """The container of a failure the plan recorded (the plan names it on each)."""
        name = error.container
        assert name is not None, f"the plan recorded a failure without its container: {error}"
        return self.containers[name]

    def _container(self, name: str) -> Container:
        try:
            return self.containers[name]
        except KeyError:
            raise ExecutorError(
                f"no container '{name}' (containers: {', '.join(self.containers)})") from None

    def _emit(self, line: str) -> None:
        self._pending.append(line)
        self._attention.set()

    def _flush(self) -> None:
        while self._pending:
            self.log(self._pending.popleft())

    def _on_signal(self, signum: int) -> None:
        """The first signal: interrupts the run, unless it already ended or is stopping for
        another reason (then the stop hooks and the log just finish, and that reason stands)."""
        name = signal_name(signum)
        if self._running and self._stop_reason is None:
            self._signal = signum
            self.stop(f"interrupted by {name}")
        else:
            self._emit(f"{name} while the run was already ending "
                       f"({self._stop_reason or 'end'}): finishing the stop hooks and the log")

    def _on_held(self, event: HeldValue) -> None:
        """Finite guard listener (container threads): one row per guarded element."""
        key = (event.module, event.element)
        with self._held_lock:
            row = self._held.get(key)
            if row is not None:
                row["count"] += 1
                return
            self._held[key] = {
                "module": event.module, "element": event.element, "count": 1,
                "first_cycle": event.cycle, "first_time": event.time,
                "value": repr(event.value), "held": event.held, "producer": event.producer,
                "producer_module": event.producer_module}

    def _end_ns(self, t0_ns: int, duration: float | None, cycles: int | None) -> int | None:
        ends = []
        if duration is not None:
            ends.append(t0_ns + int(round(duration * NS_PER_S)))
        if cycles is not None:
            fastest = max(self.containers.values(), key=lambda c: c.grid.rate_hz)
            ends.append(fastest.grid.time(int(cycles)))  # the grid includes its phase
        return min(ends) if ends else None

    def _set_t0(self, t0_ns: int) -> None:
        for container in self.containers.values():
            container.grid.t0_ns = t0_ns + container.phase_ns
            container.run_t0_ns = t0_ns
            container.stats.t0_ns = t0_ns

    def _after_step(self, container: Container, decision: Decision, errors_before: int) -> None:
        """Module failures and escalations: reported, and acted on. An escalation calls the
        container's safe_state() hooks at once, in its own thread, and fails the run; "stop"
        then ends the run (the other containers' hooks are called once they have stopped)."""
        for error in container.errors[errors_before:]:
            self._report_module_error(container, error)
        if not decision.escalate:
            return
        container.stats.escalations += 1
        self._failed = True
        called = self._safe_state(container)
        self._safe_stated.add(container.name)
        line = (f"container '{container.name}': {container.policy.describe()} triggered at "
                f"cycle {container.partition.time.cycle}: safe_state() called on "
                f"{', '.join(called) or 'nothing'}")
        if decision.escalate == "stop":
            line += "; stopping the run"
            self._escalation_stop = True
            self.stop(str(OverrunEscalation(
                f"container '{container.name}': too many overruns ({container.policy.describe()})"
            )))
        else:
            line += "; the run goes on and ends as failed"
        self._escalations.append(line)
        container.report("error", line, list(self.observers), container.partition.time.now)

    def _report_module_error(self, container: Container, error: ModuleError) -> None:
        """Any module failure fails the run; keep_going only decides whether it goes on."""
        self._failed = True
        plan = self.plan
        try:
            unit = plan.unit_of(plan.find(error.path))
        except Exception:  # noqa: BLE001 - the report must not fail on an odd path
            unit = None
        if not self.keep_going:
            self._emit(f"error: container '{container.name}': {error}; stopping the run "
                       "(keep going without the failed group: --keep-going)")
            self.stop(f"module error: {error}")
            return
        if unit is None or unit is plan.root or self._every_unit_failed():
            self._emit(f"error: container '{container.name}': {error}; nothing left running: "
                       "stopping the run")
            self.stop(f"module error: {error}")
            return
        self._emit(f"error: container '{container.name}': {error}; '{unit.path}' stopped, the "
                   "other groups keep running (the run still fails)")

    def _every_unit_failed(self) -> bool:
        plan = self.plan
        return all(leaf.lifecycle in ("error", "stopped") for leaf in plan.leaves)

    def _safe_state(self, container: Container) -> list[str]:
        """safe_state() on the container's groups and modules, innermost first, failures
        reported but never stopping the others."""
        plan = self.plan
        targets = [node for node in plan.nodes
                   if plan.container_of[id(node)] == container.name and node is not plan.root
                   and node.lifecycle != "error"]
        called = []
        for node in reversed(targets):
            try:
                node.safe_state()
                called.append(node.path)
            except Exception as error:  # noqa: BLE001
                self._emit(f"error: safe_state() of '{node.path}' failed: "
                           f"{type(error).__name__}: {error}")
        return called

    def _start_plan(self) -> None:
        """Start hooks: a failing one is a module failure (its group is out, the run fails;
        without keep_going the run stops before its first cycle)."""
        before = len(self.plan.errors)
        try:
            self.plan.start()
        except LifecycleError:
            for error in self.plan.errors[before:]:
                container = self._container_of(error)
                container.errors.append(error)
                container.stats.errors += 1
                self._report_module_error(container, error)

    def _finish(self) -> None:
        """After an escalation to stop, the other containers' safe_state() hooks; then the stop
        hooks, the observers (the recorder closes its file), the table and the reports."""
        if self._escalation_stop or self._safe_stop:
            after = "error: after the escalation" if self._escalation_stop else \
                f"{self._stop_reason}"
            for container in self.containers.values():
                if container.name not in self._safe_stated:
                    called = self._safe_state(container)
                    self._safe_stated.add(container.name)
                    self._emit(f"{after}: safe_state() called on "
                               f"{', '.join(called) or 'nothing'} (container "
                               f"'{container.name}')")
        before = len(self.plan.errors)
        try:
            self.plan.stop()
        except LifecycleError:  # every stop hook ran; a failing one fails the run
            self._failed = True
            for error in self.plan.errors[before:]:
                self._container_of(error).errors.append(error)
                self._emit(f"error: {error}")
        except Exception as error:  # noqa: BLE001 - observers must still close
            self._emit(f"error: stop hooks failed: {type(error).__name__}: {error}")
        for observer in self.observers:
            close = getattr(observer, "close", None)
            if close is None:
                continue
            try:
                close()
            except Exception as error:  # noqa: BLE001
                self._emit(f"error: observer {type(observer).__name__}.close() failed: "
                           f"{type(error).__name__}: {error}")
        if self.print_table and any(c.stats.cycles for c in self.containers.values()):
            for line in self.table().splitlines():
                self._emit(line)
        self._report_overload()
        for row in self._held.values():
            self._emit(f"error: finite guard: '{row['module']}.ci.{row['element']}' held "
                       f"{row['count']} non-finite value(s), the first ({row['value']}) at cycle "
                       f"{row['first_cycle']} from {row['producer']}")
        self._flush()

    def _report_overload(self) -> None:
        """Containers that overran in more than `overload_fraction` of their cycles."""
        for container in self.containers.values():
            stats = container.stats
            if not stats.cycles or stats.overruns <= self.overload_fraction * stats.cycles:
                continue
            achieved = stats.achieved_rate_hz()
            fraction = stats.overruns / stats.cycles
            policy = container.policy.describe()
            self._overloaded.append({
                "container": container.name, "rate_hz": stats.rate_hz,
                "achieved_rate_hz": achieved, "cycles": stats.cycles,
                "overruns": stats.overruns, "missed": stats.missed,
                "overrun_fraction": fraction, "policy": policy})
            self._emit(
                f"warning: container '{container.name}' overloaded: {stats.overruns} of "
                f"{stats.cycles} cycles ended after their deadline "
                f"({100 * fraction:.0f} %), "
                f"{stats.missed} slots missed, "
                + (f"{achieved:.1f} Hz achieved of " if achieved == achieved else "")
                + f"{stats.rate_hz:g} Hz ({policy}; an escalating policy fails such "
                "a run)")

    # -- simulated ---------------------------------------------------------------------------
    def _run_simulated(self, duration: float | None, cycles: int | None) -> None:
        clock = self.clock
        assert isinstance(clock, SimClock)
        self._set_t0(0)
        for container in self.containers.values():
            clock.use(container.name, 0)
        end_ns = self._end_ns(0, duration, cycles)
        self._emit(f"simulated clock: {self._describe_containers()}")
        self._flush()
        active = list(self.containers.values())
        observers = {c.name: list(self.observers) for c in active}
        cost = clock.cost_ns
        while active and not self._stop.is_set():
            best: Container | None = None
            best_wake = 0
            for container in active:
                wake = max(container.intended_ns(), clock.timeline_ns(container.name))
                if best is None or wake < best_wake:
                    best, best_wake = container, wake
            assert best is not None  # `active` is not empty
            if end_ns is not None and best.intended_ns() >= end_ns:
                active.remove(best)
                continue
            clock.use(best.name)
            wake = clock.sleep_until(best.intended_ns())
            if cost is not None:
                clock.advance_ns(int(cost(best.name, best.stats.cycles)))
            errors_before = len(best.errors)
            decision = best.step(wake, observers[best.name])
            if decision.escalate or len(best.errors) != errors_before:
                self._after_step(best, decision, errors_before)
            if self._pending:
                self._flush()
        if self._stop_reason is None:
            self._stop_reason = "end"

    def _describe_containers(self) -> str:
        return ", ".join(
            f"{c.name} {c.grid.rate_hz:g} Hz"
            + (f" +{c.phase_ns / 1000:g} us" if c.phase_ns else "")
            + f" ({len(c.partition.modules)} modules, {c.policy.describe()})"
            for c in self.containers.values())

    # -- real time -----------------------------------------------------------------------------
    def _run_real(self, duration: float | None, cycles: int | None,
                  process: ProcessSetup) -> None:
        process.apply_before_start()
        ranked = sorted(self.containers.values(), key=lambda c: (-c.grid.rate_hz, c.index))
        rank_of = {c.name: r for r, c in enumerate(ranked)}
        ready = {name: threading.Event() for name in self.containers}
        thread_results: dict[str, list] = {}
        go = threading.Event()
        timing: dict[str, int | None] = {"end_ns": None}
        threads = []
        for container in self.containers.values():
            thread = threading.Thread(
                target=self._thread_main, name=f"mcaframe-{container.name}", daemon=True,
                args=(container, rank_of[container.name], ready[container.name], go,
                      thread_results, timing))
            threads.append(thread)
            thread.start()
        for name, event in ready.items():
            if not event.wait(10.0):
                self._emit(f"error: container '{name}' did not finish its set-up in 10 s")
        process.freeze_gc()
        ordered = {name: thread_results.get(name, []) for name in self.containers}
        for line in warnings_for(process.results, ordered):
            self._emit(line)
        self._emit(summary_line(process.results, ordered))
        self._emit(f"{self.clock.describe()}: {self._describe_containers()}")
        self._flush()
        try:
            self._observers_ready()
        except BaseException:  # interrupted while waiting: the containers end before a cycle
            self._stop.set()
            go.set()
            raise
        t0 = self.clock.now_ns() + START_DELAY_NS
        self.t0_unix_ns = time.time_ns() + (t0 - self.clock.now_ns())
        self._set_t0(t0)
        timing["end_ns"] = self._end_ns(t0, duration, cycles)
        go.set()
        try:
            while len(self._ended) < len(threads):
                self._attention.wait(1.0)
                self._attention.clear()
                self._flush()
                if self._stop.is_set():
                    break
        finally:
            self._stop.set()  # also when KeyboardInterrupt or anything else ends the wait
            deadline = time.monotonic() + JOIN_TIMEOUT_S
            for thread in threads:
                thread.join(max(0.0, deadline - time.monotonic()))
                if thread.is_alive():
                    self._emit(f"error: {thread.name} did not stop within {JOIN_TIMEOUT_S:g} s "
                               "(a module blocks); leaving it behind")
            self._flush()
        if self._stop_reason is None:
            self._stop_reason = "end"

    def _observers_ready(self) -> None:
        """Each observer's `on_ready` (a part waits here until every part is set up); one that
        fails is reported and stops the run at its first cycle boundary."""
        for observer in self.observers:
            if not hasattr(observer, "on_ready"):
                continue
            try:
                observer.on_ready(self)
            except Exception as error:  # noqa: BLE001 - reported, and the run stops
                name = type(observer).__name__
                self._emit(f"error: observer {name}.on_ready() failed: "
                           f"{type(error).__name__}: {error}")
                self._failed = True
                self.stop(f"observer {name} could not start: {error}")

    def _thread_main(self, container: Container, rank: int, ready: threading.Event,
                     go: threading.Event, results: dict, timing: dict) -> None:
        try:
            try:
                results[container.name] = apply_thread_setup(self.realtime, container.name,
                                                             rank)
            finally:
                ready.set()
            go.wait()
            self._real_loop(container, timing["end_ns"])
        except BaseException as error:  # noqa: BLE001 - handed to the main thread
            self._thread_failure = error
            self._failed = True
            self._emit(f"error: container '{container.name}' failed: "
                       f"{type(error).__name__}: {error}")
            self.stop(f"internal error in container '{container.name}'")
        finally:
            self._ended.append(container.name)  # list.append: atomic under the GIL
            self._attention.set()

    def _real_loop(self, container: Container, end_ns: int | None) -> None:
        clock = self.clock
        stop = self._stop
        observers = list(self.observers)
        errors = container.errors
        while not stop.is_set():
            intended = container.intended_ns()
            if end_ns is not None and intended >= end_ns:
                break
            now = clock.now_ns()
            while intended - now > SLEEP_CHUNK_NS:
                clock.sleep_until(now + SLEEP_CHUNK_NS)
                if stop.is_set():
                    return
                now = clock.now_ns()
            wake = clock.sleep_until(intended)
            if stop.is_set():
                break
            errors_before = len(errors)
            decision = container.step(wake, observers)
            if decision.escalate or len(errors) != errors_before:
                self._after_step(container, decision, errors_before)
