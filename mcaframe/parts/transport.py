"""The wire between parts: a Zenoh session in peer mode, and a dropping wrapper for tests.

Zenoh peers find each other by configuration, never by multicast: each part listens on its own
endpoint (`--listen tcp/127.0.0.1:7447`) and connects to the others' (`--connect
tcp/HOST:7447`); no router is needed. Keys live under one prefix per robot run, so two runs on
one network (or two test runs on one machine) never see each other's traffic. Puts are
reliable with congestion control BLOCK: a boundary sample is never dropped by Zenoh to make
room, so what a consumer misses is a real fault (a dead or late part), never silent loss. They
are not "express": `put` queues the sample and Zenoh's transmit thread sends what is queued
in one batch. An express put writes the socket itself: on loopback that ran the receiving
side's TCP work inside the 1 kHz loop (`put` p50 26 us and p99 0.4 ms each, against 4 us
queued, measured on a 2-core machine), while the delivery latency was no better.

Two ways to receive. `subscribe` and `watch` call Python on Zenoh's threads (zenoh-python
runs each callback on a Python thread of its own, which takes the GIL): fine for parts that
are not real time. `inbox` and `watch_inbox` keep the samples in a Zenoh (Rust) ring until
the caller takes them with `drain()`: a real-time part drains them on its loop thread at the
cycle boundary, so no other thread of its process runs Python and none can hold the GIL when
the loop wakes (a non-real-time thread holding the GIL, preempted by other load, would stall
the loop). `put` releases the GIL while Zenoh sends (zenoh-python's `wait` runs in
`allow_threads`).
"""

from __future__ import annotations

import json
import os
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from mcaframe.parts.errors import PartError

LIVELINESS_DEPTH = 256  # liveliness changes held between two drains (a ring: oldest go first)
DEFAULT_LEASE_MS = 1000  # a peer that stops answering is declared gone after about this long
KEY_CHARS = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-/.")


@dataclass(frozen=True)
class LinkConfig:
    """Where a part's Zenoh session listens and connects, and the key prefix of the run."""

    prefix: str = "mcaframe"
    listen: tuple[str, ...] = ()
    connect: tuple[str, ...] = ()
    lease_ms: int = DEFAULT_LEASE_MS

    def __post_init__(self) -> None:
        if not self.prefix or not set(self.prefix) <= KEY_CHARS or "//" in self.prefix \
                or self.prefix.startswith("/") or self.prefix.endswith("/"):
            raise PartError(f"key prefix {self.prefix!r}: use letters, digits, '_', '-', '.' "
                            "and single inner '/'")
        for endpoint in (*self.listen, *self.connect):
            if "/" not in endpoint:
                raise PartError(f"endpoint {endpoint!r} is not a Zenoh locator "
                                "(e.g. tcp/127.0.0.1:7447)")
        if self.lease_ms < 100:
            raise PartError(f"lease_ms must be at least 100 (got {self.lease_ms})")

    def zenoh_config(self) -> Any:
        import zenoh

        config = zenoh.Config()
        config.insert_json5("mode", '"peer"')
        config.insert_json5("scouting/multicast/enabled", "false")
        config.insert_json5("listen/endpoints", json.dumps(list(self.listen)))
        config.insert_json5("connect/endpoints", json.dumps(list(self.connect)))
        config.insert_json5("transport/link/tx/lease", str(int(self.lease_ms)))
        config.insert_json5("transport/link/tx/keep_alive", "4")
        return config


class Inbox:
    """Samples on one key expression, held by Zenoh until `drain()` takes them (no Python runs
    when they arrive). A ring of `depth`: when full, the oldest sample is dropped."""

    def __init__(self, subscriber: Any):
        self._subscriber = subscriber

    def drain(self) -> list[tuple[str, bytes, bytes]]:
        """Every held sample, oldest first, as (key, payload, attachment)."""
        out = []
        try_recv = self._subscriber.try_recv
        while (sample := try_recv()) is not None:
            attachment = sample.attachment
            out.append((str(sample.key_expr), sample.payload.to_bytes(),
                        attachment.to_bytes() if attachment is not None else b""))
        return out


class LivelinessInbox:
    """Liveliness changes on a key expression, held by Zenoh until `drain()` takes them."""

    def __init__(self, subscriber: Any, put_kind: Any):
        self._subscriber = subscriber
        self._put = put_kind

    def drain(self) -> list[tuple[str, bool]]:
        """Every held change, oldest first, as (key, alive)."""
        out = []
        try_recv = self._subscriber.try_recv
        while (sample := try_recv()) is not None:
            out.append((str(sample.key_expr), sample.kind == self._put))
        return out


class Transport:
    """A Zenoh session with what parts use: reliable publishers, callback or polled
    subscribers and liveliness tokens."""

    def __init__(self, config: LinkConfig):
        try:
            import zenoh
        except ImportError:
            raise PartError("parts need Zenoh: pip install 'mcaframe[parts]' "
                            "(the eclipse-zenoh package)") from None
        self._zenoh = zenoh
        self.config = config
        self._threads_before = _thread_ids()
        try:
            self.session = zenoh.open(config.zenoh_config())
        except zenoh.ZError as error:
            raise PartError(f"cannot open the Zenoh session (listen "
                            f"{list(config.listen)}, connect {list(config.connect)}): {error}"
                            ) from None
        self._keep: list[Any] = []
        self._lock = threading.Lock()

    def key(self, *parts: str) -> str:
        return "/".join((self.config.prefix, *parts))

    def publisher(self, key: str, *, express: bool = False) -> Callable[[bytes, bytes], None]:
        """`put(payload, attachment)` on `key`, reliable, blocking rather than dropping,
        batched by Zenoh's transmit thread (`express`: written at once by the caller, in
        order with the session's own declarations, e.g. the end of its liveliness token)."""
        zenoh = self._zenoh
        publisher = self.session.declare_publisher(
            key, congestion_control=zenoh.CongestionControl.BLOCK,
            reliability=zenoh.Reliability.RELIABLE, express=express)
        self._keep.append(publisher)

        def put(payload: bytes, attachment: bytes) -> None:
            publisher.put(payload, attachment=attachment)

        return put

    def subscribe(self, key: str, callback: Callable[[str, bytes, bytes], None]) -> None:
        """`callback(key, payload, attachment)` for every sample on `key` (Zenoh's thread)."""

        def on_sample(sample: Any) -> None:
            attachment = sample.attachment
            callback(str(sample.key_expr), sample.payload.to_bytes(),
                     attachment.to_bytes() if attachment is not None else b"")

        self._keep.append(self.session.declare_subscriber(key, on_sample))

    def inbox(self, key: str, depth: int = 1) -> Inbox:
        """The samples on `key`, the newest `depth` of them, kept until `Inbox.drain()`."""
        return self._held(key, depth, "inbox depth", self._zenoh.handlers.RingChannel)

    def queue(self, key: str, capacity: int) -> Inbox:
        """Every sample on `key`, kept in order until `Inbox.drain()` (at most `capacity`
        waiting: then Zenoh's receiving thread waits for room, and reliable senders with
        congestion control BLOCK with it; nothing is lost)."""
        return self._held(key, capacity, "queue capacity", self._zenoh.handlers.FifoChannel)

    def _held(self, key: str, size: int, what: str, channel: Any) -> Inbox:
        if size < 1:
            raise PartError(f"{what} for '{key}' must be at least 1 (got {size})")
        subscriber = self.session.declare_subscriber(key, channel(size))
        self._keep.append(subscriber)
        return Inbox(subscriber)

    def watch_inbox(self, key: str, depth: int = LIVELINESS_DEPTH) -> LivelinessInbox:
        """Liveliness changes on `key` (tokens already there too), kept until drained."""
        subscriber = self.session.liveliness().declare_subscriber(
            key, self._zenoh.handlers.RingChannel(depth), history=True)
        self._keep.append(subscriber)
        return LivelinessInbox(subscriber, self._zenoh.SampleKind.PUT)

    def token(self, key: str) -> None:
        """Declare this session alive at `key` until it closes (or its process dies)."""
        self._keep.append(self.session.liveliness().declare_token(key))

    def watch(self, key: str, on_change: Callable[[str, bool], None]) -> None:
        """`on_change(key, alive)` for liveliness tokens on `key`, those already there too."""
        zenoh = self._zenoh

        def on_sample(sample: Any) -> None:
            on_change(str(sample.key_expr), sample.kind == zenoh.SampleKind.PUT)

        self._keep.append(self.session.liveliness().declare_subscriber(key, on_sample,
                                                                       history=True))

    def prioritize_threads(self, priority: int) -> tuple[int, list[str]]:
        """SCHED_FIFO `priority` for Zenoh's threads (those started since this session opened;
        threads they start later inherit it): (threads set, refusals). Call it once the links
        are up (their threads exist then) and before any other thread of the process starts."""
        done, refused = 0, []
        for tid in sorted(_thread_ids() - self._threads_before):
            try:
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
                done += 1
            except ProcessLookupError:  # ended meanwhile
                continue
            except (OSError, ValueError) as error:
                refused.append(f"thread {tid}: {error}")
        return done, refused

    def close(self) -> None:
        with self._lock:
            if self.session.is_closed():
                return
            self._keep.clear()
            self.session.close()


class DroppingTransport(Transport):
    """A transport that loses chosen puts (`drop(key, count)` true: the count-th put on `key`
    is not sent): lost traffic on purpose, to show that a consumer notices it."""

    def __init__(self, config: LinkConfig, drop: Callable[[str, int], bool]):
        super().__init__(config)
        self._drop = drop
        self.dropped = 0

    def publisher(self, key: str, *, express: bool = False) -> Callable[[bytes, bytes], None]:
        put = super().publisher(key, express=express)
        count = [0]

        def maybe_put(payload: bytes, attachment: bytes) -> None:
            count[0] += 1
            if self._drop(key, count[0]):
                self.dropped += 1
                return
            put(payload, attachment)

        return maybe_put


def _thread_ids() -> set[int]:
    try:
        return {int(tid) for tid in os.listdir("/proc/self/task")}
    except OSError:  # no procfs: nothing to prioritize
        return set()


def endpoints(values: Sequence[str] | None) -> tuple[str, ...]:
    """Endpoints from repeated or comma-separated options."""
    out: list[str] = []
    for value in values or ():
        out.extend(v.strip() for v in value.split(",") if v.strip())
    return tuple(out)
