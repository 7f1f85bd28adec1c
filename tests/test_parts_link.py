"""Parts as real processes linked over Zenoh on loopback: lock-step on the simulated clock
computes what one process with the same boundaries computes; a Zenoh subscriber outside the
run reads the boundary samples as the log's CDR messages."""

from __future__ import annotations

import json
import struct
import time
from pathlib import Path

import pytest
from parts_helpers import listening, wait_until

from mcaframe.executor import Executor
from mcaframe.log.schema import CDR_HEADER, topic_layouts
from mcaframe.parts import load_deployment
from mcaframe.parts.boundary import LocalBoundary
from mcaframe.parts.launch import Launcher
from mcaframe.parts.messages import decode_stamp
from mcaframe.parts.runtime import _module_slots

TESTS = Path(__file__).parent


@pytest.fixture
def pair_file(tmp_path):
    from parts_targets import PAIR_DEPLOYMENT

    path = tmp_path / "pair.toml"
    path.write_text(PAIR_DEPLOYMENT)
    return path


def _launch(parts, command, timeout_s=60.0):
    launcher = Launcher(parts, quiet_stdout=True, timeout_s=timeout_s, cwd=TESTS)
    try:
        launcher.start(command)
        codes = launcher.wait()
    finally:
        launcher.stop_all()
    return launcher, codes


def test_lock_step_parts_compute_what_one_process_computes(pair_file):
    import parts_targets

    group = parts_targets.pair()
    plan = group.compile(deployment=load_deployment(pair_file))
    Executor(plan, 100.0, "sim", observers=[LocalBoundary(plan)], print_table=False,
             log=lambda line: None).run(duration=0.5)
    alone = {leaf.path: {**leaf.named("so"), **leaf.named("co")} for leaf in plan.leaves}
    assert alone["robot/counter"]["count"] == 50.0
    assert alone["robot/reader"]["seen"] == 49.0  # one cycle behind, across the boundary
    launcher, codes = _launch(["fast", "slow"], [
        "--target", "parts_targets:pair", "--deployment", str(pair_file), "--sim",
        "--duration", "0.5", "--rate", "100"])
    assert codes == {"fast": 0, "slow": 0}
    shares = {s["part"]["part"]: s["part"] for s in launcher.shares()}
    assert shares["fast"]["cycles"] == shares["slow"]["cycles"] == 50
    assert shares["fast"]["outputs"]["robot/counter"] == alone["robot/counter"]
    assert shares["slow"]["outputs"]["robot/reader"] == alone["robot/reader"]
    assert shares["slow"]["channels"]["fast->slow"]["received"] == 50
    assert not shares["slow"]["channels"]["fast->slow"]["stale"]


def test_boundary_samples_are_the_logs_per_module_messages():
    from mcaframe.groups.armar.deployment import deployment
    from mcaframe.groups.scenarios.fetch_and_place.scenario import build

    root, _ = build()
    plan = root.compile(deployment=deployment())
    slots = _module_slots(plan)
    layouts = {t.nodes[0]: t for t in topic_layouts(plan.structure(), "module")}
    for leaf in plan.leaves:
        if leaf.path in layouts:
            assert list(slots[leaf.path]) == list(layouts[leaf.path].indices), leaf.path


def test_a_zenoh_subscriber_reads_a_running_part(pair_file, capsys):
    import zenoh

    launcher = Launcher(["fast", "slow"], quiet_stdout=True, timeout_s=30.0, cwd=TESTS)
    received: list[tuple[bytes, bytes]] = []
    session = None
    try:
        launcher.start(["--target", "parts_targets:pair", "--deployment", str(pair_file),
                        "--duration", "2.0"])
        assert wait_until(lambda: listening(launcher.ports["fast"]), 25.0)
        config = zenoh.Config()
        config.insert_json5("mode", '"peer"')
        config.insert_json5("scouting/multicast/enabled", "false")
        listen, _ = launcher.endpoints("fast")
        config.insert_json5("connect/endpoints", json.dumps(listen))
        session = zenoh.open(config)
        session.declare_subscriber(
            f"{launcher.prefix}/data/robot/counter",
            lambda s: received.append((s.payload.to_bytes(), s.attachment.to_bytes())))
        deadline = time.monotonic() + 20.0
        while len(received) < 20 and time.monotonic() < deadline:
            time.sleep(0.05)
        codes = launcher.wait()
    finally:
        if session is not None:
            session.close()
        launcher.stop_all()
    assert codes == {"fast": 0, "slow": 0}
    err = capsys.readouterr().err
    # the real-time part asks for SCHED_FIFO and locked memory (or says why it could not)
    assert "[fast] mcaframe: realtime: main: FIFO" in err or "[fast] mcaframe: warning" in err
    assert "[slow] mcaframe: realtime: main: defaults" in err
    # the real-time part's Zenoh threads run above ordinary load (or it says why not)
    reports = {share["part"]["part"]: share["part"] for share in launcher.shares()}
    assert reports["fast"]["link_threads"] > 0 or "Zenoh thread SCHED_FIFO 1 refused" in err
    assert reports["slow"]["link_threads"] == 0  # not real time: left alone
    assert len(received) >= 20
    payload, attachment = received[-1]
    assert payload[:4] == CDR_HEADER
    # the counter's message: so.count, ci.echo, co.doubled (non-empty vectors, in order)
    count, echo, doubled = struct.unpack("<3d", payload[4:])
    stamp = decode_stamp(attachment)
    assert count == stamp.cycle + 1  # sent after the cycle that counted it
    assert doubled == 2.0 * echo
    counts = [struct.unpack("<d", p[4:12])[0] for p, _ in received]
    assert counts == sorted(counts) and len(set(counts)) == len(counts)


def test_launch_forwards_sigint_and_every_part_stops(pair_file):
    import subprocess
    import sys

    launch = subprocess.Popen(
        [sys.executable, "-m", "mcaframe", "launch", "parts_targets:pair", "--parts",
         "fast,slow", "--deployment", str(pair_file), "--duration", "60", "--timeout", "40"],
        cwd=TESTS, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lines: list[str] = []

        def cycling() -> bool:
            line = launch.stderr.readline()
            lines.append(line)
            return "real clock" in "".join(lines) and "[slow]" in "".join(lines)

        assert wait_until(cycling, 30.0), lines
        time.sleep(0.5)
    finally:
        out, _ = _interrupt(launch, 30)
    assert launch.returncode == 130
    # each part stops at a cycle boundary: on its own SIGINT, or on the other's stop before it
    for part in ("fast", "slow"):
        assert f"{part} exit 130" in out or f"{part} exit 0" in out, out


def test_a_part_waiting_for_its_peers_stops_on_sigint(pair_file):
    """A part whose peer never comes up waits for it (up to a minute); a SIGINT while it
    waits ends it at once, interrupted, naming why."""
    import subprocess
    import sys

    from mcaframe.parts.launch import free_port

    port = free_port()
    part = subprocess.Popen(
        [sys.executable, "-m", "mcaframe", "part", "fast", "--target", "parts_targets:pair",
         "--deployment", str(pair_file), "--duration", "5", "--prefix", f"test/alone/{port}",
         "--listen", f"tcp/127.0.0.1:{port}"],
        cwd=TESTS, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert wait_until(lambda: listening(port), 30.0)  # its session is open: it waits
        time.sleep(0.3)
    finally:
        started = time.monotonic()
        _, err = _interrupt(part, 20)
    assert part.returncode == 130, err[-2000:]
    assert time.monotonic() - started < 10.0
    assert "stopped (interrupted by SIGINT) before every part came up" in err


def _interrupt(process, timeout_s: float) -> tuple[str, str]:
    """SIGINT to `process` and its output once it ended (killed if it outlives `timeout_s`)."""
    import signal

    try:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
        return process.communicate(timeout=timeout_s)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait(5)
