"""`dot` run by a helper process that a control process starts before its loop.

Starting a child process from a thread of a real-time process stalls its loop: CPython holds
the interpreter lock from fork until the child has exec'd, and a child of an ordinary thread
waits behind every real-time process on the machine for its share of a CPU (a parts run with
structure images lost 150 ms of its coordination loop that way, and its drivers' channels
went stale). So `DotHelper` starts one small helper (this file run by path under `python -I`:
the standard library only, no mcaframe import) while the process is still setting up; the
worker that draws a structure image then only writes the DOT text to a pipe and reads the image
back, both waits without the lock. The helper runs `dot` for each request.

Protocol over the helper's stdin/stdout: a request is `>HI` (format length, source length), the
format, the UTF-8 source; a reply is `>BI` (status, length) and the data: the rendered bytes
(status 0), `dot`'s error message (1), or why `dot` could not be started (2).
"""

from __future__ import annotations

import struct
import subprocess
import sys
import threading
from pathlib import Path
from typing import IO

_REQUEST = struct.Struct(">HI")
_REPLY = struct.Struct(">BI")
OK, DOT_FAILED, NOT_STARTED = 0, 1, 2


class DotHelper:
    """A running helper; `render(source, fmt)` is `run_dot` through it (same errors)."""

    def __init__(self, dot: str):
        self._process = subprocess.Popen(
            [sys.executable, "-I", str(Path(__file__)), dot], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
            start_new_session=True)  # a Ctrl-C of the run is not for it: it ends at EOF
        self._lock = threading.Lock()

    def render(self, source: str, fmt: str) -> bytes:
        from mcaframe.render.errors import DotFailedError, DotNotFoundError, RenderError

        data, kind = source.encode("utf-8"), fmt.encode()
        with self._lock:
            stdin, stdout = self._process.stdin, self._process.stdout
            assert stdin is not None and stdout is not None
            try:
                stdin.write(_REQUEST.pack(len(kind), len(data)) + kind + data)
                stdin.flush()
                status, length = _REPLY.unpack(_read(stdout, _REPLY.size))
                reply = _read(stdout, length)
            except (OSError, EOFError) as error:
                raise RenderError(f"the dot helper process ended: {error}") from None
        if status == OK:
            return reply
        if status == NOT_STARTED:
            raise DotNotFoundError()
        raise DotFailedError(f"dot -T{fmt} failed {reply.decode('utf-8', 'replace')}")

    def close(self) -> None:
        """End the helper (at its end of input) and wait for it."""
        if self._process.stdin is not None:
            try:
                self._process.stdin.close()
            except OSError:
                pass
        try:
            self._process.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            self._process.kill()
            self._process.wait()
        if self._process.stdout is not None:
            self._process.stdout.close()


def _read(stream: IO[bytes], size: int) -> bytes:
    data = stream.read(size)
    if data is None or len(data) != size:
        raise EOFError(f"{len(data or b'')} of {size} bytes")
    return data


def _serve(dot: str) -> None:
    """The helper's side: one `dot` run per request until the end of input."""
    stdin, stdout = sys.stdin.buffer, sys.stdout.buffer
    while True:
        try:
            kind_length, source_length = _REQUEST.unpack(_read(stdin, _REQUEST.size))
            fmt = _read(stdin, kind_length).decode()
            source = _read(stdin, source_length)
        except EOFError:
            return
        try:
            result = subprocess.run([dot, f"-T{fmt}"], input=source, capture_output=True,
                                    check=False)
        except OSError as error:
            status, data = NOT_STARTED, str(error).encode()
        else:
            if result.returncode == 0:
                status, data = OK, result.stdout
            else:
                lines = result.stderr.decode("utf-8", "replace").strip().splitlines()
                status = DOT_FAILED
                data = (f"(exit {result.returncode}): "
                        + ("; ".join(lines[-3:]) if lines else "no message")).encode()
        stdout.write(_REPLY.pack(status, len(data)) + data)
        stdout.flush()


if __name__ == "__main__":
    _serve(sys.argv[1])
