"""SIGINT/SIGTERM during a run: the first asks for a stop at the next cycle boundary (stop hooks
run, observers close, the recorder finishes its file); the second exits at once.

Handlers are only installed when `run` is called on the main thread (Python delivers signals
there only) and are put back afterwards.
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Callable

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class ShutdownSignals:
    """Context manager: `on_first(signum)` on the first signal, os._exit on the second."""

    def __init__(self, on_first: Callable[[int], None], enabled: bool = True):
        self.on_first = on_first
        self.enabled = enabled and threading.current_thread() is threading.main_thread()
        self.received: int | None = None
        self._previous: dict[int, object] = {}

    def _handle(self, signum, frame) -> None:
        if self.received is not None:
            os.write(2, f"mcaframe: second {signal.Signals(signum).name}: exiting now "
                        "(stop hooks skipped)\n".encode())
            os._exit(128 + signum)
        self.received = signum
        os.write(2, f"mcaframe: {signal.Signals(signum).name}: stopping at the next cycle "
                    "boundary (again to exit at once)\n".encode())
        self.on_first(signum)

    def __enter__(self) -> ShutdownSignals:
        if self.enabled:
            for signum in SIGNALS:
                self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()
