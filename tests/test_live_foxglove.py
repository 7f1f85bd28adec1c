"""The live view, driven by Foxglove's own protocol client (tests/js/live_client.mjs).

The client decodes with @foxglove/rosmsg2-serialization against the schema the server
advertised, as the Foxglove app does; the same run is recorded, and the recording (read with
Foxglove's MCAP readers) is what the live topics must match.
"""

from __future__ import annotations

import json
import subprocess
import threading
from pathlib import Path

from foxglove_readers import JS_DIR, node, read_mcap

from mcaframe import Module, Parameter
from mcaframe.executor import Executor, PacedSimClock
from mcaframe.groups.example import build_example
from mcaframe.live import Live
from mcaframe.log import Recorder
from mcaframe.modules.servo import PDController, SetpointGenerator

KP_RANGE = PDController.kp.range  # the declaration's own range, not the live view's


def run_with_client(plan, live, steps, *, rate=200.0, duration=30.0, observers=(),
                    keep_going=False):
    """Run `plan` paced to the wall clock while the client runs `steps`; the client's report
    and the run's result. The run ends when the client calls the stop service (or at
    `duration` of simulated time)."""
    executor = Executor(plan, rate, PacedSimClock(1.0), observers=[*observers, live],
                        print_table=False, keep_going=keep_going,
                        handle_signals=False, log=lambda line: None)
    outcome = {}
    thread = threading.Thread(target=lambda: outcome.update(result=executor.run(
        duration=duration)))
    thread.start()
    try:
        done = subprocess.run([node(), str(JS_DIR / "live_client.mjs"), live.url,
                               json.dumps(steps)], capture_output=True, text=True, timeout=60,
                              cwd=JS_DIR)
    finally:
        executor.stop("test over")
        thread.join(30)
        live.close()
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout), outcome["result"]


def test_client_sees_the_recordings_topics_sets_parameters_and_calls_services(tmp_path: Path):
    group = build_example()
    plan = group.compile()
    log_path = tmp_path / "run.mcap"
    recorder = Recorder(str(log_path), plan)
    live = Live(plan, port=0, recorder=recorder)
    steps = [
        {"op": "subscribe", "topics": "all"},
        {"op": "wait", "topic": "/example/setpoints", "count": 10},
        {"op": "set", "parameters": [{"name": "/example/setpoints/low", "value": 0.3},
                                     {"name": "/example/setpoints/high", "value": 0.3}]},
        {"op": "wait", "topic": "/example/setpoints", "count": 30, "after": 3},
        {"op": "set", "parameters": [{"name": "/example/axis_a/pd/kp",
                                      "value": KP_RANGE[1] * 10}]},
        {"op": "get", "names": ["/example/axis_a/pd/kp"]},
        {"op": "call", "service": "/mcaframe/group/hold", "request": {"group": "example/axis_a"}},
        {"op": "call", "service": "/mcaframe/group/hold", "request": {"group": "nope"}},
        {"op": "call", "service": "/mcaframe/run/stop", "request": {}},
    ]
    client, result = run_with_client(plan, live, steps, observers=[recorder])
    recorder.close()
    recording = read_mcap(log_path, max_per_topic=3)

    # same port topics, schema names, schema text and encodings as the recording
    port_topics = [t for t, c in recording["channels"].items() if c["messageEncoding"] == "cdr"]
    assert port_topics and "/example/axis_a" in port_topics
    for topic in port_topics:
        live_channel = client["channels"][topic]
        recorded = recording["channels"][topic]
        assert live_channel["encoding"] == "cdr" and live_channel["schemaEncoding"] == "ros2msg"
        assert live_channel["schemaName"] == recorded["schemaName"]
        assert live_channel["schema"] == recorded["schema"]
        # decoded by Foxglove's reader to the same named fields
        live_fields = client["messages"][topic][0]["data"]
        assert _shape(live_fields) == _shape(recording["messages"][topic][0]["data"])

    # the set took effect in later port values; before it the generator gave its defaults
    setpoints = client["messages"]["/example/setpoints"]
    before = [m["data"]["co"]["q_target"] for m in setpoints if m["step"] <= 1]
    assert set(before) <= {SetpointGenerator.low.default, SetpointGenerator.high.default}
    assert [m["data"]["co"]["q_target"] for m in setpoints[-10:]] == [0.3] * 10
    assert [p["value"] for p in client["results"][2]] == [0.3, 0.3]

    # out of range: refused, the answer carries the old value, the status names the range
    assert client["results"][4] == [{"name": "/example/axis_a/pd/kp", "type": "float64",
                                     "value": PDController.kp.default}]
    assert client["results"][5][0]["value"] == PDController.kp.default
    assert group.find("example/axis_a/pd").kp == PDController.kp.default
    errors = [s["message"] for s in client["statuses"] if s["level"] == 2]
    assert any("'kp'" in m and str(KP_RANGE[1]) in m and "allowed" in m for m in errors), errors

    # services: a hold acts, a bad group is refused with what exists, stop ends the run
    assert client["results"][6] == {"ok": {"group": "example/axis_a", "held": True}}
    assert plan.is_held("example/axis_a")
    assert "no group 'nope'" in client["results"][7]["error"]
    assert "example/axis_b" in client["results"][7]["error"]
    assert result.reason.startswith("stopped by the operator")
    assert result.exit_code == 0

    # the log holds every change with its origin, and every operator request and answer
    full = read_mcap(log_path)
    changes = [m["data"] for m in full["messages"]["/mcaframe/parameters"]]
    assert {(c["module"], c["parameter"], c["value"]) for c in changes} == {
        ("example/setpoints", "low", 0.3), ("example/setpoints", "high", 0.3)}
    assert all(c["origin"].startswith("live client ") for c in changes)
    operator = [m["data"] for m in full["messages"]["/mcaframe/operator"]]
    assert sorted(o["request"] for o in operator) == sorted([
        "set_parameter", "set_parameter", "set_parameter", "/mcaframe/group/hold",
        "/mcaframe/group/hold", "/mcaframe/run/stop"])
    refused = next(o for o in operator if o.get("parameter") == "/example/axis_a/pd/kp")
    assert "allowed" in refused["error"] and refused["previous"] == PDController.kp.default
    bad_hold = next(o for o in operator if o.get("arguments") == {"group": "nope"})
    assert bad_hold["error"].startswith("no group 'nope'")


def _shape(value):
    if isinstance(value, dict):
        return {k: _shape(v) for k, v in value.items()}
    return type(value).__name__ in ("int", "float")


class PeriodChanger(Module):
    """Changes the setpoint generator's period from code every 50th cycle (3 s, 2 s, ...)."""

    def __init__(self, name, target):
        super().__init__(name)
        self.target = target

    def control(self) -> None:
        if self.time.cycle % 50 == 49:
            self.target.period_s = 5.0 - self.target.period_s


def test_readonly_view_refuses_sets_but_shows_changes_and_timing():
    group = build_example()
    group.add(PeriodChanger("changer", group.find("example/setpoints")))
    plan = group.compile()
    live = Live(plan, port=0, readonly=True, stats_period_s=0.1, max_rate_hz=None)
    steps = [{"op": "subscribe", "topics": ["/example/setpoints", "/mcaframe/stats"]},
             {"op": "subscribe_parameters", "names": ["/example/setpoints/period_s"]},
             {"op": "wait", "topic": "/mcaframe/stats", "count": 2},
             {"op": "set", "parameters": [{"name": "/example/setpoints/high", "value": 0.5}]},
             {"op": "get", "names": []},
             {"op": "wait", "topic": "/example/setpoints", "count": 250}]
    # the run lasts until the client has its messages (node may take seconds to start)
    client, _ = run_with_client(plan, live, steps, duration=30.0)
    assert "services" not in client["serverInfo"]["capabilities"]
    assert client["services"] == {}
    assert client["results"][3][0]["value"] == SetpointGenerator.high.default
    assert group.find("example/setpoints").high == SetpointGenerator.high.default
    assert any("read-only" in s["message"] for s in client["statuses"])
    # every module parameter is there by its path, with its value
    values = {p["name"]: p["value"] for p in client["results"][4]}
    assert values["/example/axis_b/plant/inertia"] == 0.2
    assert len(values) == sum(len(n.parameters()) for n in plan.nodes)
    # a change made by code reaches the client subscribed to that parameter
    updates = [p for u in client["parameterUpdates"] for p in u["parameters"]]
    assert {"name": "/example/setpoints/period_s", "type": "float64", "value": 3} in updates
    assert {"name": "/example/setpoints/period_s", "type": "float64", "value": 2} in updates
    # the executor's timing, with the live view's own counts
    stats = client["messages"]["/mcaframe/stats"][-1]["data"]
    assert stats["containers"]["main"]["cycles"] > 0
    assert stats["live"]["readonly"] is True and stats["live"]["dropped"] == 0


def test_a_stalled_client_and_a_full_queue_drop_cycles_never_block_one():
    """A client that stops reading, and a publisher that never gets to send during the run
    (its period is longer than the run): every cycle still runs, each partition's ring keeps
    its first `queue_cycles` rows and counts every later one as dropped."""
    group = build_example()
    plan = group.compile()
    queue_cycles, cycles = 16, 3000
    live = Live(plan, port=0, queue_cycles=queue_cycles, publish_period_s=3600.0,
                max_rate_hz=None)  # every cycle: what the ring cannot hold is dropped
    stalled = subprocess.Popen(
        [node(), str(JS_DIR / "live_client.mjs"), live.url,
         json.dumps([{"op": "subscribe", "topics": "all"}, {"op": "stall"}])],
        cwd=JS_DIR, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        assert stalled.stderr.readline().strip() == "stalled"
        _wait_until(lambda: live.stats()["subscribed_partitions"] == ["main"])
        executor = Executor(plan, 1000.0, "sim", observers=[live], print_table=False,
                            handle_signals=False, log=lambda line: None)
        result = executor.run(cycles=cycles)
        stats = live.stats()
        assert result.exit_code == 0
        assert executor.stats()["containers"]["main"]["cycles"] == cycles
        assert stats["copied"] == queue_cycles
        assert stats["dropped"] == cycles - queue_cycles
    finally:
        live.close()
        stalled.kill()
        stalled.wait()
    assert live.stats()["queued"] == 0  # close() sent what the ring held


def test_without_a_subscriber_nothing_is_copied():
    plan = build_example().compile()
    live = Live(plan, port=0)
    try:
        Executor(plan, 1000.0, "sim", observers=[live], print_table=False,
                 handle_signals=False, log=lambda line: None).run(cycles=500)
        stats = live.stats()
    finally:
        live.close()
    assert stats["copied"] == 0 and stats["dropped"] == 0 and stats["published"] == 0


def _wait_until(predicate, timeout_s: float = 10.0):
    import time

    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, "condition not reached"
        time.sleep(0.01)


class FailOnRequest(Module):
    """Raises in control() once its `fail` parameter is set: a failure the client causes."""

    controller_outputs = ("alive",)
    fail = Parameter(False, doc="raise in the next control()")

    def control(self) -> None:
        if self.fail:
            raise RuntimeError("asked to fail")
        self.co[0] = 1.0


def test_a_failure_reaches_the_client_as_the_recording_marks_it():
    from mcaframe import Group

    root = Group("robot")
    root.add(build_example())
    bad = root.add(Group("bad"))
    bad.add(FailOnRequest("module"))
    plan = root.compile()
    live = Live(plan, port=0)
    steps = [{"op": "subscribe", "topics": "all"},
             {"op": "wait", "topic": "/robot/bad", "count": 5},
             {"op": "set", "parameters": [{"name": "/robot/bad/module/fail", "value": True}]},
             {"op": "wait", "topic": "/mcaframe/failures", "count": 1},
             {"op": "wait", "topic": "/robot/bad", "count": 5, "after": 4}]
    client, _ = run_with_client(plan, live, steps, duration=10.0, keep_going=True)
    failure = client["messages"]["/mcaframe/failures"][0]["data"]
    assert failure["path"] == "robot/bad/module" and failure["phase"] == "control"
    assert "asked to fail" in failure["error"]
    later = [m["data"]["module"]["co"]["alive"] for m in client["messages"]["/robot/bad"]
             if m["step"] >= 4]
    assert later and all(value is None for value in later)  # NaN: a gap in a plot
    assert all(m["data"]["so"]["q_axis_a"] is not None
               for m in client["messages"]["/robot/example"][-3:])


def test_max_rate_sends_every_kth_cycle_on_the_cycle_grid():
    plan = build_example().compile()
    live = Live(plan, port=0, max_rate_hz=50.0)
    steps = [{"op": "subscribe", "topics": ["/example/setpoints", "/mcaframe/clock/main"]},
             {"op": "wait", "topic": "/mcaframe/clock/main", "count": 12}]
    client, _ = run_with_client(plan, live, steps, rate=200.0, duration=5.0)
    clock = client["messages"]["/mcaframe/clock/main"]
    cycles = [m["data"]["cycle"] for m in clock]
    assert [b - a for a, b in zip(cycles, cycles[1:], strict=False)] == [4] * (len(cycles) - 1)
    times = [int(m["logTime"]) for m in clock]  # ns since 1970: a decimal string
    assert [b - a for a, b in zip(times, times[1:], strict=False)] == \
        [20_000_000] * (len(times) - 1)


def test_live_and_recorded_times_of_one_run_are_the_same(tmp_path: Path):
    """One time base for both: a simulated run's stream starts at the recording's fixed
    epoch (2000-01-01), not at the live view's wall-clock start, message for message."""
    from mcaframe.log import open as open_log
    from mcaframe.log.timebase import SIM_EPOCH_NS

    plan = build_example().compile()
    path = tmp_path / "run.mcap"
    recorder = Recorder(str(path), plan)
    live = Live(plan, port=0, recorder=recorder)
    steps = [{"op": "subscribe", "topics": ["/mcaframe/clock/main", "/example/axis_a"]},
             {"op": "wait", "topic": "/example/axis_a", "count": 20}]
    client, _ = run_with_client(plan, live, steps, observers=[recorder])
    recorder.close()
    assert live.time_base is recorder.time_base
    with open_log(str(path)) as log:
        recorded = {topic: {t for t, _, _ in log.messages(topic)}
                    for topic in ("/mcaframe/clock/main", "/example/axis_a")}
    for topic, times in recorded.items():
        streamed = [int(m["logTime"]) for m in client["messages"][topic]]
        assert len(streamed) >= 10 and set(streamed) <= times, topic
        assert SIM_EPOCH_NS <= min(streamed) < SIM_EPOCH_NS + 3600 * 10**9


class WideSource(Module):
    """4000 outputs (32 kB a message): enough traffic to overflow a paused client's buffers."""

    controller_outputs = tuple(f"x{i}" for i in range(4000))

    def control(self) -> None:
        self.co[:] = self.time.cycle


def test_what_the_sdk_drops_for_a_client_that_fell_behind_is_accounted_for():
    """The SDK drops the oldest messages queued for a client that reads too slowly, without
    telling; `sent_per_client` says what was handed over for each client, so a client's loss
    is that minus what it received: zero for one that keeps up, more than zero for one that
    stopped reading for a while."""
    from mcaframe import Group

    root = Group("wide")
    root.add(WideSource("source"))
    plan = root.compile()
    live = Live(plan, port=0, max_rate_hz=None)
    steps = {
        "behind": [{"op": "subscribe", "topics": ["/wide/source"], "decode": False},
                   {"op": "wait_count", "topic": "/wide/source", "count": 1},
                   {"op": "pause", "ms": 1500}, {"op": "quiet", "ms": 700}],
        "keeping_up": [{"op": "subscribe", "topics": ["/wide/source"], "decode": False},
                       {"op": "sleep", "ms": 200}, {"op": "quiet", "ms": 700}],
    }
    clients, ids = {}, {}
    executor = Executor(plan, 1000.0, PacedSimClock(1.0), observers=[live], print_table=False,
                        handle_signals=False, log=lambda line: None)
    try:
        for name, client_steps in steps.items():
            clients[name] = subprocess.Popen(
                [node(), str(JS_DIR / "live_client.mjs"), live.url, json.dumps(client_steps)],
                cwd=JS_DIR, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            _wait_until(lambda: len(live.sent_per_client()) == len(ids) + 1, 30.0)
            ids[name] = next(c for c in live.sent_per_client() if c not in ids.values())
        executor.run(duration=1.0)
        outputs = {name: process.communicate(timeout=60) for name, process in clients.items()}
        sent = live.sent_per_client()
    finally:
        live.close()
        for process in clients.values():
            process.kill()
    received = {}
    for name, (out, err) in outputs.items():
        assert clients[name].returncode == 0, err
        received[name] = json.loads(out)["counts"].get("/wide/source", 0)
    assert sent[ids["keeping_up"]] == received["keeping_up"] > 500
    assert sent[ids["behind"]] == sent[ids["keeping_up"]]
    assert 0 < received["behind"] < sent[ids["behind"]]  # the SDK dropped the rest
