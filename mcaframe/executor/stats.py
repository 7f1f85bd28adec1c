"""Timing statistics per container and per module, cheap enough to keep inside the loop.

Per cycle the loop only writes integers into preallocated rings and a small vector; the
percentiles are computed when someone asks (`summary()`, `Executor.stats()`, the end table),
never inside the loop. Rings keep the most recent `capacity` samples for percentiles; counts
and maxima cover the whole run.

Memory stays flat from the first cycle: the rings are written through once when built (no page
faults inside the loop while they fill), and a summary sorts its copy in a scratch array of
full ring size kept for it. Temporary copies the size of the filled part would grow for the first
capacity/rate seconds (262 s at 1 kHz), and the allocator keeps its high-water mark resident:
with a recorder asking every second, RSS crept up by 16 KB/s for four minutes. One scratch
array, the size of the largest ring, serves all three rings of a container.

Per-module execution times come from `Partition.cycle_timed(ns_out)` on every k-th cycle only,
so timing every module costs nothing on the other cycles.

`ContainerStats.vector` is the published form: a float64 vector updated in place each cycle,
element names in `VECTOR_FIELDS`, so observers (the recorder) can log it like any module
vector.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import TYPE_CHECKING, TypeVar

import numpy as np

if TYPE_CHECKING:
    from mcaframe.partition import Partition

VECTOR_FIELDS = (
    "cycle",            # cycles executed before the one being observed (+1 once it ended)
    "t_intended",       # intended wake of the last cycle, s since run start
    "latency_us",       # wake-up latency of the last cycle (actual wake - intended)
    "latency_max_us",   # worst wake-up latency so far
    "exec_us",          # execution time of the last completed cycle (incl. observers)
    "overruns",         # cycles that ended after their deadline, so far
    "missed",           # slots dropped by the overrun policy, so far
    "rate_hz",          # achieved rate so far (executed cycles per second of run time)
)
V = {name: i for i, name in enumerate(VECTOR_FIELDS)}
T = TypeVar("T")
PERCENTILES = (50.0, 99.0, 99.9)


def percentiles(samples: np.ndarray, ps: tuple[float, ...], axis: int = 0, *,
                in_place: bool = False) -> np.ndarray:
    """numpy's default (linear) percentiles through one np.partition: several times cheaper
    than np.percentile, which matters because the caller may hold the GIL against a
    container while this runs. `in_place`: reorder `samples` itself instead of a copy."""
    n = samples.shape[axis]
    positions = [p / 100.0 * (n - 1) for p in ps]
    below = [int(np.floor(x)) for x in positions]
    above = [min(b + 1, n - 1) for b in below]
    kth = sorted(set(below + above))
    if in_place:
        samples.partition(kth, axis=axis)
        ordered = samples
    else:
        ordered = np.partition(samples, kth, axis=axis)
    # indexing, not np.take: take copies a non-contiguous array (a scratch slice) whole first
    pick: list[slice | list[int]] = [slice(None)] * samples.ndim
    pick[axis] = below
    low = ordered[tuple(pick)].astype(np.float64)
    pick[axis] = above
    high = ordered[tuple(pick)].astype(np.float64)
    fraction = np.array([x - b for x, b in zip(positions, below, strict=True)])
    if samples.ndim > 1 and axis == 0:
        fraction = fraction[:, None]
    return low + (high - low) * fraction


def _percentiles_us(samples_ns: np.ndarray) -> dict[str, float]:
    """From a scratch copy, which this reorders."""
    if samples_ns.size == 0:
        return {"p50_us": float("nan"), "p99_us": float("nan"), "p999_us": float("nan"),
                "max_us": float("nan")}
    p50, p99, p999 = percentiles(samples_ns, PERCENTILES, in_place=True) / 1000.0
    return {"p50_us": float(p50), "p99_us": float(p99), "p999_us": float(p999),
            "max_us": float(samples_ns.max()) / 1000.0}


class _Scratch:
    """One int64 work array shared by a container's rings: their summaries take turns (a
    recorder's writer thread and the end-of-run table may ask at the same time)."""

    def __init__(self, size: int):
        self.size = size
        self.lock = threading.Lock()
        self._flat: np.ndarray | None = None

    def array(self, shape: tuple[int, ...]) -> np.ndarray:
        """Call with `lock` held. Allocated on first use, written through (resident)."""
        if self._flat is None:
            self._flat = np.full(self.size, 0, dtype=np.int64)
        return self._flat[:int(np.prod(shape))].reshape(shape)


class _Ring:
    """Fixed-size int64 sample ring: no allocation and no page fault while running."""

    def __init__(self, capacity: int, width: int | None = None,
                 scratch: _Scratch | None = None):
        shape = (capacity,) if width is None else (capacity, width)
        self.data = np.full(shape, 0, dtype=np.int64)  # every page written: resident now
        self.capacity = capacity
        self.count = 0
        self._scratch = scratch if scratch is not None else _Scratch(self.data.size)

    def slot(self) -> int:
        i = self.count % self.capacity
        self.count += 1
        return i

    def valid(self) -> np.ndarray:
        return self.data[: min(self.count, self.capacity)]

    def reduce(self, function: Callable[[np.ndarray], T]) -> T:
        """`function(copy)` of the valid samples, the copy in a full-size scratch array kept
        for this (allocated once, reordered freely by `function`); callers on several threads
        (a recorder's writer, the end-of-run table) take turns. A ring of rows is handed over
        transposed, one contiguous row per column, so that numpy sorts each in place (along
        a strided axis it would allocate a buffer of the column's length)."""
        with self._scratch.lock:
            work = self._scratch.array(self.data.shape[::-1])
            n = min(self.count, self.capacity)
            if self.data.ndim == 1:
                copy = work[:n]
                np.copyto(copy, self.data[:n])
            else:
                copy = work[:, :n]
                np.copyto(copy, self.data[:n].T)
            return function(copy)


class ContainerStats:
    """Everything measured for one container; written only by that container's thread."""

    def __init__(self, name: str, rate_hz: float, module_paths: tuple[str, ...],
                 capacity: int = 1 << 18, module_sample_every: int = 10,
                 module_capacity: int = 1 << 14):
        self.name = name
        self.rate_hz = rate_hz
        self.module_paths = tuple(module_paths)
        self.module_sample_every = max(1, int(module_sample_every))
        width = max(1, len(self.module_paths))
        scratch = _Scratch(max(capacity, module_capacity * width))
        self.latency = _Ring(capacity, scratch=scratch)
        self.exec = _Ring(capacity, scratch=scratch)
        self.module_ns = _Ring(module_capacity, width, scratch=scratch)
        self.module_scratch = np.zeros(max(1, len(self.module_paths)), dtype=np.int64)
        self.module_max_ns = np.zeros(max(1, len(self.module_paths)), dtype=np.int64)
        self.cycles = 0
        self.overruns = 0
        self.overruns_sampled = 0
        self.missed = 0
        self.escalations = 0
        self.errors = 0
        self.latency_max_ns = 0
        self.first_wake_ns: int | None = None
        self.last_wake_ns: int | None = None
        self.t0_ns = 0
        self._wake_ns = 0
        self.wakes = 0
        self.vector = np.zeros(len(VECTOR_FIELDS), dtype=np.float64)

    def wants_module_sample(self) -> bool:
        """True on the cycles whose per-module times are sampled (every k-th, starting with 0)."""
        return self.cycles % self.module_sample_every == 0

    def record_modules(self, ns: np.ndarray) -> None:
        self.module_ns.data[self.module_ns.slot()] = ns
        np.maximum(self.module_max_ns, ns, out=self.module_max_ns)

    def scratch_for(self, partition: Partition) -> np.ndarray:
        """ns_out for cycle_timed: one int64 per module of the partition, in
        `partition.modules` order (the kernel's positions; fixed for a compiled plan)."""
        return self.module_scratch

    def record_wake(self, intended_ns: int, wake_ns: int) -> None:
        """Before the cycle: latency is known, so observers of this cycle already see it."""
        latency = wake_ns - intended_ns
        self.latency.data[self.latency.slot()] = latency
        if latency > self.latency_max_ns:
            self.latency_max_ns = latency
        if self.first_wake_ns is None:
            self.first_wake_ns = wake_ns
        self.last_wake_ns = wake_ns
        self._wake_ns = wake_ns
        self.wakes += 1
        v = self.vector
        v[0] = self.cycles
        v[1] = (intended_ns - self.t0_ns) / 1e9
        v[2] = latency / 1000.0
        v[3] = self.latency_max_ns / 1000.0
        v[7] = self.achieved_rate_hz()

    def record_end(self, end_ns: int, overrun: bool, missed: int, sampled: bool = False) -> None:
        """After the cycle and its observers (their time counts: they run in this thread).
        `sampled`: this cycle timed every module (slower); its overruns are also counted apart
        so the cost of measuring shows."""
        execution = end_ns - self._wake_ns
        if overrun and sampled:
            self.overruns_sampled += 1
        self.exec.data[self.exec.slot()] = execution
        self.cycles += 1
        self.overruns += overrun
        self.missed += missed
        v = self.vector
        v[0] = self.cycles
        v[4] = execution / 1000.0
        v[5] = self.overruns
        v[6] = self.missed

    def record_cycle(self, intended_ns: int, wake_ns: int, end_ns: int, overrun: bool,
                     missed: int) -> None:
        """Both halves at once (for callers that time a cycle from outside)."""
        self.record_wake(intended_ns, wake_ns)
        self.record_end(end_ns, overrun, missed)

    def achieved_rate_hz(self) -> float:
        """Executed cycles per second between the first and the last wake-up."""
        first, last = self.first_wake_ns, self.last_wake_ns
        if self.wakes < 2 or first is None or last is None or last == first:
            return float("nan")
        return (self.wakes - 1) * 1e9 / (last - first)

    def summary(self) -> dict:
        """Percentiles over the ring window, counts over the run (JSON-able)."""
        latency = self.latency.reduce(_percentiles_us)
        latency["max_us"] = self.latency_max_ns / 1000.0 if self.cycles else float("nan")
        execution = self.exec.reduce(_percentiles_us)
        return {
            "rate_hz": self.rate_hz,
            "achieved_rate_hz": self.achieved_rate_hz(),
            "cycles": self.cycles,
            "overruns": self.overruns,
            "overruns_on_sampled_cycles": self.overruns_sampled,
            "sampled_every": self.module_sample_every,
            "missed": self.missed,
            "escalations": self.escalations,
            "errors": self.errors,
            "latency": latency,
            "exec": execution,
        }

    def module_summary(self) -> dict[str, dict]:
        """Per module path: p50/p99/max execution time over the sampled cycles (us). A module
        stopped after a failure has no steps any more and contributes zeros from then on.

        One vectorised percentile over all modules: this runs on whatever thread asks (a
        recorder's writer thread, say) and holds the GIL against the containers meanwhile."""
        def p50_p99_us(per_module: np.ndarray) -> tuple[int, np.ndarray | None]:
            if not per_module.shape[1]:
                return 0, None
            return per_module.shape[1], percentiles(per_module, (50.0, 99.0), axis=1,
                                                    in_place=True) / 1000.0

        count, table = self.module_ns.reduce(p50_p99_us)
        result = {}
        for i, path in enumerate(self.module_paths):
            if table is None:
                stats: dict[str, float | int | str] = {
                    "p50_us": float("nan"), "p99_us": float("nan"), "max_us": float("nan")}
            else:
                stats = {"p50_us": float(table[i, 0]), "p99_us": float(table[i, 1]),
                         "max_us": float(self.module_max_ns[i]) / 1000.0}
            stats["container"] = self.name
            stats["samples"] = int(count)
            result[path] = stats
        return result


def shorten_middle(text: str, width: int) -> str:
    """`text` in at most `width` characters, cut in the middle: a module path keeps its top
    group and its module name, the two ends a reader looks for."""
    if len(text) <= width:
        return text
    keep = width - 1
    head = (keep + 1) // 2 - 1
    return f"{text[:head]}…{text[len(text) - (keep - head):]}"


def format_table(containers: dict[str, dict], modules: dict[str, dict],
                 top_modules: int = 10) -> str:
    """The end-of-run table: containers, then the slowest modules by p99."""
    lines = [
        f"{'container':<14}{'rate':>9}{'achieved':>10}{'cycles':>9}{'overruns':>9}"
        f"{'missed':>8}{'lat p50':>9}{'p99':>8}{'p99.9':>8}{'max':>9}  (us)",
    ]
    for name, s in containers.items():
        lat = s["latency"]
        lines.append(
            f"{shorten_middle(name, 13):<14}{s['rate_hz']:>9g}{s['achieved_rate_hz']:>10.2f}"
            f"{s['cycles']:>9}"
            f"{s['overruns']:>9}{s['missed']:>8}{lat['p50_us']:>9.1f}{lat['p99_us']:>8.1f}"
            f"{lat['p999_us']:>8.1f}{lat['max_us']:>9.1f}"
        )
    ranked = sorted(modules.items(), key=lambda kv: -np.nan_to_num(kv[1]["p99_us"], nan=-1.0))
    if ranked:
        lines.append(f"{'module (slowest by p99)':<44}{'p50':>9}{'p99':>9}{'max':>9}  (us)")
        for path, s in ranked[:top_modules]:
            lines.append(
                f"{shorten_middle(path, 43):<44}{s['p50_us']:>9.2f}{s['p99_us']:>9.2f}"
                f"{s['max_us']:>9.2f}")
        if len(ranked) > top_modules:
            lines.append(f"... {len(ranked) - top_modules} more modules in Executor.stats()")
    return "\n".join(lines)
