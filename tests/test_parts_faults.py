"""Faults between parts on the real clock: a part killed with SIGKILL is detected within the
lease bound and its dependents brake while the rest runs on; a part too slow for its rate and
lost traffic make the consumer's channel stale, an event, and fresh again when data returns."""

from __future__ import annotations

import json
import os
import signal
import threading
import time
from pathlib import Path

import pytest
import zenoh  # noqa: E402 - the parts extra, in the test extra too
from parts_helpers import listening, wait_until

from mcaframe.executor import Executor, RealtimeConfig
from mcaframe.parts.deployment import parse_deployment
from mcaframe.parts.launch import Launcher
from mcaframe.parts.runtime import PartRuntime
from mcaframe.parts.transport import DEFAULT_LEASE_MS, DroppingTransport, LinkConfig, Transport

TESTS = Path(__file__).parent
BOARD_DISABLED = 1.0


def _watch_ticks(launcher: Launcher, parts: list[str]):
    assert wait_until(lambda: all(listening(launcher.ports[p]) for p in parts), 25.0)
    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("connect/endpoints", json.dumps(
        [e for p in parts for e in launcher.endpoints(p)[0]]))
    session = zenoh.open(config)
    counts = dict.fromkeys(parts, 0)

    def on_tick(sample):
        counts[str(sample.key_expr).rsplit("/", 1)[-1]] += 1

    session.declare_subscriber(f"{launcher.prefix}/tick/*", on_tick)
    return session, counts


def test_a_killed_part_is_detected_and_its_dependents_brake(tmp_path):
    from parts_targets import ARM_DEPLOYMENT

    file = tmp_path / "arm.toml"
    file.write_text(ARM_DEPLOYMENT)
    launcher = Launcher(["execution", "coordination"], quiet_stdout=True, timeout_s=40.0,
                        cwd=TESTS)
    session = None
    try:
        launcher.start(["--deployment", str(file), "--duration", "3.0"])
        session, ticks = _watch_ticks(launcher, ["execution", "coordination"])
        assert wait_until(lambda: min(ticks.values()) >= 40, 25.0), ticks
        victim = next(c for c in launcher.children if c.name == "coordination")
        killed_ns = time.time_ns()
        os.killpg(victim.process.pid, signal.SIGKILL)
        codes = launcher.wait()
    finally:
        if session is not None:
            session.close()
        launcher.stop_all()
    assert codes["coordination"] == -signal.SIGKILL
    assert codes["execution"] == 0  # the rest ran on to its end
    [share] = [s["part"] for s in launcher.shares() if s["part"]["part"] == "execution"]
    dead = [e for e in share["events"] if e["kind"] == "dead" and e["part"] == "coordination"]
    stale = [e for e in share["events"] if e["kind"] == "stale"]
    assert len(dead) == 1 and len(stale) == 1
    assert 0 < dead[0]["wall_ns"] - killed_ns < DEFAULT_LEASE_MS * 1e6  # within the lease
    assert share["channels"]["coordination->execution"]["stale"]
    driver = share["outputs"]["robot/driver"]
    assert driver["status_shoulder"] == driver["status_elbow"] == BOARD_DISABLED  # braked
    assert share["cycles"] > 400  # 3 s at 200 Hz: it kept running after the kill


class _SlowSetUp:
    """An observer whose part takes `seconds` longer to set up (as a big process's mlockall
    does), just before the part's own start barrier."""

    def __init__(self, seconds: float):
        self.seconds = seconds

    def on_ready(self, executor) -> None:
        time.sleep(self.seconds)

    def on_cycle(self, partition, t_intended) -> None:
        pass


def _threaded_pair(text: str, producer_transport, duration_s: float,
                   set_up_s: dict[str, float] | None = None):
    """Both parts of a pair in threads of this process, on the real clock."""
    import parts_targets

    deployment = parse_deployment(text, "pair.toml")
    prefix = f"test/{os.getpid()}/{time.monotonic_ns()}"
    from mcaframe.parts.launch import free_port

    port = free_port()
    runtimes, results = {}, {}
    configs = {"fast": LinkConfig(prefix, listen=(f"tcp/127.0.0.1:{port}",)),
               "slow": LinkConfig(prefix, connect=(f"tcp/127.0.0.1:{port}",))}

    def run(name: str) -> None:
        plan = parts_targets.__dict__[deployment.target.split(":")[1]]().compile(
            deployment=deployment)
        transport = producer_transport if name == "fast" else Transport
        runtime = runtimes[name] = PartRuntime(plan, name, configs[name], lockstep=False,
                                               transport=transport, start_timeout_s=20.0)
        rate = deployment.part(name).rate_hz
        slow = [_SlowSetUp(set_up_s[name])] if set_up_s and name in set_up_s else []
        executor = Executor(plan, rate, "real", observers=[*slow, runtime],
                            handle_signals=False,
                            realtime=RealtimeConfig.off(), print_table=False,
                            log=lambda line: None)
        results[name] = executor.run(duration=duration_s)

    threads = [threading.Thread(target=run, args=(n,), daemon=True, name=f"part-{n}")
               for n in ("fast", "slow")]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(30.0)
    assert not any(t.is_alive() for t in threads)
    return runtimes, results


def test_lost_traffic_makes_the_channel_stale_then_fresh():
    from parts_targets import PAIR_DEPLOYMENT

    dropper: list[DroppingTransport] = []

    def dropping(config):  # the counter's samples 60..119 (0.3 s at 200 Hz) are lost
        transport = DroppingTransport(config, lambda key, n: key.endswith("/data/robot/counter")
                                      and 60 <= n < 120)
        dropper.append(transport)
        return transport

    runtimes, results = _threaded_pair(PAIR_DEPLOYMENT, dropping, 1.5)
    assert dropper[0].dropped == 60
    kinds = [(e.kind, e.part) for e in runtimes["slow"].events if e.kind in ("stale", "fresh")]
    assert kinds == [("stale", "fast"), ("fresh", "fast")]
    assert runtimes["slow"].state.stale_events == 1
    assert not results["slow"].failed


def test_a_part_too_slow_for_its_rate_overruns_and_its_consumer_sees_it_stale():
    from parts_targets import SLOW_DEPLOYMENT

    runtimes, results = _threaded_pair(SLOW_DEPLOYMENT, Transport, 1.5)
    assert results["fast"].overloaded and results["fast"].overloaded[0]["container"] == "main"
    assert runtimes["slow"].state.stale_events >= 1
    assert any(e.kind == "stale" and e.part == "fast" for e in runtimes["slow"].events)


def test_parts_start_together_however_long_one_takes_to_set_up():
    """The producer's set-up takes 1 s, seven times the consumer's stale bound: the consumer
    waits for it at the start barrier instead of judging its channel stale before its first
    sample could exist."""
    from parts_targets import PAIR_DEPLOYMENT

    runtimes, results = _threaded_pair(PAIR_DEPLOYMENT, Transport, 1.0, {"fast": 1.0})
    assert runtimes["slow"].start_wait_ms >= 700.0
    assert runtimes["fast"].start_wait_ms < 300.0
    assert runtimes["slow"].state.stale_events == 0, runtimes["slow"].events
    assert not results["slow"].failed and not results["fast"].failed
    # at 100 Hz the consumer takes about every second of the 200 Hz producer's samples, and
    # says how many it never saw
    assert runtimes["slow"].superseded.get("fast", 0) >= 0.3 * runtimes["fast"].cycles


def test_on_the_real_clock_only_the_loop_thread_handles_what_arrives(monkeypatch):
    """Samples, ticks and liveliness wait in Zenoh's rings; the part takes them on its loop
    thread (and on the thread that opens it, while it waits for its peers): no Python runs on
    Zenoh's threads, so none can hold the GIL against the loop."""
    from parts_targets import PAIR_DEPLOYMENT

    seen: list[tuple[str, str]] = []
    for name in ("_on_data", "_on_tick", "_on_alive"):
        original = getattr(PartRuntime, name)

        def wrapped(self, *args, _original=original, _name=name):
            seen.append((_name, threading.current_thread().name))
            return _original(self, *args)

        monkeypatch.setattr(PartRuntime, name, wrapped)
    runtimes, results = _threaded_pair(PAIR_DEPLOYMENT, Transport, 0.5)
    assert {kind for kind, _ in seen} == {"_on_data", "_on_tick", "_on_alive"}
    threads = {thread for _, thread in seen}
    # the loop threads are the executors' containers; the openers are the test's part threads
    assert threads <= {"mcaframe-main", "part-fast", "part-slow"}, threads
    assert "mcaframe-main" in threads
    assert not results["slow"].failed and runtimes["slow"].state.stale_events == 0


def test_an_inbox_keeps_the_newest_samples_and_liveliness_changes_until_drained():
    from mcaframe.parts.launch import free_port

    prefix = f"test/{os.getpid()}/{time.monotonic_ns()}"
    port = free_port()
    sender = Transport(LinkConfig(prefix, listen=(f"tcp/127.0.0.1:{port}",)))
    receiver = Transport(LinkConfig(prefix, connect=(f"tcp/127.0.0.1:{port}",)))
    try:
        # a subscriber of the publishing session gets each put before put returns
        inbox = sender.inbox(sender.key("data", "x"), depth=2)
        put = sender.publisher(sender.key("data", "x"))
        for n in range(3, 6):
            put(bytes([n]), b"a")
        assert inbox.drain() == [(f"{prefix}/data/x", b"\x04", b"a"),
                                 (f"{prefix}/data/x", b"\x05", b"a")]  # the newest two
        assert inbox.drain() == []
        alive = receiver.watch_inbox(receiver.key("alive", "*"))
        sender.token(sender.key("alive", "sender"))
        changes: list[tuple[str, bool]] = []
        assert wait_until(lambda: changes.extend(alive.drain()) or changes, 10.0)
        assert changes == [(f"{prefix}/alive/sender", True)]
        sender.close()
        assert wait_until(lambda: changes.extend(alive.drain()) or len(changes) > 1, 10.0)
        assert changes == [(f"{prefix}/alive/sender", True), (f"{prefix}/alive/sender", False)]
    finally:
        sender.close()
        receiver.close()


def _lockstep_runtime():
    import parts_targets

    deployment = parse_deployment(parts_targets.PAIR_DEPLOYMENT, "pair.toml")
    plan = parts_targets.pair().compile(deployment=deployment)
    runtime = PartRuntime(plan, "slow", LinkConfig("test/judged"), lockstep=True)
    runtime._alive.add("fast")
    runtime.cycles = 400  # this part sent its tick of cycle 399, the last
    return runtime


def _tick(runtime, cycle: int) -> None:
    from mcaframe.parts.messages import Stamp, encode_stamp

    runtime._on_tick("test/judged/tick/fast", b"", encode_stamp(Stamp(cycle, cycle / 100, 0, 0)))


@pytest.mark.parametrize("last_tick", [399, 398])
def test_in_lock_step_a_token_that_ends_before_the_last_tick_is_judged_at_the_end(last_tick):
    """A part's token may end before its last tick arrives: the end is judged once the run
    is over, an end if the tick of the last cycle came, a death if it did not."""
    runtime = _lockstep_runtime()
    _tick(runtime, 398)
    runtime._on_alive("test/judged/alive/fast", False)  # the token's end overtook tick 399
    assert [e.kind for e in runtime.events] == []
    if last_tick == 399:
        _tick(runtime, 399)
    runtime._judge_gone()
    assert [e.kind for e in runtime.events] == ["ended" if last_tick == 399 else "dead"]
