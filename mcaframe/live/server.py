"""Live: the operator's view of a running plan in Foxglove, over the Foxglove SDK's server.

An executor observer. Each cycle the loop thread only copies its partition's port elements into
a bounded ring (`taps.py`) when some client subscribes to one of that partition's topics, and
runs the operator's requests that wait for this partition's cycle boundary; a publisher thread
encodes and sends. A full ring drops the cycle and counts it (`stats()["dropped"]`); the loop
never waits for a client, and with no client subscribed it copies nothing.

What a client sees is what a recording holds: the same port topics, ros2msg schemas, element
names and channel metadata (taken from the recorder's own layout code), the partitions' clocks,
the JSON side topics (net firings and markings, failures, executor statistics, a module's side
topics such as CAN frames), `/mcaframe/parameters` for every parameter change and
`/mcaframe/operator` for every operator request and its answer. Module parameters are Foxglove
parameters (`parameters.py`), operator requests Foxglove services (`services.py`).
"""

from __future__ import annotations

import sys
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from mcaframe.live.address import DEFAULT_HOST, DEFAULT_PORT, check_host, is_loopback
from mcaframe.live.commands import Command, CommandQueues
from mcaframe.live.errors import LiveError
from mcaframe.live.json_topics import JsonTopics
from mcaframe.live.parameters import ParameterBridge
from mcaframe.live.services import OPERATOR_TOPIC, OperatorServices, coordination_modules
from mcaframe.live.taps import LiveTap
from mcaframe.log.failures import (
    FAILURE_SCHEMA,
    FAILURE_SCHEMA_NAME,
    FAILURES_TOPIC,
    FailureMarks,
)
from mcaframe.log.recorder import (
    CLOCK_SCHEMA,
    CLOCK_SCHEMA_NAME,
    CLOCK_TOPIC_PREFIX,
    DEFAULT_GRANULARITY,
    PARAMETERS_TOPIC,
    Recorder,
    clock_channel_metadata,
    parameter_change_record,
    port_channel_metadata,
    port_layouts,
)
from mcaframe.log.schema import CDR_HEADER
from mcaframe.log.timebase import SIM_EPOCH_NS, TimeBase, clock_kind

if TYPE_CHECKING:
    from mcaframe.coordination import CoordinationModule
    from mcaframe.executor import Executor
    from mcaframe.partition import Partition
    from mcaframe.plan import Plan

STATS_TOPIC = "/mcaframe/stats"
# Cycles a second each partition sends by default: what a person can follow in a plot or a 3D
# view (Foxglove draws at most at the display's rate); every cycle costs the loop's process
# one SDK call per topic, so a 1 kHz plan sent in full takes a core's worth of GIL time from it.
# The recording keeps every cycle; `max_rate_hz=None` (`--live-rate full`) sends every cycle.
DEFAULT_RATE_HZ = 50.0
# Messages the SDK queues for one client; when a client reads slower than that, the SDK drops
# its oldest queued messages without telling (foxglove-sdk's send_lossy). `sent_per_client`
# says what the live view handed over for each client, so a client's loss is that minus what
# it received.
SDK_BACKLOG = 1024
_SLICE_MESSAGES = 16
_IDLE_WAKE_S = 0.25  # the publisher's own period when no cycle wakes it


def load_sdk() -> Any:
    """The Foxglove SDK, or a LiveError saying how to install it."""
    try:
        import foxglove
        import foxglove.websocket  # noqa: F401 - the server half of the SDK
    except ImportError:
        raise LiveError("the live view needs the Foxglove SDK: pip install 'mcaframe[live]' "
                        "(foxglove-sdk)") from None
    return foxglove


def start_server(foxglove: Any, host: str, port: int, **options: Any) -> Any:
    """The SDK's server on host:port, or a LiveError naming the address and why not."""
    try:
        return foxglove.start_server(host=host, port=port, **options)
    except Exception as error:  # noqa: BLE001 - the SDK raises RuntimeError and others
        raise LiveError(f"the live view cannot listen on {host}:{port}: {error} (another "
                        "live view on this port? --live PORT picks another, 0 a free one)") \
            from None


class Live:
    """Serve `plan` to Foxglove on ws://host:port while an executor runs it (an observer).

    host: loopback unless `allow_any_address` (see address.py). port 0 picks a free port
      (`live.port`). readonly: parameters can be read, not set, and no operator service is
      offered. recorder: the run's Recorder, if any: operator requests are logged there too
      (parameter changes it logs itself). queue_cycles: rows each partition's ring holds for
      the publisher. publish_period_s: how often the publisher sends what is queued.
      max_rate_hz: send at most this many cycles a second per partition, on the cycle grid
      (default DEFAULT_RATE_HZ; None: every cycle; the recording always has every cycle); the
      cycles between are counted in `stats()["decimated"]`. start_epoch: where log times
      start without a recorder ("auto", "wall" or ns, as `Recorder`'s); with one, its own.
    """

    def __init__(self, plan: Plan, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, *,
                 granularity: str = DEFAULT_GRANULARITY, readonly: bool = False,
                 allow_any_address: bool = False, recorder: Recorder | None = None,
                 queue_cycles: int = 1024, json_queue: int = 4096,
                 publish_period_s: float = 0.02, stats_period_s: float = 1.0,
                 answer_timeout_s: float = 5.0, max_rate_hz: float | None = DEFAULT_RATE_HZ,
                 start_epoch: str | int = "auto", name: str = "mcaframe") -> None:
        check_host(host, allow_any_address)
        if queue_cycles < 1 or json_queue < 1:
            raise LiveError(f"queue sizes must be >= 1 (got queue_cycles={queue_cycles}, "
                            f"json_queue={json_queue})")
        if not publish_period_s > 0:
            raise LiveError(f"publish_period_s must be > 0 (got {publish_period_s!r})")
        if max_rate_hz is not None and not max_rate_hz > 0:
            raise LiveError(f"max_rate_hz must be > 0 or None (got {max_rate_hz!r})")
        foxglove = load_sdk()
        from foxglove.websocket import Capability

        self._fg = foxglove
        self.plan = plan
        self.host = host
        self.readonly = bool(readonly)
        self.recorder = recorder
        self.publish_period_s = float(publish_period_s)
        self.max_rate_hz = max_rate_hz
        self.stats_period_s = float(stats_period_s)
        self.structure = plan.structure()
        # log time = start epoch + run time, from the recorder's TimeBase when the run is
        # recorded (so the stream and the log of one run carry the same times), else from one
        # of its own with the recorder's rules (timebase.py); fixed when the run starts
        self.time_base = TimeBase(start_epoch)
        self.epoch0_ns = SIM_EPOCH_NS
        self._executor: Executor | None = None
        self._context = foxglove.Context()
        self._lock = threading.Lock()
        self.json = JsonTopics(foxglove, self._context, json_queue, self.epoch0_ns, plan,
                               self.structure)
        self.published = 0
        self.publisher_cpu_s = 0.0  # CPU time of the publisher thread (the benchmark reports it)
        self._parameter_updates: deque[list] = deque()
        self._closed = False
        self._stopping = False
        self.commands = CommandQueues(list(plan.partitions), answer_timeout_s, self._running)
        self._taps: dict[str, LiveTap] = {}
        self._tap_of: dict[int, LiveTap] = {}
        self._channels: dict[str, list[Any]] = {}
        self._subscribers: dict[int, int] = {}  # channel id -> clients subscribed
        # what was handed to the SDK for each client (the SDK drops a slow client's oldest
        # messages without telling): channel id -> messages logged on it; per client, the
        # channel's count when it subscribed, and what its ended subscriptions got
        self._sent_on: dict[int, int] = {}
        self._client_marks: dict[int, dict[int, int]] = {}
        self._client_sent: dict[int, int] = {}
        self._tap_of_channel: dict[int, LiveTap] = {}
        self._clock_channels: dict[str, Any] = {}
        layouts = port_layouts(plan, self.structure, granularity)
        for partition in plan.partitions:
            mine = [lay for lay in layouts if lay.container == partition]
            self._taps[partition] = LiveTap(partition, mine, plan.buffer, queue_cycles,
                                            max_rate_hz)
            self._channels[partition] = [self._port_channel(lay) for lay in mine]
            self._clock_channels[partition] = self._channel(
                f"{CLOCK_TOPIC_PREFIX}{partition}", "cdr",
                self._schema(CLOCK_SCHEMA_NAME, "ros2msg", CLOCK_SCHEMA.encode()),
                clock_channel_metadata())
            for channel in self._channels[partition] + [self._clock_channels[partition]]:
                self._tap_of_channel[channel.id()] = self._taps[partition]
        self.json.add_json_topic(FAILURES_TOPIC, FAILURE_SCHEMA_NAME, FAILURE_SCHEMA)
        # module failures: the recording's records, and NaN for the failed group's elements
        self._failures = FailureMarks(self.structure, plan.links,
                                      {name: tap.layouts for name, tap in self._taps.items()})
        self.parameters = ParameterBridge(self)
        self.services = None if self.readonly else OperatorServices(self)
        capabilities = [Capability.Parameters, Capability.Time]
        if self.services is not None:
            capabilities.append(Capability.Services)
        self.server = start_server(
            foxglove, host, port, name=name, context=self._context,
            capabilities=capabilities, server_listener=_listener(self),
            supported_encodings=["json"], message_backlog_size=SDK_BACKLOG,
            services=self.services.sdk_services() if self.services is not None else None)
        self.port = self.server.port
        self._nets = coordination_modules(plan)
        self._firing_listeners = [(m, self._firing_listener(m)) for m in self._nets]
        for module, listener in self._firing_listeners:
            module.add_listener(listener)
        plan.add_parameter_listener(self._parameter_changed)
        sides = {id(leaf): side for leaf in plan.leaves
                 if (side := leaf.record_side_topics(self.json.as_recorder())) is not None}
        self._side_of = {name: [sides[id(m)] for m in p.modules if id(m) in sides]
                         for name, p in plan.partitions.items()}
        self._thread = threading.Thread(target=self._publisher, name="mcaframe-live",
                                        daemon=True)
        self._wake = threading.Event()
        # monotonic time from which a cycle may wake the publisher again
        self._next_pass = time.monotonic() + self.publish_period_s
        self._thread.start()

    # ---- channels ----------------------------------------------------------------------------
    def _schema(self, name: str, encoding: str, data: bytes) -> Any:
        return self._fg.Schema(name=name, encoding=encoding, data=data)

    def _channel(self, topic: str, encoding: str, schema: Any, metadata: dict[str, str]) -> Any:
        return self._fg.Channel(topic, schema=schema, message_encoding=encoding,
                                context=self._context, metadata=metadata)

    def _port_channel(self, layout: Any) -> Any:
        schema = self._schema(layout.schema_name, "ros2msg", layout.schema_text.encode())
        return self._channel(layout.topic, "cdr", schema, port_channel_metadata(layout))

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"ws://{host}:{self.port}"

    @property
    def topics(self) -> list[str]:
        """Every topic advertised so far (port topics, clocks, JSON topics)."""
        out = [layout.topic for tap in self._taps.values() for layout in tap.layouts]
        out += [channel.topic() for channel in self._clock_channels.values()]
        return out + list(self.json.channels)

    def log_json(self, topic: str, t: float, obj: Any) -> None:
        """A JSON message for the clients subscribed to `topic` (see json_topics.py)."""
        self.json.log_json(topic, t, obj)

    # ---- observer ----------------------------------------------------------------------------
    def on_start(self, executor: Executor) -> None:
        self._executor = executor
        if clock_kind(executor) == "simulated":  # a real clock has its t0 only once it runs
            self._resolve_time()

    def _resolve_time(self) -> None:
        """Fix the start epoch: the recorder's when there is one (the same object, resolved
        once for both), else the live view's own by the same rules."""
        base = self.recorder.time_base if self.recorder is not None else self.time_base
        base.resolve(self._executor)
        self.time_base = base
        self.epoch0_ns = self.json.epoch0_ns = base.start_epoch_ns

    def _running(self) -> bool:
        executor = self._executor
        return executor is not None and executor.running and not self._closed

    def on_cycle(self, partition: Partition, t_intended: float) -> None:
        """After each cycle (loop thread): the operator's requests due at this boundary, then
        this cycle's rows if anyone watches. Never waits."""
        tap = self._tap_of.get(id(partition))
        if tap is None:
            tap = self._tap_for(partition)
        queue = self.commands.queues[tap.name]
        if queue:
            self.commands.run_due(queue)
        for side in self._side_of[tap.name]:
            side.flush()
        if len(self.plan.errors) != self._failures.logged:
            frozen = self._failures.note(self.plan.errors, tap.name, t_intended, self.log_json)
            for name, columns in frozen.items():
                self._taps[name].frozen = columns
        if (tap.wanted and tap.push(partition, t_intended) or self.json.pending
                or self._parameter_updates) and time.monotonic() >= self._next_pass:
            # the publisher sends right after a cycle, while this partition sleeps: the SDK
            # holds the GIL in each call and its first send of a pass wakes the SDK's sender
            # thread (hundreds of µs on a loaded machine), which then falls into the slack
            self._next_pass = time.monotonic() + self.publish_period_s
            self._wake.set()

    def _tap_for(self, partition: Partition) -> LiveTap:
        tap = self._taps.get(partition.name)
        if tap is None:
            raise LiveError(f"partition '{partition.name}' is not part of the live plan "
                            f"(partitions: {', '.join(self._taps)})")
        self._resolve_time()  # the run has its t0 by its first cycle
        self._tap_of[id(partition)] = tap
        return tap

    def _firing_listener(self, module: CoordinationModule) -> Callable[[Any], None]:
        places = [place.name for place in module.net.places]

        def on_firing(firing: Any) -> None:
            marking = dict(zip(places, (int(n) for n in firing.marking.tokens), strict=True))
            self.json.log_firing(module.time.now, module.path, firing.name, firing.event,
                                 marking)
            self.json.log_marking(module.time.now, module.path, marking)

        return on_firing

    def _parameter_changed(self, module: Any, name: str, previous: Any) -> None:
        self.log_json(PARAMETERS_TOPIC, module.time.now,
                      parameter_change_record(module, name, previous))
        parameter = self.parameters.value_of(module, name)
        if parameter is not None:
            self._parameter_updates.append([parameter])

    def subscription_changed(self, channel_id: int, delta: int, client_id: int = 0) -> None:
        """A client (un)subscribed (SDK thread): the loop copies a partition's rows only
        while one of its channels has a subscriber."""
        with self._lock:
            marks = self._client_marks.setdefault(client_id, {})
            sent = self.json.sent_on.get(channel_id, 0) + self._sent_on.get(channel_id, 0)
            if delta > 0:
                marks[channel_id] = sent
                self.json.resend_latest(channel_id)
            elif channel_id in marks:
                self._client_sent[client_id] = (self._client_sent.get(client_id, 0)
                                                + sent - marks.pop(channel_id))
        tap = self._tap_of_channel.get(channel_id)
        if tap is None:
            return
        with self._lock:
            self._subscribers[channel_id] = max(0, self._subscribers.get(channel_id, 0) + delta)
            tap.wanted = any(self._subscribers.get(channel.id(), 0) > 0
                             for channel in self._channels[tap.name]
                             + [self._clock_channels[tap.name]])

    def now(self) -> float:
        """The run's time now (s since t0): the latest clock of any partition."""
        return max((p.time.now for p in self.plan.partitions.values()), default=0.0)

    def log_operator(self, record: dict) -> None:
        """One operator request and its answer: on `/mcaframe/operator`, and in the log."""
        t = self.now()
        self.log_json(OPERATOR_TOPIC, t, record)
        if self.recorder is not None and self.recorder.failure is None:
            try:
                self.recorder.log_json(OPERATOR_TOPIC, t, record)
            except Exception as error:  # noqa: BLE001 - a closed log must not fail the request
                print(f"mcaframe: warning: operator request not logged: {error}",
                      file=sys.stderr)

    def run_at_boundary(self, container: str, action: Callable[[], Any]) -> Any:
        """Run `action` in `container`'s thread between two of its cycles and return its
        result (or raise its error); directly when no run is going on."""
        return self.commands.run(container, Command(action))

    def stop_run(self, reason: str) -> None:
        executor = self._executor
        if executor is None or not executor.running:
            raise LiveError("no run is going on to stop")
        executor.stop(reason, safe_state=True)

    def publish_status(self, message: str, level: str = "error", key: str | None = None) -> None:
        from foxglove import StatusLevel

        levels = {"info": StatusLevel.Info, "warning": StatusLevel.Warning,
                  "error": StatusLevel.Error}
        self.server.publish_status(message, levels[level], key)

    # ---- publisher thread --------------------------------------------------------------------
    def _publisher(self) -> None:
        stats_due = time.monotonic() + self.stats_period_s
        while True:
            stopping = self._stopping
            # woken by a cycle with something to send (on_cycle); on its own only for what
            # other threads queue (statistics, a module's side topics outside the loop)
            self._wake.wait(max(self.publish_period_s, min(_IDLE_WAKE_S, self.stats_period_s)))
            self._wake.clear()
            started = time.thread_time()
            try:
                self._publish_pass()
                if time.monotonic() >= stats_due:
                    stats_due = time.monotonic() + self.stats_period_s
                    self._publish_stats()
            except Exception as error:  # noqa: BLE001 - the view degrades, the run goes on
                print(f"mcaframe: warning: live view publisher: {type(error).__name__}: "
                      f"{error}", file=sys.stderr)
            self.publisher_cpu_s += time.thread_time() - started
            if stopping:
                return

    def _publish_pass(self) -> None:
        latest = -1.0
        for name, tap in self._taps.items():
            channels = self._channels[name]
            clock = self._clock_channels[name]
            sinks = [channel.has_sinks() for channel in channels]
            clock_sinks = clock.has_sinks()
            taken, written = tap.pending()
            if written > taken:
                self._send_rows(tap, channels, sinks, clock, clock_sinks, taken, written)
                latest = max(latest, tap.times[(written - 1) % tap.capacity])
                tap.taken = written
        self.json.send_queued()
        while self._parameter_updates:
            self.server.publish_parameter_values(self._parameter_updates.popleft())
        if latest >= 0:
            self.server.broadcast_time(self.epoch0_ns + int(round(latest * 1e9)))

    def _send_rows(self, tap: LiveTap, channels: list, sinks: list[bool], clock: Any,
                   clock_sinks: bool, taken: int, written: int) -> None:
        """Encode and send rows [taken, written) of one ring (publisher thread). The SDK holds
        the GIL in each `log` call, so the GIL is handed back every _SLICE_MESSAGES messages:
        a loop thread waking up waits for one slice, never for a whole pass."""
        capacity = tap.capacity
        targets = [(channel, a, b) for channel, wanted, (a, b)
                   in zip(channels, sinks, tap.columns, strict=True) if wanted]
        if clock_sinks:
            targets.append((clock, *tap.clock_columns))
        if not targets:
            return
        slots = [k % capacity for k in range(taken, written)]
        times = [self.epoch0_ns + int(round(tap.times[slot] * 1e9)) for slot in slots]
        # one copy of the pass (the loop may refill the slots now), as bytes a cycle: a topic's
        # message is the CDR header and its columns' slice of those bytes (encode_cdr_rows'
        # layout), with no numpy call per topic
        cycles = [row.tobytes() for row in np.ascontiguousarray(tap.values[slots], dtype="<f8")]
        tap.taken = written
        budget = _SLICE_MESSAGES
        for channel, a, b in targets:
            first, last = 8 * a, 8 * b
            log = channel.base.log  # the SDK's channel itself: bytes, log time, sink
            for cycle, t_ns in zip(cycles, times, strict=True):
                log(CDR_HEADER + cycle[first:last], t_ns, None)
                budget -= 1
                if budget == 0:
                    budget = _SLICE_MESSAGES
                    time.sleep(0)  # hand the GIL to a waiting loop thread
            key = channel.id()
            self._sent_on[key] = self._sent_on.get(key, 0) + len(times)
        self.published += len(targets) * len(slots)

    def _publish_stats(self) -> None:
        if not self.json.wants(STATS_TOPIC) and STATS_TOPIC in self.json.channels:
            return
        document: dict[str, Any] = {"live": self.stats()}
        if self._executor is not None:
            document.update(self._executor.stats())
        self.json.log_stats(self.now(), document)

    # ---- reporting and end -------------------------------------------------------------------
    def sent_per_client(self) -> dict[int, int]:
        """Messages handed to the SDK for each client that subscribed so far (by client id):
        what it would have received had the SDK's backlog for it never overflowed."""
        with self._lock:
            out = dict(self._client_sent)
            for client, marks in self._client_marks.items():
                for channel_id, mark in marks.items():
                    now = self.json.sent_on.get(channel_id, 0) + self._sent_on.get(channel_id, 0)
                    out[client] = out.get(client, 0) + now - mark
        return out

    def stats(self) -> dict:
        """Messages sent, cycles and JSON messages dropped, clients' subscriptions so far."""
        return {
            "url": self.url,
            "published": self.published + self.json.sent,
            "copied": sum(tap.written for tap in self._taps.values()),
            "dropped": sum(tap.dropped for tap in self._taps.values()),
            "decimated": sum(tap.decimated for tap in self._taps.values()),
            "max_rate_hz": self.max_rate_hz,
            "dropped_json": self.json.dropped,
            "queued": sum(tap.written - tap.taken for tap in self._taps.values()),
            "sent_per_client": {str(k): v for k, v in sorted(self.sent_per_client().items())},
            "sdk_backlog": SDK_BACKLOG,
            "subscribed_partitions": sorted(n for n, tap in self._taps.items() if tap.wanted),
            "readonly": self.readonly,
        }

    def close(self) -> None:
        """Send what is queued, stop the server; safe to call twice."""
        if self._closed:
            return
        self.commands.close()
        self._stopping = True
        self.json.closed = True
        self._wake.set()
        self._thread.join(5.0)
        self._closed = True
        for module, listener in self._firing_listeners:
            module.remove_listener(listener)
        self.plan.remove_parameter_listener(self._parameter_changed)
        for sides in self._side_of.values():
            for side in sides:
                side.close()
        self.server.stop()

    def __enter__(self) -> Live:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def announce(live: Live) -> str:
    """The line a command prints when its live view is up."""
    warning = "" if is_loopback(live.host) else (
        "; WARNING: listening beyond loopback: anyone who reaches this address can "
        + ("watch the run" if live.readonly else "change parameters and stop the robot"))
    mode = ", read-only" if live.readonly else ""
    return (f"live view on {live.url}{mode} (Foxglove: Open connection -> Foxglove WebSocket "
            f"-> {live.url}){warning}")



def _listener(live: Live) -> Any:
    """The SDK's ServerListener: subscriptions decide what the loop copies, parameter requests
    go to the live view's ParameterBridge."""
    from foxglove.websocket import ServerListener

    class _Listener(ServerListener):
        def on_subscribe(self, client: Any, channel: Any) -> None:
            live.subscription_changed(channel.id, +1, client.id)

        def on_unsubscribe(self, client: Any, channel: Any) -> None:
            live.subscription_changed(channel.id, -1, client.id)

        def on_get_parameters(self, client: Any, param_names: list[str],
                              request_id: str | None = None) -> list[Any]:
            return live.parameters.get(list(param_names))

        def on_set_parameters(self, client: Any, parameters: list[Any],
                              request_id: str | None = None) -> list[Any]:
            return live.parameters.set(client.id, list(parameters))

    return _Listener()
