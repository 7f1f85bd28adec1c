"""A real child process for signal and shutdown tests: stdout and stderr are read line by line
on threads, so a test can wait for a line or a file while the child goes on. Every wait is
bounded and fails with the child's stderr; `kill_leftovers()` (called by conftest after each
test) ends any child a failing test left running."""

from __future__ import annotations

import subprocess
import threading
import time
from pathlib import Path

import pytest

_STARTED: list[subprocess.Popen] = []


class ChildProcess:
    def __init__(self, argv: list[str], **popen):
        self.process = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                        text=True, **popen)
        _STARTED.append(self.process)
        self.lines: list[str] = []  # stderr so far
        self.out: list[str] = []  # stdout so far
        self._readers = [threading.Thread(target=_read, args=(stream, into), daemon=True)
                         for stream, into in ((self.process.stderr, self.lines),
                                              (self.process.stdout, self.out))]
        for reader in self._readers:
            reader.start()

    def send(self, signum: int) -> None:
        self.process.send_signal(signum)

    def wait_for_line(self, text: str, limit_s: float = 30.0, *, stdout: bool = False) -> None:
        """Until a line containing ``text`` is on stderr (or stdout)."""
        lines = self.out if stdout else self.lines
        self._until(lambda: any(text in line for line in lines),
                    f"no {text!r} on {'stdout' if stdout else 'stderr'}", limit_s)

    def wait_for_file(self, path: Path, limit_s: float = 10.0) -> None:
        """Until the child (a hook of it) has written ``path``."""
        self._until(path.exists, f"{path.name} did not appear", limit_s)

    def finish(self, limit_s: float = 15.0) -> tuple[int, str, str]:
        """Exit code, stdout and stderr once the child has exited (killed after ``limit_s``)."""
        try:
            self.process.wait(timeout=limit_s)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
            pytest.fail(f"{self.process.args[1:3]} did not exit within {limit_s} s")
        for reader in self._readers:
            reader.join(5.0)
        return self.process.returncode, "".join(self.out), "".join(self.lines)

    def _until(self, condition, failure: str, limit_s: float) -> None:
        deadline = time.monotonic() + limit_s
        while not condition():
            assert self.process.poll() is None, "".join(self.lines)
            assert time.monotonic() < deadline, f"{failure} within {limit_s} s"
            time.sleep(0.01)


def _read(stream, into: list[str]) -> None:
    for line in stream:
        into.append(line)


def kill_leftovers() -> None:
    """Kill every child still running (a simulated run without a duration never ends)."""
    while _STARTED:
        process = _STARTED.pop()
        if process.poll() is None:
            process.kill()
            process.wait()
