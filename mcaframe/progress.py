"""Progress lines on stderr for long work: replay's transport line, a run's clock, a task count.

All are tqdm bars on stderr with `disable=None`: shown only when stderr is a terminal, so a
pipe, a file, CI or a test's capture gets nothing, and stdout (where `--json` goes) is never
touched. `enabled=True/False` forces them on or off.

`TransportLine` is replay's status line in the manner of `ros2 bag play`: running or paused,
the log time, elapsed/total log seconds and the speed achieved against the one asked for.
`RunProgress` is an executor observer: its `on_cycle` only stores the latest cycle time (a
real-time container thread never writes to a terminal); a helper thread redraws the line a few
times a second, and the executor's own report lines are printed above it, not through it.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from typing import TYPE_CHECKING, Any, TypeVar

if TYPE_CHECKING:
    from mcaframe.executor import Executor
    from mcaframe.partition import Partition

T = TypeVar("T")
REFRESH_S = 0.2  # how often a line is redrawn at most
FALLBACK_COLUMNS, FALLBACK_ROWS = 100, 24
STATUS_WIDTH = 32  # characters of a run's status (a scenario's last firing)


def _shape() -> tuple[int, int]:
    """stderr's columns and rows; a fallback where it reports none (a pty nobody sized says
    0 x 0, and tqdm then draws nothing)."""
    try:
        size = os.get_terminal_size(sys.stderr.fileno())
        columns, rows = size.columns, size.lines
    except (AttributeError, OSError, ValueError):
        columns = rows = 0
    return (columns if columns > 0 else FALLBACK_COLUMNS, rows if rows > 0 else FALLBACK_ROWS)


def _bar(total: float | None, enabled: bool | None, **options: Any) -> Any:
    from tqdm import tqdm

    # no monitor thread: it wakes every 10 s for the interpreter lock, in a real-time process
    # too (its one job, a bar whose updates stopped, needs no thread here)
    tqdm.monitor_interval = 0
    columns, rows = _shape()
    return tqdm(total=total, disable=None if enabled is None else not enabled,
                file=sys.stderr, mininterval=REFRESH_S, ncols=columns, nrows=rows,
                leave=True, **options)


def counted(items: Iterable[T], *, total: int | None = None, desc: str = "",
            unit: str = "it", enabled: bool | None = None) -> Iterator[T]:
    """`items`, counted on a bar on stderr while they are consumed (the bar closes at the end)."""
    bar = _bar(total, enabled, desc=desc, unit=unit)
    try:
        for item in items:
            yield item
            bar.update(1)
    finally:
        bar.close()


class TaskBar:
    """A count of work units towards `total` (cycles measured, runs made) on stderr."""

    def __init__(self, total: float, *, desc: str, unit: str = "it",
                 enabled: bool | None = None):
        self._bar = _bar(total, enabled, desc=desc, unit=unit, unit_scale=True)

    def advance(self, n: float) -> None:
        self._bar.update(n)

    def close(self) -> None:
        self._bar.close()

    def __enter__(self) -> TaskBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def transport_text(*, paused: bool, log_s: float, elapsed_s: float, total_s: float,
                   speed: float, target_speed: float, ended: bool = False) -> str:
    """`[RUNNING] log 12.345 s  3.20/10.00 s  x1.00 (asked 1)`: replay's status, one line."""
    state = "ENDED  " if ended else "PAUSED " if paused else "RUNNING"
    asked = "max" if target_speed <= 0 else f"{target_speed:g}"
    return (f"[{state}] log {log_s:.3f} s  {elapsed_s:.2f}/{total_s:.2f} s  "
            f"x{speed:.2f} (asked {asked})")


class TransportLine:
    """Replay's transport line (see the module docstring); `update` as the log time moves."""

    def __init__(self, total_s: float, *, speed: float, start_s: float = 0.0,
                 enabled: bool | None = None):
        self.total_s = max(float(total_s), 0.0)
        self.target_speed = float(speed)
        self.start_s = float(start_s)
        self.paused = False
        self.ended = False
        self._log_s = self.start_s
        self._elapsed_s = 0.0
        self._running_wall = 0.0  # wall seconds spent running (pauses do not count)
        self._since = time.monotonic()
        self._last_draw = 0.0
        self._bar = _bar(max(self.total_s, 1e-9), enabled, unit="s",
                         bar_format="{desc} |{bar:20}| {percentage:3.0f}%",
                         desc=transport_text(paused=False, log_s=self.start_s, elapsed_s=0.0,
                                             total_s=self.total_s, speed=0.0,
                                             target_speed=self.target_speed))

    @property
    def shown(self) -> bool:
        return not self._bar.disable

    def _speed(self) -> float:
        wall = self._running_wall + (0.0 if self.paused else time.monotonic() - self._since)
        return self._elapsed_s / wall if wall > 0 else 0.0

    def text(self) -> str:
        return transport_text(paused=self.paused, log_s=self._log_s, elapsed_s=self._elapsed_s,
                              total_s=self.total_s, speed=self._speed(),
                              target_speed=self.target_speed, ended=self.ended)

    def _describe(self, force: bool = False) -> None:
        if self._bar.disable:
            return
        now = time.monotonic()
        if not force and now - self._last_draw < REFRESH_S:
            return
        self._last_draw = now
        self._bar.set_description_str(self.text(), refresh=False)
        self._bar.n = min(self._elapsed_s, self._bar.total)
        self._bar.refresh()

    def update(self, log_s: float) -> None:
        """The replay reached log time `log_s` (s)."""
        self._log_s = log_s
        self._elapsed_s = max(0.0, log_s - self.start_s)
        self._describe()

    def refresh(self) -> None:
        """Redraw (at most every REFRESH_S) without new log time: the speed goes on changing."""
        self._describe()

    def set_paused(self, paused: bool) -> None:
        if paused == self.paused:
            return
        now = time.monotonic()
        if paused:
            self._running_wall += now - self._since
        else:
            self._since = now
        self.paused = paused
        self._describe(force=True)

    def close(self) -> None:
        self.ended = True
        self._describe(force=True)
        self._bar.close()


class RunProgress:
    """Executor observer: the run's clock time (and `total_s` if known) on a stderr line.

    `status()` may add a few words (a scenario's phase); it is called by the drawing thread.
    """

    def __init__(self, total_s: float | None, *, desc: str = "run",
                 status: Callable[[], str] | None = None, enabled: bool | None = None,
                 partition: str | None = None, limit: bool = False):
        self.total_s = total_s
        self.limit = limit  # total_s is a time limit (a scenario ends when its task is done)
        self.status = status
        self.partition = partition
        self.t = 0.0
        self.desc = desc
        self._bar = _bar(total_s, enabled, desc=self._text(), unit="s",
                         bar_format="{desc} |{bar:20}|" if total_s else "{desc}")
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._executor: Executor | None = None
        self._log: Callable[[str], None] | None = None

    @property
    def shown(self) -> bool:
        return not self._bar.disable

    def on_start(self, executor: Executor) -> None:
        if self._bar.disable:
            return
        self._executor = executor
        self._log = executor.log
        executor.log = self._print_above  # report lines go above the bar, not through it
        self._thread = threading.Thread(target=self._draw_loop, name="mcaframe-progress",
                                        daemon=True)
        self._thread.start()

    def on_cycle(self, partition: Partition, t_intended: float) -> None:
        if self.partition is None or partition.name == self.partition:
            self.t = t_intended + partition.time.period

    def _print_above(self, line: str) -> None:
        assert self._log is not None
        with self._bar.external_write_mode(file=sys.stderr):
            self._log(line)

    def _text(self) -> str:
        """`fetch_and_place: 17.51/60.00 s  3 firings, last arrived`, the status padded to a
        fixed width so the bar after it stands still."""
        t = self.t if self.total_s is None else min(self.t, self.total_s)
        if self.total_s and self.limit:
            text = f"{self.desc}: {t:.2f} s (limit {self.total_s:g} s)"
        else:
            text = f"{self.desc}: {t:.2f}" + (f"/{self.total_s:.2f} s" if self.total_s else " s")
        if self.status is not None:
            try:
                status = self.status()
            except Exception:  # noqa: BLE001 - a status is decoration, never a failure
                status = ""
            text += f"  {status:<{STATUS_WIDTH}.{STATUS_WIDTH}}"
        return text

    def _draw(self) -> None:
        self._bar.n = self.t if self.total_s is None else min(self.t, self.total_s)
        self._bar.set_description_str(self._text(), refresh=False)
        self._bar.refresh()

    def _draw_loop(self) -> None:
        while not self._stop.wait(REFRESH_S):
            self._draw()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._draw()
        if self._executor is not None and self._log is not None:
            self._executor.log = self._log
        self._bar.close()
