"""Real-time set-up: every step is tried, reported, and degrades with a warning when refused.

Like ros2_control_node: a controller that silently runs SCHED_OTHER with swappable memory
looks fine in the lab and jitters on the robot, so the outcome of each step is recorded and
one summary line says what was obtained. Nothing here raises when the OS says no.

Process-wide steps (once, on the thread that calls `Executor.run`): mlockall, the PM QoS
wake-up latency request, the interpreter switch interval, gc.freeze() + gc.disable() after
set-up, and a low SCHED_FIFO priority for that thread itself while the containers run. Per-thread
steps (inside each container thread, because Linux applies them per task): SCHED_FIFO, CPU
affinity, timer slack.

Why the calling thread gets a priority too: it wakes now and then (log lines, stop requests) and
takes the GIL. As SCHED_OTHER, other load can preempt it while it holds the GIL, and the 1 kHz
container waits behind it: priority inversion through the GIL. At a SCHED_FIFO priority below
every container's it still yields the CPU to them, but nothing else preempts it mid-hold.
Every SCHED_FIFO here carries SCHED_RESET_ON_FORK: a thread started from a real-time thread
(a library's worker, e.g. Zenoh's) starts as SCHED_OTHER instead of inheriting the priority.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import gc
import os
import sys
from dataclasses import dataclass, field

MCL_CURRENT = 1
MCL_FUTURE = 2
PR_SET_TIMERSLACK = 29


@dataclass(frozen=True)
class RealtimeConfig:
    """What to ask the OS for. Defaults suit a dedicated controller; `RealtimeConfig.off()`
    asks for nothing (tests, notebooks).

    priority: SCHED_FIFO priority of the fastest container; slower containers get one less per
      rank (rate-monotonic), unless `priorities` names them. None: stay SCHED_OTHER.
    cpus: CPU set for every container, or a dict container -> CPU set. None: leave as is.
    lock_memory: mlockall(MCL_CURRENT | MCL_FUTURE): no page faults to disk in the loop.
    freeze_gc: gc.freeze() after set-up and no automatic collection while running.
    timer_slack_ns: per-thread timer slack (Linux default 50 us); None: leave as is.
    switch_interval_s: sys.setswitchinterval while running; how long a slower container may hold
      the GIL against a faster one that woke up (default 5 ms would cost 1 kHz loops dearly).
    cpu_dma_latency_us: hold /dev/cpu_dma_latency at this value while running (PM QoS: keeps
      CPUs out of deep idle states whose exit latency shows up as wake-up latency; cyclictest
      does the same). None: leave power management alone.
    supervisor_priority: SCHED_FIFO priority of the thread that calls `Executor.run` while the
      containers run (it prints their lines and handles signals); keep it below every
      container's. None: leave it as it is.
    """

    priority: int | None = 80
    priorities: dict[str, int] = field(default_factory=dict)
    cpus: frozenset[int] | dict[str, frozenset[int]] | None = None
    lock_memory: bool = True
    freeze_gc: bool = True
    timer_slack_ns: int | None = 1
    switch_interval_s: float | None = 0.0002
    cpu_dma_latency_us: int | None = 0
    supervisor_priority: int | None = 1

    @classmethod
    def off(cls) -> RealtimeConfig:
        return cls(priority=None, cpus=None, lock_memory=False, freeze_gc=False,
                   timer_slack_ns=None, switch_interval_s=None, cpu_dma_latency_us=None,
                   supervisor_priority=None)

    def priority_for(self, name: str, rank: int) -> int | None:
        if name in self.priorities:
            return self.priorities[name]
        if self.priority is None:
            return None
        return max(1, self.priority - rank)

    def cpus_for(self, name: str) -> frozenset[int] | None:
        if isinstance(self.cpus, dict):
            cpus = self.cpus.get(name)
        else:
            cpus = self.cpus
        return frozenset(cpus) if cpus is not None else None


@dataclass
class StepResult:
    """One set-up step: what was asked, whether it worked, and the short text for the summary."""

    step: str
    ok: bool
    detail: str


def _libc() -> ctypes.CDLL:
    return ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)


def _set_fifo(priority: int) -> None:
    """SCHED_FIFO for the calling thread; threads it starts begin as SCHED_OTHER."""
    policy = os.SCHED_FIFO | getattr(os, "SCHED_RESET_ON_FORK", 0)
    os.sched_setscheduler(0, policy, os.sched_param(priority))


def _os_error_text(err: int | None) -> str:
    if err is None:  # an OSError raised without an errno
        return "unknown error"
    return f"{os.strerror(err)} (errno {err})"


class ProcessSetup:
    """Process-wide steps; `undo()` puts the interpreter back as it was (tests run many)."""

    def __init__(self, config: RealtimeConfig):
        self.config = config
        self.results: list[StepResult] = []
        self._locked = False
        self._gc_was_enabled = gc.isenabled()
        self._gc_frozen = False
        self._old_switch = sys.getswitchinterval()
        self._switch_changed = False
        self._dma_fd: int | None = None
        self._old_policy: tuple[int, int] | None = None

    def apply_before_start(self) -> None:
        config = self.config
        if config.lock_memory:
            self.results.append(self._mlockall())
        if config.cpu_dma_latency_us is not None:
            self.results.append(self._cpu_dma_latency(config.cpu_dma_latency_us))
        if config.switch_interval_s is not None:
            sys.setswitchinterval(config.switch_interval_s)
            self._switch_changed = True
            self.results.append(StepResult(
                "switch interval", True, f"GIL switch {config.switch_interval_s * 1e6:g} us"))
        if config.supervisor_priority is not None:
            self.results.append(self._supervisor(config.supervisor_priority))

    def _supervisor(self, priority: int) -> StepResult:
        try:
            old = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)
            _set_fifo(priority)
        except (OSError, AttributeError, ValueError) as error:
            text = _os_error_text(error.errno) if isinstance(error, OSError) else str(error)
            return StepResult("supervisor", False,
                              f"supervisor SCHED_FIFO {priority} refused: {text}")
        self._old_policy = old
        return StepResult("supervisor", True, f"supervisor FIFO {priority}")

    def _mlockall(self) -> StepResult:
        try:
            libc = _libc()
            if libc.mlockall(MCL_CURRENT | MCL_FUTURE) != 0:
                err = ctypes.get_errno()
                return StepResult("mlockall", False, f"mlockall refused: {_os_error_text(err)}")
        except (OSError, AttributeError) as error:
            return StepResult("mlockall", False, f"mlockall unavailable: {error}")
        self._locked = True
        return StepResult("mlockall", True, "memory locked")

    def _cpu_dma_latency(self, microseconds: int) -> StepResult:
        """The request holds only while the file stays open (kernel PM QoS semantics)."""
        try:
            fd = os.open("/dev/cpu_dma_latency", os.O_WRONLY)
        except OSError as error:
            return StepResult("cpu_dma_latency", False,
                              f"cpu_dma_latency refused: {_os_error_text(error.errno)}")
        try:
            os.write(fd, int(microseconds).to_bytes(4, sys.byteorder, signed=True))
        except OSError as error:
            os.close(fd)
            return StepResult("cpu_dma_latency", False,
                              f"cpu_dma_latency refused: {_os_error_text(error.errno)}")
        self._dma_fd = fd
        return StepResult("cpu_dma_latency", True, f"cpu_dma_latency {microseconds} us")

    def freeze_gc(self) -> None:
        """After all set-up allocations: move every object out of the collector's reach."""
        if not self.config.freeze_gc:
            return
        gc.collect()
        gc.freeze()
        gc.disable()
        self._gc_frozen = True
        self.results.append(StepResult(
            "gc", True, f"gc frozen ({gc.get_freeze_count()} objects), off in loop"))

    def undo(self) -> None:
        if self._gc_frozen:
            gc.unfreeze()
            if self._gc_was_enabled:
                gc.enable()
            self._gc_frozen = False
        if self._dma_fd is not None:
            os.close(self._dma_fd)
            self._dma_fd = None
        if self._old_policy is not None:
            policy, priority = self._old_policy
            keep = getattr(os, "SCHED_RESET_ON_FORK", 0)  # only CAP_SYS_NICE may clear it
            for flags in (0, keep):
                try:
                    os.sched_setscheduler(0, policy | flags, os.sched_param(priority))
                    break
                except OSError:
                    continue
            self._old_policy = None
        if self._switch_changed:
            sys.setswitchinterval(self._old_switch)
            self._switch_changed = False
        if self._locked:
            try:
                _libc().munlockall()
            except (OSError, AttributeError):
                pass
            self._locked = False


def apply_thread_setup(config: RealtimeConfig, name: str, rank: int) -> list[StepResult]:
    """Per-thread steps, called by the container thread itself before its first cycle."""
    results: list[StepResult] = []
    priority = config.priority_for(name, rank)
    if priority is not None:
        try:
            _set_fifo(priority)
            results.append(StepResult("SCHED_FIFO", True, f"FIFO {priority}"))
        except (OSError, AttributeError, ValueError) as error:
            text = _os_error_text(error.errno) if isinstance(error, OSError) else str(error)
            results.append(StepResult(
                "SCHED_FIFO", False, f"SCHED_FIFO {priority} refused: {text}; SCHED_OTHER"))
    cpus = config.cpus_for(name)
    if cpus is not None:
        try:
            os.sched_setaffinity(0, cpus)
            results.append(StepResult("affinity", True, f"cpus {sorted(cpus)}"))
        except (OSError, AttributeError, ValueError) as error:
            results.append(StepResult(
                "affinity", False, f"affinity {sorted(cpus)} refused: {error}; any cpu"))
    if config.timer_slack_ns is not None:
        try:
            if _libc().prctl(PR_SET_TIMERSLACK, ctypes.c_ulong(config.timer_slack_ns), 0, 0, 0):
                err = ctypes.get_errno()
                results.append(StepResult(
                    "timer slack", False, f"timer slack refused: {_os_error_text(err)}"))
            else:
                results.append(StepResult(
                    "timer slack", True, f"slack {config.timer_slack_ns} ns"))
        except (OSError, AttributeError) as error:
            results.append(StepResult("timer slack", False, f"timer slack unavailable: {error}"))
    return results


def summary_line(process: list[StepResult], threads: dict[str, list[StepResult]]) -> str:
    """The one line printed at start: what each container and the process obtained."""
    parts = []
    for name, results in threads.items():
        got = ", ".join(r.detail if r.ok else f"NO {r.step}" for r in results) or "defaults"
        parts.append(f"{name}: {got}")
    for r in process:
        parts.append(r.detail if r.ok else f"NO {r.step}")
    return "realtime: " + "; ".join(parts)


def warnings_for(process: list[StepResult], threads: dict[str, list[StepResult]]) -> list[str]:
    """One warning per refused step, with the reason and what happens instead."""
    lines = [f"warning: {r.detail}" for r in process if not r.ok]
    for name, results in threads.items():
        lines.extend(f"warning: container '{name}': {r.detail}" for r in results if not r.ok)
    return lines
