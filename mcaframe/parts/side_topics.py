"""Side topics across parts: what modules record beside their ports reaches the one log.

In one process the Recorder asks every module for its side recording
(`Module.record_side_topics`: a CAN driver's frames on `/can/<bus>`, the robot's `/tf`,
`/tf_static` and `/robot_description`, scenes, laser scans, the occupancy grid, the structure
image) and flushes them after each cycle. In a deployed run the module lives in another part
than the recorder, and only its own part has what the recording reads (the bus, the world's
state). So the part that runs a module hands it a `SideProxy` (the Recorder calls side
recordings use), flushes them after each of its cycles exactly as the Recorder would, and
sends what they wrote as one batch per cycle on `<prefix>/side/<part>` (`SideSender`). The
recording part writes every batch into its Recorder (`SideReceiver`): the same bytes at the
same log times as in one process; in lock-step each cycle's batches before the next cycle.

A batch is a sequence of records, each `<B kind, H topic length, d run time, I data length>`,
the topic (UTF-8), the data; the attachment is the part's `Stamp` (its cycle; FINAL after the
last flush of a closing run).
"""

from __future__ import annotations

import json
import logging
import struct
import threading
import time
from collections.abc import Callable, Iterable
from typing import Any

from mcaframe.log import json_schemas as js
from mcaframe.log.errors import LogError
from mcaframe.log.recorder import encode_frames
from mcaframe.log.timebase import TimeBase
from mcaframe.parts.messages import Stamp, decode_stamp, encode_stamp

log = logging.getLogger("mcaframe.parts")

FINAL = 2  # Stamp flag: the sender's last batch (its side recordings are closed)
ADD_TOPIC, ADD_JSON_TOPIC, MESSAGE, JSON, FRAMES = range(1, 6)
_RECORD = struct.Struct("<BHdI")
CLOSE_TIMEOUT_S = 10.0  # the recorder waits this long for every part's last batch
CYCLE_TIMEOUT_S = 20.0  # lock-step: a part whose batch of a cycle does not come in this long
SIDE_QUEUE = 4096  # real clock: batches waiting per sender (a second at 1 kHz, with room)
POLL_S = 0.005  # real clock, at the end: how often the recorder looks for the last batches


class SideProxy:
    """Stands in for the Recorder towards the side recordings of this part's modules: keeps
    what they write until `take()` (any thread may write: a structure image is drawn on a
    worker)."""

    def __init__(self, plan: Any):
        self.plan = plan
        self.structure = plan.structure()
        self.time_base = TimeBase("auto")
        self.executor: Any = None
        self._topics: dict[str, tuple[str, str, str, str]] = {}
        self._json_topics: set[str] = set()
        self._records: list[bytes] = []
        self._lock = threading.Lock()

    # -- what a side recording calls (the Recorder's names and meaning) ---------------------
    def add_topic(self, topic: str, schema_name: str, schema_text: str, *,
                  message_encoding: str = "cdr", schema_encoding: str = "ros2msg") -> None:
        declared = (schema_name, schema_text, message_encoding, schema_encoding)
        with self._lock:
            known = self._topics.get(topic)
            if known == declared:
                return
            if known is not None or topic in self._json_topics:
                raise LogError(f"topic '{topic}' is already declared with another schema "
                               f"({known[0] if known else 'JSON'})")
            self._topics[topic] = declared
        self._put(ADD_TOPIC, topic, 0.0, json.dumps(list(declared)).encode())

    def add_json_topic(self, topic: str, schema_name: str, schema: dict) -> None:
        with self._lock:
            if topic in self._json_topics:
                raise LogError(f"JSON topic '{topic}' is already declared")
            self._json_topics.add(topic)
        self._put(ADD_JSON_TOPIC, topic, 0.0, json.dumps([schema_name, schema]).encode())

    def log_message(self, topic: str, t: float, data: bytes) -> None:
        if topic not in self._topics:
            raise LogError(f"topic '{topic}' is not declared (add_topic first)")
        self._put(MESSAGE, topic, t, bytes(data))

    def log_json(self, topic: str, t: float, obj: Any) -> None:
        self._put(JSON, topic, t, js.encode(obj))

    def log_frames(self, t: float, frames: Iterable[Any], bus: str = "can0") -> None:
        self._put(FRAMES, bus, t, encode_frames(frames))  # the log's bytes: no work there

    def log_time_ns(self, t: float) -> int:
        """As the Recorder's: the run's start epoch (a simulated run: 2000-01-01) + t."""
        self.time_base.resolve(self.executor)
        return self.time_base.start_epoch_ns + int(round(t * 1e9))

    # -- the part's side ---------------------------------------------------------------------
    def _put(self, kind: int, topic: str, t: float, data: bytes) -> None:
        name = topic.encode()
        record = _RECORD.pack(kind, len(name), float(t), len(data)) + name + data
        with self._lock:
            self._records.append(record)

    def take(self) -> bytes:
        with self._lock:
            records, self._records = self._records, []
        return b"".join(records)


def replay_batch(recorder: Any, payload: bytes, source: str = "") -> int:
    """Write one batch into `recorder` (the recording part's Recorder); the records written."""
    count, offset = 0, 0
    while offset < len(payload):
        kind, size, t, length = _RECORD.unpack_from(payload, offset)
        offset += _RECORD.size
        topic = payload[offset:offset + size].decode()
        offset += size
        data = payload[offset:offset + length]
        offset += length
        if kind == ADD_TOPIC:
            name, text, message_encoding, schema_encoding = json.loads(data)
            recorder.add_topic(topic, name, text, message_encoding=message_encoding,
                               schema_encoding=schema_encoding)
        elif kind == ADD_JSON_TOPIC:
            name, schema = json.loads(data)
            recorder.add_json_topic(topic, name, schema)
        elif kind == MESSAGE:
            recorder.log_message(topic, t, data)
        elif kind == JSON:
            recorder.log_json(topic, t, json.loads(data))
        elif kind == FRAMES:
            recorder.log_encoded_frames(t, data, topic)
        else:
            raise LogError(f"a side batch{f' from part {source!r}' if source else ''} has a "
                           f"record of unknown kind {kind}")
        count += 1
    return count


class SideSender:
    """Executor observer in a part that runs modules while another part records: runs its
    modules' side recordings on a `SideProxy` and sends each cycle's batch. Place it after the
    part's `PartRuntime` (whose session it uses); it sends its last batch as the runtime
    closes."""

    def __init__(self, runtime: Any, plan: Any):
        self.runtime = runtime
        self.proxy = SideProxy(plan)
        local = runtime.local
        sides = {id(leaf): side for leaf in plan.leaves if leaf.path in local
                 and (side := leaf.record_side_topics(self.proxy)) is not None}
        self.sides = list(sides.values())
        self.by_partition = {name: [sides[id(m)] for m in partition.modules if id(m) in sides]
                             for name, partition in plan.partitions.items()}
        self._put: Callable[[bytes, bytes], None] | None = None
        self._cycle = -1
        self._closed = False
        runtime.before_close.append(self.close)
        runtime.after_barrier.append(self._send_first)

    def on_start(self, executor: Any) -> None:
        self.proxy.executor = executor

    def _send_first(self) -> None:
        """Real clock, before the first cycle: what the side recordings declared and wrote
        while setting up (topics, a robot description) goes now, not in the first cycle; after
        the start barrier, so the recording part's subscription has surely reached this part
        (its first samples came over the same link)."""
        self._send(0)

    def on_cycle(self, partition: Any, t_intended: float) -> None:
        if self.runtime.failure is not None:
            return
        for side in self.by_partition.get(partition.name, ()):
            side.flush()
        self._cycle = partition.cycle_count - 1
        self._send(0)

    def _send(self, flags: int) -> None:
        transport = self.runtime.transport
        if transport is None:
            return
        if self._put is None:
            self._put = transport.publisher(transport.key("side", self.runtime.part),
                                            express=self.runtime.lockstep)  # as the runtime
        payload = self.proxy.take()
        if not payload and not flags and not self.runtime.lockstep:
            return  # only lock-step waits for every cycle's batch: on the real clock, no put
        self._put(payload, encode_stamp(Stamp(self._cycle, 0.0, time.time_ns(), flags)))

    def close(self) -> None:
        """The side recordings' last flush (the stop hooks' frames too), sent as FINAL."""
        if self._closed:
            return
        self._closed = True
        for side in self.sides:
            side.close()
        self._send(FINAL)


class SideReceiver:
    """Executor observer in the recording part: writes every other part's side batches into
    `recorder`; in lock-step each cycle's batch of every part before the next cycle. Place it
    after the part's `PartRuntime`; it waits for the last batches as the runtime closes."""

    def __init__(self, runtime: Any, recorder: Any, senders: Iterable[str]):
        self.runtime = runtime
        self.recorder = recorder
        self.senders = tuple(senders)
        self.lockstep = runtime.lockstep
        self._batches: dict[str, list[tuple[Stamp, bytes]]] = {p: [] for p in self.senders}
        self._last: dict[str, int] = dict.fromkeys(self.senders, -1)
        self._final: set[str] = set()
        self._condition = threading.Condition()
        self._subscribed = False
        self._closed = False
        self._queues: list[Any] = []  # real clock: the batches wait in Zenoh's queues
        self.records = 0
        runtime.on_open.append(self._subscribe)  # before the senders can see this part alive
        runtime.before_close.append(self.close)

    def _subscribe(self, transport: Any) -> None:
        self._subscribed = True
        for part in self.senders:
            key = transport.key("side", part)
            if self.lockstep:  # the loop waits for each cycle's batch: woken by callbacks
                transport.subscribe(key, self._on_batch)
            else:  # no Python on Zenoh's threads: its receiving thread never waits for the
                # interpreter lock behind this part's loop, so no sender is slowed by it
                self._queues.append(transport.queue(key, SIDE_QUEUE))

    def _drain(self) -> None:
        for queue in self._queues:
            for key, payload, attachment in queue.drain():
                self._on_batch(key, payload, attachment)

    def _on_batch(self, key: str, payload: bytes, attachment: bytes) -> None:
        part = key.rsplit("/", 1)[-1]
        stamp = decode_stamp(attachment)
        with self._condition:
            self._batches.setdefault(part, []).append((stamp, payload))
            self._last[part] = max(self._last.get(part, -1), stamp.cycle)
            if stamp.flags & FINAL:
                self._final.add(part)
            self._condition.notify_all()

    def on_cycle(self, partition: Any, t_intended: float) -> None:
        if self.runtime.failure is not None:
            return
        cycle = partition.cycle_count - 1
        self._drain()
        if self.lockstep:
            self._wait(lambda: all(self._last[p] >= cycle or p in self._final
                                   for p in self.senders), CYCLE_TIMEOUT_S,
                       f"cycle {cycle}")
        self._write()

    def _wait(self, ready: Callable[[], bool], timeout_s: float, what: str) -> None:
        deadline = time.monotonic() + timeout_s
        while True:
            self._drain()
            with self._condition:
                if ready():
                    return
                left = deadline - time.monotonic()
                if left <= 0:
                    missing = [p for p in self.senders if p not in self._final]
                    log.warning("part '%s': no side topics of %s from part(s) %s within %g s",
                                self.runtime.part, what, ", ".join(missing), timeout_s)
                    return
                self._condition.wait(min(left, 0.5 if not self._queues else POLL_S))

    def _write(self) -> None:
        with self._condition:
            due = [(part, batch) for part in self.senders for batch in self._batches[part]]
            for part in self.senders:
                self._batches[part] = []
        for part, (_, payload) in due:
            if payload:
                self.records += replay_batch(self.recorder, payload, part)

    def close(self) -> None:
        """Every part's last batch (its stop hooks' frames), then nothing more (once: the
        runtime calls it before its session closes, the executor as an observer after)."""
        if self._closed:
            return
        self._closed = True
        if self.runtime.transport is not None and self._subscribed:
            self._wait(lambda: self._final >= set(self.senders) or not self._alive(),
                       CLOSE_TIMEOUT_S, "the run's end")
            self._drain()  # a last batch queued just before its sender's token ended
        self._write()

    def _alive(self) -> bool:
        """Some sender still may send (a dead part sends no last batch)."""
        return any(p not in self._final and self.runtime.is_alive(p) for p in self.senders)


def side_observers(runtime: Any, plan: Any, recorder: Any = None) -> list[Any]:
    """The observers that carry side topics to the recording part in a deployed run (after
    the part's runtime in the executor's list); none without a recording part."""
    if runtime.recording:
        senders = [p for p in plan.assignment.parts if p != runtime.part]
        return [SideReceiver(runtime, recorder, senders)] if recorder is not None else []
    if runtime.recorder_part is not None:
        return [SideSender(runtime, plan)]
    return []
