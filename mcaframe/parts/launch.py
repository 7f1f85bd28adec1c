"""Starting parts: one part in this process (`mcaframe part`), or several as child processes of
this one (`mcaframe launch`), their output prefixed with the part's name.

The launcher gives each child its own loopback endpoint and a key prefix unique to the run
(two launches on one machine never see each other), forwards SIGINT/SIGTERM to every child
(each stops at a cycle boundary; in lock-step all stop at the same one), stops them all when
its own time limit runs out (SIGTERM, then SIGKILL after a grace period), and, for a
scenario, makes the verdict of the parts' shares.
"""

from __future__ import annotations

import json
import os
import secrets
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from pathlib import Path
from typing import IO, Any

from mcaframe.errors import TargetError
from mcaframe.parts.deployment import Deployment, load_deployment
from mcaframe.parts.errors import DeploymentError, PartError

DEPLOYMENT_GROUP = "mcaframe.deployments"
STOP_GRACE_S = 10.0  # after SIGTERM, a child gets this long before SIGKILL


def registered_deployment(target: str) -> Deployment:
    """The deployment a target registers (`mcaframe.deployments` entry point)."""
    known = {ep.name: ep for ep in entry_points(group=DEPLOYMENT_GROUP)}
    if target not in known:
        raise DeploymentError(f"target '{target}' registers no deployment (registered: "
                              f"{', '.join(sorted(known)) or 'none'}); give --deployment FILE")
    return known[target].load()()


def find_deployment(target: str, path: str | None) -> Deployment:
    return load_deployment(path) if path else registered_deployment(target)


def free_port(host: str = "127.0.0.1") -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind((host, 0))
        return int(probe.getsockname()[1])


@dataclass
class Child:
    name: str
    process: subprocess.Popen
    share: Path
    threads: list[threading.Thread] = field(default_factory=list)


def _pump(stream: IO[bytes], prefix: str, out: IO[str], lock: threading.Lock) -> None:
    for raw in iter(stream.readline, b""):
        line = raw.decode(errors="replace").rstrip("\n")
        with lock:
            out.write(f"{prefix}{line}\n")
            out.flush()
    stream.close()


class Launcher:
    """Start `parts` as processes of `part_args(name)`, wait for them, stop them cleanly."""

    def __init__(self, parts: Sequence[str], *, quiet_stdout: bool = False,
                 timeout_s: float | None = None, host: str = "127.0.0.1",
                 connect: Sequence[str] = (), prefix: str | None = None,
                 cwd: str | Path | None = None):
        if not parts:
            raise PartError("launch: name at least one part (--parts a,b,...)")
        if len(set(parts)) != len(parts):
            raise PartError(f"launch: a part is named twice in {','.join(parts)}")
        self.parts = list(parts)
        self.quiet_stdout = quiet_stdout
        self.timeout_s = timeout_s
        self.prefix = prefix or f"mcaframe/run-{secrets.token_hex(6)}"
        self.ports = {name: free_port(host) for name in self.parts}
        self.host = host
        self.connect = list(connect)
        self.cwd = cwd
        self.children: list[Child] = []
        self.workdir = Path(tempfile.mkdtemp(prefix="mcaframe-launch-"))
        self._lock = threading.Lock()
        self._signal: int | None = None
        self._previous_handlers: dict[int, Any] | None = None

    def endpoints(self, name: str) -> tuple[list[str], list[str]]:
        """(listen, connect) of one part: each listens on its own port and connects to the
        parts started before it (and to what --connect names)."""
        index = self.parts.index(name)
        listen = [f"tcp/{self.host}:{self.ports[name]}"]
        connect = [f"tcp/{self.host}:{self.ports[p]}" for p in self.parts[:index]]
        return listen, connect + self.connect

    def start(self, command: Sequence[str],
              extra: Mapping[str, Sequence[str]] | None = None) -> None:
        """Start every part: `command` plus the part's own name, endpoints, prefix, share (and
        `extra[name]`)."""
        width = max(len(n) for n in self.parts)
        self._forward_signals()
        for name in self.parts:
            listen, connect = self.endpoints(name)
            share = self.workdir / f"{name}.json"
            argv = [sys.executable, "-m", "mcaframe", "part", name, *command,
                    "--prefix", self.prefix, "--share", str(share),
                    *[a for e in listen for a in ("--listen", e)],
                    *[a for e in connect for a in ("--connect", e)],
                    *(extra or {}).get(name, ())]
            env = dict(os.environ, PYTHONUNBUFFERED="1")
            process = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                       stdin=subprocess.DEVNULL, env=env, cwd=self.cwd,
                                       start_new_session=True)
            child = Child(name, process, share)
            tag = f"[{name:<{width}}] "
            out = sys.stderr if self.quiet_stdout else sys.stdout
            for stream, target in ((process.stdout, out), (process.stderr, sys.stderr)):
                thread = threading.Thread(target=_pump, args=(stream, tag, target, self._lock),
                                          daemon=True)
                thread.start()
                child.threads.append(thread)
            self.children.append(child)

    def signal_all(self, signum: int) -> None:
        for child in self.children:
            if child.process.poll() is None:
                try:
                    os.killpg(child.process.pid, signum)
                except ProcessLookupError:
                    pass

    def _forward_signals(self) -> None:
        """SIGINT/SIGTERM to every child from now until `wait()` ends. Installed before the
        first child starts: a child inherits an ignored signal (a launch run as a background
        job ignores SIGINT), and a handler of ours makes it start with the default instead."""
        if self._previous_handlers is not None:
            return
        self._previous_handlers = {}
        if threading.current_thread() is not threading.main_thread():
            return

        def forward(signum, _frame) -> None:
            self._signal = signum
            self.signal_all(signum)

        for signum in (signal.SIGINT, signal.SIGTERM):
            self._previous_handlers[signum] = signal.signal(signum, forward)

    def wait(self) -> dict[str, int]:
        """Wait for every child (forwarding SIGINT/SIGTERM; past the time limit, stopping
        them); their exit codes by name."""
        self._forward_signals()
        previous = self._previous_handlers or {}
        deadline = time.monotonic() + self.timeout_s if self.timeout_s else None
        try:
            while any(c.process.poll() is None for c in self.children):
                if deadline is not None and time.monotonic() > deadline:
                    self._say(f"launch: time limit of {self.timeout_s:g} s reached; stopping "
                              "every part")
                    self.stop_all()
                    break
                time.sleep(0.05)
        finally:
            for signum, handler in previous.items():
                signal.signal(signum, handler)
            self._previous_handlers = None
            self.stop_all()
        for child in self.children:
            for thread in child.threads:
                thread.join(2.0)
        return {c.name: c.process.returncode for c in self.children}

    def stop_all(self) -> None:
        """SIGTERM to every child still running, SIGKILL to those still there after the
        grace period."""
        self.signal_all(signal.SIGTERM)
        end = time.monotonic() + STOP_GRACE_S
        for child in self.children:
            try:
                child.process.wait(max(0.0, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                self._say(f"launch: part '{child.name}' did not stop within {STOP_GRACE_S:g} "
                          "s of SIGTERM; killing it")
                try:
                    os.killpg(child.process.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                child.process.wait(5.0)

    def shares(self) -> list[dict]:
        out = []
        for child in self.children:
            if child.share.exists():
                out.append(json.loads(child.share.read_text()))
        return out

    @property
    def interrupted_by(self) -> int | None:
        return self._signal

    def _say(self, line: str) -> None:
        with self._lock:
            print(line, file=sys.stderr, flush=True)


def write_share(path: str | None, data: dict) -> None:
    if not path:
        return
    tmp = Path(f"{path}.tmp")
    tmp.write_text(json.dumps(data, default=float))
    tmp.replace(path)


def scenario_entry(target: str, name: str):
    scenarios = {ep.name: ep for ep in entry_points(group="mcaframe.scenarios")}
    key = f"{target}.{name}"
    if key not in scenarios:
        known = sorted(n.partition(".")[2] for n in scenarios if n.startswith(f"{target}."))
        raise TargetError(f"TARGET '{target}' has no scenario '{name}' (known: "
                          f"{', '.join(known) or 'none'})")
    scenario = scenarios[key].load()
    if not hasattr(scenario, "combine"):
        raise TargetError(f"scenario '{name}' of '{target}' cannot run as parts (it has no "
                          "`combine` for its parts' shares)")
    return scenario
