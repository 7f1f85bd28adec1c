"""The live view's JSON topics: net firings and markings, failures, statistics, parameter
changes, operator requests and a module's side topics (a CAN driver's frames).

It speaks the recorder's side-topic vocabulary (`add_json_topic`, `log_json`, `add_topic`,
`log_message`, `log_time_ns`, `log_frames`, `log_firing`, `log_marking`, `log_stats`, and
`plan` and `structure`), so a module's `record_side_topics` works with it as
with a Recorder, and the helpers are the recorder's own (one place defines each message). Any
thread may log; nothing is encoded unless a client subscribes to the topic, and a full queue
drops the message and counts it. The publisher thread sends the queue (`send_queued`).
"""

from __future__ import annotations

import json
import threading
from collections import deque
from typing import Any, cast

from mcaframe.live.errors import LiveError
from mcaframe.log import json_schemas as js
from mcaframe.log.recorder import Recorder

_ANY_OBJECT = {"type": "object"}


class JsonTopics:
    """JSON channels of one live view, created in its SDK context."""

    def __init__(self, foxglove: Any, context: Any, capacity: int, epoch0_ns: int,
                 plan: Any = None, structure: Any = None):
        self.plan = plan  # what a side recording may ask of its recorder, as of a Recorder
        self.structure = structure
        self._fg = foxglove
        self._context = context
        self._capacity = int(capacity)
        self._queue: deque[tuple[str, int, Any, bool]] = deque()
        self._schemas: dict[str, tuple[str, str, str, str]] = {}  # add_topic declarations
        self._lock = threading.Lock()
        self.channels: dict[str, Any] = {}
        self.epoch0_ns = epoch0_ns
        self.dropped = 0
        self.sent = 0
        self.sent_on: dict[int, int] = {}  # channel id -> messages logged on it
        # the latest message of each side topic (add_topic) and its channel, for a client
        # that subscribes later: a robot description or static transforms are sent once
        self._latest: dict[str, tuple[int, bytes]] = {}
        self._side_of_channel: dict[int, str] = {}
        self.closed = False
        self.firings = 0  # the recorder's log_firing counts on its owner

    def _create(self, topic: str, schema_name: str, schema: dict) -> Any:
        return self._fg.Channel(topic, schema=self._fg.Schema(
            name=schema_name, encoding="jsonschema", data=json.dumps(schema).encode()),
            message_encoding="json", context=self._context, metadata={"kind": "json"})

    def add_json_topic(self, topic: str, schema_name: str, schema: dict) -> None:
        """Declare a JSON topic with its JSON schema (as `Recorder.add_json_topic`)."""
        with self._lock:
            if topic in self.channels:
                raise LiveError(f"JSON topic '{topic}' is already declared in the live view")
            self.channels[topic] = self._create(topic, schema_name, schema)

    def channel(self, topic: str) -> Any:
        """The topic's channel, created with a bare object schema on first use."""
        channel = self.channels.get(topic)
        if channel is None:
            with self._lock:
                channel = self.channels.get(topic)
                if channel is None:
                    name = topic.strip("/").replace("/", ".") or "json"
                    channel = self.channels[topic] = self._create(topic, name, _ANY_OBJECT)
        return channel

    def wants(self, topic: str) -> bool:
        """Whether a client subscribes to `topic` now (one call into the SDK)."""
        channel = self.channels.get(topic)
        return channel is not None and channel.has_sinks()

    def _described(self, topic: str, t: float, obj: Any, schema: tuple[str, dict]) -> None:
        """A message on one of mcaframe's own JSON topics (as the recorder's): the topic
        gets its JSON schema when first used."""
        if topic not in self.channels:
            with self._lock:
                if topic not in self.channels:
                    self.channels[topic] = self._create(topic, *schema)
        self.log_json(topic, t, obj)

    def log_json(self, topic: str, t: float, obj: Any) -> None:
        """Queue a message for `topic`'s subscribers; never waits, encodes nothing for none."""
        if self.closed or not self.channel(topic).has_sinks():
            return
        self._enqueue(topic, t, obj, False)

    def _enqueue(self, topic: str, t: float, obj: Any, encoded: bool) -> None:
        if len(self._queue) >= self._capacity:
            self.dropped += 1
            return
        self._queue.append((topic, self.log_time_ns(t), obj, encoded))

    def log_time_ns(self, t: float) -> int:
        """Log time (ns) of run time t (as `Recorder.log_time_ns`, on the live view's epoch):
        header stamps inside side messages use it."""
        return self.epoch0_ns + int(round(t * 1e9))

    def add_topic(self, topic: str, schema_name: str, schema_text: str, *,
                  message_encoding: str = "cdr", schema_encoding: str = "ros2msg") -> None:
        """Declare a side topic with its own schema (as `Recorder.add_topic`); the same
        declaration again is a no-op, another schema for it is refused."""
        declared = (schema_name, schema_text, message_encoding, schema_encoding)
        with self._lock:
            known = self._schemas.get(topic)
            if known == declared:
                return
            if known is not None or topic in self.channels:
                raise LiveError(f"topic '{topic}' is already declared in the live view with "
                                f"another schema ({known[0] if known else 'JSON'})")
            self.channels[topic] = self._fg.Channel(topic, schema=self._fg.Schema(
                name=schema_name, encoding=schema_encoding, data=schema_text.encode()),
                message_encoding=message_encoding, context=self._context,
                metadata={"kind": "side"})
            self._schemas[topic] = declared
            self._side_of_channel[self.channels[topic].id()] = topic

    def log_message(self, topic: str, t: float, data: bytes) -> None:
        """One encoded message on a topic declared with `add_topic`, for its subscribers; the
        latest is kept for a client that subscribes later (`resend_latest`)."""
        if topic not in self._schemas:
            raise LiveError(f"topic '{topic}' is not declared in the live view (add_topic first)")
        data = bytes(data)
        self._latest[topic] = (self.log_time_ns(t), data)
        if self.closed or not self.channels[topic].has_sinks():
            return
        self._enqueue(topic, t, data, True)

    def resend_latest(self, channel_id: int) -> None:
        """A client subscribed to channel `channel_id` (SDK thread): a side topic's latest
        message goes out again, as a ROS latched topic's would, so a viewer that connects
        after the start still gets the robot description, the static transforms and the
        current scene (the channel's other subscribers get it twice: the same message)."""
        topic = self._side_of_channel.get(channel_id)
        if topic is None or self.closed or topic not in self._latest:
            return
        latest = self._latest[topic]
        if len(self._queue) >= self._capacity:
            self.dropped += 1
            return
        self._queue.append((topic, latest[0], latest[1], True))

    def as_recorder(self) -> Recorder:
        """The recorder's helpers use log_json alone: run on this object they log here."""
        return cast(Recorder, self)

    def log_frames(self, t: float, frames: Any, bus: str = "can0") -> None:
        """Raw CAN frames (as `Recorder.log_frames`), formatted only for a subscriber."""
        topic = f"/can/{bus}"
        if topic not in self.channels or self.wants(topic):
            Recorder.log_frames(self.as_recorder(), t, frames, bus)

    def log_firing(self, t: float, net_path: str, transition: str, event: str | None,
                   marking: dict | list | None = None) -> None:
        Recorder.log_firing(self.as_recorder(), t, net_path, transition, event, marking)

    def log_marking(self, t: float, net_path: str, marking: dict | list) -> None:
        Recorder.log_marking(self.as_recorder(), t, net_path, marking)

    def log_stats(self, t: float, stats: dict) -> None:
        Recorder.log_stats(self.as_recorder(), t, stats)

    @property
    def pending(self) -> bool:
        """Something waits to be sent."""
        return bool(self._queue)

    def send_queued(self) -> None:
        """Encode and send what is queued (publisher thread)."""
        queue = self._queue
        while queue:
            topic, t_ns, obj, encoded = queue.popleft()
            data = obj if encoded else js.encode(obj)  # as recorded: non-finite floats as null
            channel = self.channels[topic]
            channel.log(data, log_time=t_ns)
            self.sent += 1
            key = channel.id()
            self.sent_on[key] = self.sent_on.get(key, 0) + 1
