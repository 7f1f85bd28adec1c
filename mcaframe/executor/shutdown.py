"""SIGINT, SIGTERM and SIGHUP during a run: every one of them stops the robot safely.

- First signal: the run stops at the next cycle boundary, the stop hooks run (a CAN driver
  sends DISABLE to its boards), the observers close (the recorder writes the log's summary),
  and the run reports itself interrupted with exit code 128 + signal (130 SIGINT, 143 SIGTERM,
  129 SIGHUP: the shell's convention, so a calling script sees the interruption too).
- Second signal: the stop hooks are still waited for, but for at most `grace_s` seconds
  (default 5 s): a hook that hangs (a dead bus, a blocked device) cannot keep the process
  alive. When the grace period runs out the process exits hard with 128 + the first signal,
  printing what the main thread was doing.
- Third signal: exits hard at once.
A hard exit says so on stderr: the stop hooks did not finish and the log may lack its summary
(the recorder's file is still readable up to its last chunk).

SIGHUP stays ignored when it was ignored when the run started (`nohup`). Handlers are only
installed when `run` is called on the main thread (Python delivers signals there only) and are
put back afterwards.

Before a run: `catch_early_signals()` (what `mcaframe part` calls first) remembers a SIGINT or
SIGTERM that comes while the process still sets up (imports, builds, opens its links): without
it one would be a traceback from inside an import, or, where the signal was ignored when the
process started (a background job), lost. The next run then takes it as its first signal at
once and stops before its first cycle.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import traceback
from collections.abc import Callable
from types import FrameType
from typing import Any, TypeAlias

SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
DEFAULT_GRACE_S = 5.0
SignalHandler: TypeAlias = Callable[[int, FrameType | None], Any] | int | None
"""What `signal.signal` takes and returns (SIG_DFL and SIG_IGN are ints)."""
_STACK_FRAMES = 4  # innermost frames of the main thread shown when the grace period expires


def signal_name(signum: int) -> str:
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


_early: list[int] = []  # signals catch_early_signals() took, for the next run


def catch_early_signals() -> None:
    """Remember SIGINT and SIGTERM from now until a run's own handlers take over (main thread
    only: Python delivers signals there)."""
    if threading.current_thread() is not threading.main_thread():
        return

    def remember(signum: int, frame: FrameType | None) -> None:
        if not _early:
            _say(f"{signal_name(signum)} while setting up: the run stops before its first "
                 "cycle")
        _early.append(signum)

    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, remember)


def _say(line: str) -> None:
    os.write(2, f"mcaframe: {line}\n".encode())  # async-signal-safe enough: no buffering


class ShutdownSignals:
    """Context manager: `on_first(signum)` on the first signal, a bounded wait on the second,
    a hard exit on the third (see the module docstring)."""

    def __init__(self, on_first: Callable[[int], None], enabled: bool = True,
                 grace_s: float = DEFAULT_GRACE_S):
        if not grace_s > 0.0:
            raise ValueError(f"grace_s must be > 0 s, got {grace_s!r}")
        self.on_first = on_first
        self.enabled = enabled and threading.current_thread() is threading.main_thread()
        self.grace_s = float(grace_s)
        self.received: int | None = None  # the first signal
        self.count = 0
        self._previous: dict[int, SignalHandler] = {}
        self._timer: threading.Timer | None = None
        self._main_ident = threading.main_thread().ident

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        self.count += 1
        name = signal_name(signum)
        if self.count == 1:
            self.received = signum
            _say(f"{name}: stopping at the next cycle boundary, then the stop hooks and the "
                 f"log (again: wait at most {self.grace_s:g} s for them; a third time: exit at "
                 "once)")
            self.on_first(signum)
        elif self.count == 2:
            _say(f"{name} again: waiting at most {self.grace_s:g} s for the stop hooks (again "
                 "to exit at once)")
            self._timer = threading.Timer(self.grace_s, self._grace_expired)
            self._timer.daemon = True
            self._timer.start()
        else:
            self._exit(f"{name} a third time: exiting now; the stop hooks did not finish and "
                       "the log may lack its summary")

    def _grace_expired(self) -> None:
        self._exit(f"the stop hooks did not finish within {self.grace_s:g} s of the second "
                   "signal: exiting now; the log may lack its summary"
                   + self._main_thread_position())

    def _main_thread_position(self) -> str:
        ident = self._main_ident
        frame = None if ident is None else sys._current_frames().get(ident)
        if frame is None:
            return ""
        lines = traceback.format_stack(frame)[-_STACK_FRAMES:]
        return "; the main thread was at:\n" + "".join(lines).rstrip()

    def _exit(self, message: str) -> None:
        _say(message)
        os._exit(128 + (self.received or signal.SIGINT))

    def __enter__(self) -> ShutdownSignals:
        if self.enabled:
            for signum in SIGNALS:
                if signum == signal.SIGHUP and signal.getsignal(signum) == signal.SIG_IGN:
                    continue  # nohup: the user asked to survive a hang-up
                self._previous[signum] = signal.signal(signum, self._handle)
            if _early:  # came while the process set up: the run's first signal, now
                early = _early[0]
                _early.clear()
                self._handle(early, None)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._timer is not None:
            self._timer.cancel()  # the stop hooks finished within the grace period
            self._timer = None
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()
