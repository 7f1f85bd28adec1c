"""One part of a deployed plan, running in this process, linked to the others over Zenoh.

Every process of a deployed robot builds and compiles the same group with the same deployment
(so every slot, link and order is the same everywhere), then runs only its own part: the other
parts' modules are played instead of run (`Plan.override_sources`: no calls, no hooks, no bus
opened). `PartRuntime` is the executor observer that links the part to the others at each
cycle boundary:

1. each local module that another part reads is published as its log message (the per-module
   CDR bytes of `mcaframe.log.schema`), key `<prefix>/data/<module path>`, stamped with the
   cycle, the cycle's end time and the wall clock (the attachment, `messages.py`);
2. a tick `<prefix>/tick/<part>` says the cycle is complete (and whether this part stops);
3. with `lockstep` (the simulated clock) the part waits for every other part's tick of the
   same cycle and that cycle's samples: one simulated clock for all, deterministic;
4. the received samples are written into the buffer (the producer's slots, a mirror, and the
   links' destinations): what the end-of-cycle copy does in one process;
5. each channel's age is judged against its bound; liveliness tokens (`<prefix>/alive/<part>`)
   tell a dead part at once, its channels are stale from then on;
6. a stop of any part stops all at the same cycle boundary.

Without lockstep (the real clock) the parts start together (`on_ready`: a ready token per
part, each waits for every peer's before its first cycle) and step 3 waits for nothing: the
latest sample arrived is what the consumer's next cycle reads, and a stale channel holds its
dependents (the local modules downstream of its consumers) in their safe state
(`Module.safe_state()`, the CAN drivers brake) for as long as it stays stale.

Where Python runs: on the real clock the samples, ticks and liveliness changes wait in Zenoh's
own (Rust) rings and the loop thread takes them at step 4 (`Transport.inbox`): no Python runs
on Zenoh's threads, so nothing but the loop takes the GIL in a real-time part (a thread that
holds the GIL while other load preempts it stalls the loop behind it). Lock-step waits for
each cycle's samples, so it keeps callbacks (they wake the waiting loop). A death is seen at
the first cycle boundary after Zenoh reports it.
"""

from __future__ import annotations

import json
import logging
import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from mcaframe.parts.boundary import BoundaryState, Channel, bind_monitors, channels
from mcaframe.parts.errors import PartError
from mcaframe.parts.messages import STOP, Stamp, decode_stamp, encode_stamp, payload_of
from mcaframe.parts.transport import Inbox, LinkConfig, LivelinessInbox, Transport

if TYPE_CHECKING:
    from mcaframe.executor import RealtimeConfig

log = logging.getLogger("mcaframe.parts")

START_TIMEOUT_S = 60.0  # every peer part must be up by then
CYCLE_TIMEOUT_S = 20.0  # lockstep: a peer that sends nothing for this long is gone
DEATH_GRACE_S = 0.5  # lockstep: a dead peer's last ticks may still be on their way
START_POLL_S = 0.01  # real clock: how often open() looks for the peers' liveliness tokens
WARM_RESEND_S = 0.1  # real clock, before the first cycle: first samples sent again this often
CLOSE_LINGER_S = 0.05  # real clock: Zenoh's transmit thread sends what is queued by then
LINK_PRIORITY = 1  # real-time parts: Zenoh's threads above ordinary load, below every loop


@dataclass
class _Incoming:
    """One remote module this part reads: its slots and its samples by cycle."""

    path: str
    producer: str
    indices: np.ndarray
    samples: dict[int, tuple[Stamp, bytes]] = field(default_factory=dict)
    latest: tuple[Stamp, bytes] | None = None
    stamp: Stamp | None = None  # of the sample in the buffer


@dataclass
class PartEvent:
    """Something the link saw: a part that appeared, died or went stale (for reports)."""

    kind: str  # "alive", "dead", "stale", "fresh"
    part: str
    cycle: int
    wall_ns: int
    detail: str = ""

    def to_dict(self) -> dict:
        return {"kind": self.kind, "part": self.part, "cycle": self.cycle,
                "wall_ns": self.wall_ns, "detail": self.detail}


@dataclass(frozen=True)
class PartSpec:
    """Which part this process runs and how it reaches the others."""

    name: str
    config: LinkConfig
    peers: tuple[str, ...] | None = None  # default: every other part that runs modules
    transport: Callable[[LinkConfig], Transport] = Transport
    recorder: str | None = None  # the recording part of the run, if one runs
    rate_hz: float | None = None  # on the real clock (lock-step runs every part at one rate)
    realtime: bool = False  # SCHED_FIFO, mlockall, ... on the real clock
    priority: int | None = None  # its loop's SCHED_FIFO priority (default: RealtimeConfig's)

    def realtime_config(self) -> RealtimeConfig:
        """What this part asks the OS for on the real clock (nothing unless `realtime`)."""
        from mcaframe.executor import RealtimeConfig

        if not self.realtime:
            return RealtimeConfig.off()
        return RealtimeConfig() if self.priority is None else RealtimeConfig(
            priority=self.priority)

    def runtime(self, plan, *, lockstep: bool) -> PartRuntime:
        return PartRuntime(plan, self.name, self.config, lockstep=lockstep, peers=self.peers,
                           transport=self.transport, recorder=self.recorder,
                           link_priority=LINK_PRIORITY if self.realtime and not lockstep
                           else None)


class PartRuntime:
    """Run part `part` of `plan` (compiled with a deployment) and link it to the others."""

    def __init__(self, plan, part: str, config: LinkConfig, *, lockstep: bool,
                 peers: Sequence[str] | None = None,
                 transport: Callable[[LinkConfig], Transport] = Transport,
                 start_timeout_s: float = START_TIMEOUT_S,
                 cycle_timeout_s: float = CYCLE_TIMEOUT_S,
                 safe_state_on_stale: bool = True, recorder: str | None = None,
                 on_sample: Callable[[str, bytes, int], None] | None = None,
                 link_priority: int | None = None):
        assignment = plan.assignment
        if assignment is None:
            raise PartError(f"the plan of '{plan.root.path}' has no deployment: compile it "
                            "with deployment=...")
        deployment = assignment.deployment
        self.recording = deployment.part(part).record  # an unknown part: DeploymentError
        if part not in assignment.parts and not self.recording:
            raise PartError(f"part '{part}' runs no module of '{plan.root.path}' (parts with "
                            f"modules: {', '.join(assignment.parts)})")
        if self.recording:
            recorder = part
        if recorder is not None and not deployment.part(recorder).record:
            raise PartError(f"part '{recorder}' of the deployment does not record")
        self.recorder_part = recorder
        self.on_sample = on_sample  # (module path, payload, taken ns): benchmarks time it
        # SCHED_FIFO of Zenoh's threads: a real-time part's samples must not wait behind
        # ordinary load in Zenoh's rx/tx threads (its consumers' bound is tens of ms), and a
        # priority below every loop's never delays a loop. None: leave them SCHED_OTHER.
        self.link_priority = link_priority
        self.plan = plan
        self.part = part
        self.config = config
        self.lockstep = lockstep
        everyone = [*assignment.parts, *([recorder] if recorder else [])]
        self.peers = tuple(peers) if peers is not None else tuple(
            p for p in everyone if p != part)
        self._make_transport = transport
        self.start_timeout_s = start_timeout_s
        self.cycle_timeout_s = cycle_timeout_s
        self.safe_state_on_stale = safe_state_on_stale
        part_of = assignment.part_of_path
        self.local = frozenset(leaf.path for leaf in plan.leaves if part_of[leaf.path] == part)
        plan.override_sources([leaf for leaf in plan.leaves if leaf.path not in self.local], {},
                              copy_inputs=self.recording)
        self.state = BoundaryState(plan, part)
        self.state.add_listener(self._on_staleness)
        self.monitors = bind_monitors(plan, self.state, wall=not lockstep)
        every = channels(plan)
        slots = _module_slots(plan)
        self.outgoing: list[tuple[str, np.ndarray]] = []
        sent = [leaf.path for leaf in plan.leaves if leaf.path in self.local] if recorder \
            else _unique(m for c in every if c.producer == part for m in c.modules)
        for path in sent:  # with a recorder in the run, every module goes out
            self.outgoing.append((path, slots[path]))
        self.incoming: dict[str, _Incoming] = {}
        for channel in self.state.channels:
            for path in channel.modules:
                self.incoming.setdefault(path, _Incoming(path, channel.producer, slots[path]))
        if self.recording:  # the recorder mirrors every module, and the groups' views of them
            for leaf in plan.leaves:
                self.incoming[leaf.path] = _Incoming(leaf.path, str(part_of[leaf.path]),
                                                     slots[leaf.path])
        # the recorder also does every part's end-of-cycle copies across boundaries, so the
        # consumers' inputs are logged as one process logs them
        self._all_channels = every if self.recording else []
        views = [lk for lk in plan.layout.links if lk.phase == "view"] if self.recording else []
        self._view_src = np.array([lk.src for lk in views], dtype=np.intp)
        self._view_dst = np.array([lk.dst for lk in views], dtype=np.intp)
        self.log = None  # the recorder part's Recorder: firings from the net's part go in it
        self._firings: list[dict] = []
        self._firing_put: Callable[[bytes, bytes], None] | None = None
        self.dependents = _dependents(plan, self.state.channels, self.local)
        held = sorted({path for paths in self.dependents.values() for path in paths})
        self._modules = {path: plan.find(path) for path in held}  # no lookups in the loop
        self.events: list[PartEvent] = []
        # per producer part: module samples that a newer one replaced before this part's
        # boundary took them (the real clock with a faster producer; for the recording part:
        # module samples the log does not hold)
        self.superseded: dict[str, int] = {}
        self.failure: str | None = None
        self.cycles = 0
        self.stopped_by: str | None = None
        self._ticks: dict[str, tuple[Stamp, str]] = {}
        self._alive: set[str] = set()
        self._dead: set[str] = set()
        self._died_at: dict[str, float] = {}
        self._gone: set[str] = set()  # lock-step: token ended, last tick perhaps still coming
        self._condition = threading.Condition()
        self._transport: Transport | None = None
        self._executor = None
        self._puts: list[Callable[[bytes, bytes], None]] = []
        self._tick_put: Callable[[bytes, bytes], None] | None = None
        self._buffer = plan.buffer
        # what rides on this part's session (mcaframe.parts.side_topics): called once it is open
        # (before this part declares itself alive) and before it closes
        self.on_open: list[Callable[[Transport], None]] = []
        self.before_ready: list[Callable[[], None]] = []  # real clock, before the barrier
        self.after_barrier: list[Callable[[], None]] = []  # real clock, before the 1st cycle
        self.before_close: list[Callable[[], None]] = []
        self.polled = not lockstep  # real clock: the loop thread drains Zenoh's rings
        self.link_threads = 0  # Zenoh threads given link_priority
        self._inboxes: list[tuple[Inbox, Callable[[str, bytes, bytes], None]]] = []
        self._alive_inbox: LivelinessInbox | None = None
        self._ready_inbox: LivelinessInbox | None = None
        self.start_wait_ms: float | None = None  # real clock: how long the start barrier waited

    # -- set-up ----------------------------------------------------------------------------
    def open(self) -> None:
        """Open the session, subscribe, declare this part alive, wait for every peer."""
        transport = self._transport = self._make_transport(self.config)
        keys = [(transport.key("data", path), self._on_data) for path in self.incoming]
        keys += [(transport.key("tick", peer), self._on_tick) for peer in self.peers]
        for key, handler in keys:
            if self.polled:  # only the latest of each matters on the real clock
                self._inboxes.append((transport.inbox(key, depth=1), handler))
            else:
                transport.subscribe(key, handler)
        # lock-step (a simulation) sends at once: a part's last tick then cannot be overtaken
        # by the end of its liveliness token; a real-time loop only queues (transport.py)
        express = self.lockstep
        self._puts = [transport.publisher(transport.key("data", path), express=express)
                      for path, _ in self.outgoing]
        self._tick_put = transport.publisher(transport.key("tick", self.part), express=express)
        if self.recording:
            transport.subscribe(transport.key("firing"), self._on_firing)
        elif self.recorder_part is not None:
            self._publish_firings(transport)
        for hook in self.on_open:
            hook(transport)
        if self.polled:
            self._alive_inbox = transport.watch_inbox(transport.key("alive", "*"))
            self._ready_inbox = transport.watch_inbox(transport.key("ready", "*"))
        else:
            transport.watch(transport.key("alive", "*"), self._on_alive)
        transport.token(transport.key("alive", self.part))
        deadline = time.monotonic() + self.start_timeout_s
        while True:
            self._poll()
            with self._condition:
                if set(self.peers) <= self._alive:
                    break
                if self._executor is not None and self._executor.stopping:
                    raise PartError(f"stopped ({self._executor.stop_reason}) before every "
                                    "part came up")
                left = deadline - time.monotonic()
                if left <= 0 or self._dead & set(self.peers):
                    missing = sorted(set(self.peers) - self._alive)
                    raise PartError(f"part '{self.part}': part(s) {', '.join(missing)} did not "
                                    f"come up within {self.start_timeout_s:g} s (prefix "
                                    f"'{self.config.prefix}', connect "
                                    f"{list(self.config.connect)})")
                if not self.polled:
                    self._condition.wait(min(left, 0.1))
            if self.polled:
                time.sleep(min(left, START_POLL_S))
        if self.lockstep:
            time.sleep(0.2)  # the peers' subscriptions reach us with their tokens; margin
        if self.link_priority is not None:  # the links are up: their threads exist now
            done, refused = transport.prioritize_threads(self.link_priority)
            for reason in refused:
                log.warning("part '%s': Zenoh thread SCHED_FIFO %d refused (%s); SCHED_OTHER",
                            self.part, self.link_priority, reason)
            self.link_threads = done

    def on_start(self, executor) -> None:
        self._executor = executor
        if self._transport is None:
            try:
                self.open()
            except PartError as error:
                self._fail(str(error))

    def on_ready(self, executor) -> None:
        """Real clock: warm the links, then the start barrier.

        Each part first sends every outgoing module's value before its first cycle (cycle
        -1: what a one-cycle delay gives the consumer's cycle 0 in one process) and the
        side topics recorded so far, and takes those of its producers: a link's first
        samples (routes matched, buffers allocated, a large first side batch) take tens of
        milliseconds, which in the run would make channels stale and brake the drivers.
        A part's set-up after `open()` (memory locking, scheduling, the container threads)
        takes from milliseconds to a second, so each part then declares a ready token and
        waits for every peer's; all choose their t0 within the token's transit time."""
        if self.lockstep or self.failure is not None or self._transport is None:
            return
        transport = self._transport
        waiting_since = time.monotonic()
        deadline = waiting_since + self.start_timeout_s
        for hook in self.before_ready:
            hook()
        # sent again now and then while waiting: a sample put before a peer's subscription
        # reached this part would not reach that peer, and it would wait for it in vain
        sent_at = -math.inf
        warm: set[str] = set()
        ready: set[str] = set()
        assert self._ready_inbox is not None
        while True:
            if time.monotonic() - sent_at >= WARM_RESEND_S:
                self._send_first_samples()
                sent_at = time.monotonic()
            self._poll()
            if not ready and self._warm(warm):
                transport.token(transport.key("ready", self.part))
                ready.add(self.part)
            if ready:
                for key, up in self._ready_inbox.drain():
                    if up:
                        ready.add(key.rsplit("/", 1)[-1])
                if set(self.peers) <= ready:
                    break
            what = "did not finish their set-up" if ready else "sent no first samples"
            missing = sorted(set(self.peers) - ready) if ready else None
            if self._not_starting(executor, deadline, what, missing):
                return
            time.sleep(START_POLL_S / 10)
        for hook in self.after_barrier:
            hook()
        self._apply(-1)
        self.start_wait_ms = round((time.monotonic() - waiting_since) * 1e3, 3)

    def _send_first_samples(self) -> None:
        """Every outgoing module's value before the first cycle, as cycle -1."""
        stamp = encode_stamp(Stamp(-1, 0.0, time.time_ns(), 0))
        for put, (_, indices) in zip(self._puts, self.outgoing, strict=True):
            put(payload_of(self._buffer, indices), stamp)

    def _warm(self, warm: set[str]) -> bool:
        """Whether a first sample of every module this part reads has come (`warm` collects
        their paths)."""
        with self._condition:
            warm.update(p for p, item in self.incoming.items() if item.latest is not None)
        return len(warm) == len(self.incoming)

    def _not_starting(self, executor, deadline: float, what: str,
                      missing: Sequence[str] | None = None) -> bool:
        """Before the first cycle: True (after failing the run if so) when a peer died, the
        run is stopping or `deadline` passed."""
        with self._condition:
            dead = sorted(self._dead & set(self.peers))
        if dead:
            self._fail(f"part(s) {', '.join(dead)} died before the first cycle")
            return True
        if executor.stopping:
            return True
        if time.monotonic() > deadline:
            if missing is None:
                missing = sorted({self.incoming[p].producer for p in self.incoming
                                  if self.incoming[p].latest is None})
            self._fail(f"part(s) {', '.join(missing)} {what} within "
                       f"{self.start_timeout_s:g} s")
            return True
        return False

    # -- the cycle boundary ----------------------------------------------------------------
    def on_cycle(self, partition, t_intended: float) -> None:
        if self.failure is not None or self._transport is None:
            return
        cycle = partition.cycle_count - 1
        t_end = t_intended + partition.time.period
        wall = time.time_ns()
        stopping = self._executor is not None and self._executor.stopping
        stamp = encode_stamp(Stamp(cycle, t_intended, wall, STOP if stopping else 0))
        buffer = self._buffer
        for put, (_, indices) in zip(self._puts, self.outgoing, strict=True):
            put(payload_of(buffer, indices), stamp)
        reason = (self._executor.stop_reason or "stopped") \
            if stopping and self._executor is not None else ""
        assert self._tick_put is not None
        self._tick_put(reason.encode(), stamp)
        self.cycles = cycle + 1
        if self.lockstep and not self._wait_for(cycle):
            return
        self._poll()
        self._apply(cycle)
        # in lock-step a part gone after its last cycle is an end, not a fault (a fault there
        # fails the wait above)
        dead = frozenset(self._dead) if not self.lockstep else frozenset()
        self.state.check(t_end, wall=not self.lockstep, dead=dead)
        if self.safe_state_on_stale and not self.lockstep:
            self._hold_safe()
        if self.recording:
            self._log_firings(cycle)
        self._pass_on_stop(cycle)

    def _wait_for(self, cycle: int) -> bool:
        """Lockstep: every peer's tick of `cycle` and every sample of it; False on failure."""
        deadline = time.monotonic() + self.cycle_timeout_s
        with self._condition:
            while True:
                if self._complete(cycle):
                    return True
                dead = self._dead & set(self.peers)
                # a token's end can overtake the last ticks: give them a moment
                if dead and time.monotonic() - max(self._died_at[p] for p in dead) > DEATH_GRACE_S:
                    self._fail(f"part(s) {', '.join(sorted(dead))} died before cycle {cycle} "
                               "(lock-step needs every part)")
                    return False
                left = deadline - time.monotonic()
                if left <= 0:
                    late = [p for p in self.peers if self._ticks.get(p, (None,))[0] is None
                            or self._ticks[p][0].cycle < cycle]
                    self._fail(f"no cycle {cycle} from part(s) {', '.join(late) or '?'} within "
                               f"{self.cycle_timeout_s:g} s")
                    return False
                self._condition.wait(min(left, 0.5))

    def _complete(self, cycle: int) -> bool:
        for peer in self.peers:
            tick = self._ticks.get(peer)
            if tick is None or tick[0].cycle < cycle:
                return False
        return all(cycle in item.samples for item in self.incoming.values())

    def _apply(self, cycle: int) -> None:
        """Write the samples into the buffer and stamp the channels (under the lock)."""
        buffer = self._buffer
        with self._condition:
            for item in self.incoming.values():
                if self.lockstep:
                    chosen = item.samples.pop(cycle, None)
                    for old in [c for c in item.samples if c < cycle]:
                        del item.samples[old]
                else:
                    chosen, item.latest = item.latest, None
                if chosen is None:
                    continue
                stamp, payload = chosen
                buffer[item.indices] = np.frombuffer(payload, dtype="<f8", offset=4)
                if item.stamp is not None and stamp.cycle > item.stamp.cycle + 1:
                    # real clock, a faster producer: cycles this part never saw
                    superseded = self.superseded
                    superseded[item.producer] = superseded.get(item.producer, 0) + (
                        stamp.cycle - item.stamp.cycle - 1)
                item.stamp = stamp
        for channel in self._all_channels:
            if channel.src.size:
                buffer[channel.dst] = buffer[channel.src]
        if self._view_src.size:
            buffer[self._view_dst] = buffer[self._view_src]
        for channel in self.state.channels:
            stamps = [s for p in channel.modules if (s := self.incoming[p].stamp) is not None]
            if len(stamps) != len(channel.modules):
                continue
            oldest = min(stamps, key=lambda s: s.cycle)
            sample = self.state.samples[channel.key]
            if oldest.cycle != sample.cycle:
                self.state.received(channel, oldest.cycle, oldest.t, oldest.wall_ns)
            if channel.src.size:
                buffer[channel.dst] = buffer[channel.src]

    def _hold_safe(self) -> None:
        stale = [c for c in self.state.channels if self.state.samples[c.key].stale]
        if not stale:
            return
        held: set[str] = set()
        for channel in stale:
            held.update(self.dependents.get(channel.key, ()))
        for path in sorted(held):
            module = self._modules[path]
            try:
                module.safe_state()
            except Exception as error:  # noqa: BLE001 - the others still go safe
                log.error("safe_state() of '%s' failed: %s", path, error)

    def _pass_on_stop(self, cycle: int) -> None:
        if self._executor is None or self._executor.stopping:
            return
        with self._condition:
            for peer, (stamp, reason) in self._ticks.items():
                if stamp.flags & STOP and (not self.lockstep or stamp.cycle == cycle):
                    self.stopped_by = peer
                    self._executor.stop(f"part '{peer}' stopped: {reason}")
                    return

    def _on_staleness(self, channel: Channel, stale: bool) -> None:
        sample = self.state.samples[channel.key]
        detail = f"{channel.key}: last sample from cycle {sample.cycle}"
        self._event("stale" if stale else "fresh", channel.producer, self.cycles, detail)

    def _publish_firings(self, transport: Transport) -> None:
        """Every firing of this part's nets goes to the recorder (as JSON, with its cycle)."""
        from mcaframe.coordination import CoordinationModule

        put = self._firing_put = transport.publisher(transport.key("firing"))
        for leaf in self.plan.leaves:
            if isinstance(leaf, CoordinationModule) and leaf.path in self.local:
                places = [place.name for place in leaf.net.places]

                def on_firing(firing, module=leaf, places=places) -> None:
                    marking = dict(zip(places, (int(n) for n in firing.marking.tokens),
                                       strict=True))
                    record = {"t": module.time.now, "cycle": module.time.cycle,
                              "net": module.path, "transition": firing.name,
                              "event": firing.event, "marking": marking}
                    put(json.dumps(record).encode(), b"")

                leaf.add_listener(on_firing)

    def _log_firings(self, cycle: int) -> None:
        with self._condition:
            due = [f for f in self._firings if f["cycle"] <= cycle]
            self._firings = [f for f in self._firings if f["cycle"] > cycle]
        if self.log is not None:
            for f in due:
                self.log.log_firing(f["t"], f["net"], f["transition"], f["event"],
                                    f["marking"])

    def _on_firing(self, key: str, payload: bytes, attachment: bytes) -> None:
        with self._condition:
            self._firings.append(json.loads(payload))

    # -- what arrives (Zenoh's threads in lock-step, the loop thread on the real clock) ------
    def _poll(self) -> None:
        """Real clock: take what waits in Zenoh's rings (liveliness first: a part that died
        after its last sample is dead at this boundary)."""
        if not self.polled:
            return
        if self._alive_inbox is not None:
            for key, alive in self._alive_inbox.drain():
                self._on_alive(key, alive)
        for inbox, handler in self._inboxes:
            for key, payload, attachment in inbox.drain():
                handler(key, payload, attachment)

    def part_of(self, path: str) -> str | None:
        """The part that runs the module at `path`."""
        return self.plan.assignment.part(path)

    def is_alive(self, part: str) -> bool:
        """Whether part `part`'s liveliness token is up (as this part last heard; on the real
        clock after taking the changes waiting in Zenoh's ring: after the loop, at close, no
        boundary takes them any more)."""
        if self.polled and self._alive_inbox is not None:
            for key, alive in self._alive_inbox.drain():
                self._on_alive(key, alive)
        with self._condition:
            return part in self._alive

    @property
    def transport(self) -> Transport | None:
        """The open Zenoh session of this part (None before `open()`)."""
        return self._transport

    def _on_data(self, key: str, payload: bytes, attachment: bytes) -> None:
        if self.on_sample is not None:
            self.on_sample(key[len(self.config.prefix) + len("/data/"):], payload,
                           time.monotonic_ns())
        path = key[len(self.config.prefix) + len("/data/"):]
        item = self.incoming.get(path)
        if item is None:
            return
        stamp = decode_stamp(attachment)
        with self._condition:
            if self.lockstep:
                item.samples[stamp.cycle] = (stamp, payload)
            else:
                item.latest = (stamp, payload)
            self._condition.notify_all()

    def _on_tick(self, key: str, payload: bytes, attachment: bytes) -> None:
        peer = key.rsplit("/", 1)[-1]
        with self._condition:
            self._ticks[peer] = (decode_stamp(attachment), payload.decode(errors="replace"))
            self._condition.notify_all()

    def _on_alive(self, key: str, alive: bool) -> None:
        peer = key.rsplit("/", 1)[-1]
        if peer == self.part:
            return
        with self._condition:
            if alive:
                self._alive.add(peer)
                self._dead.discard(peer)
            elif peer in self._alive:
                self._alive.discard(peer)
                self._dead.add(peer)
                self._died_at[peer] = time.monotonic()
            ended = not alive and self._ended(peer)
            gone_early = not alive and not ended and self.lockstep
            if gone_early:  # its last tick may still be on its way: judged at close
                self._gone.add(peer)
            self._condition.notify_all()
        if not gone_early:
            self._event("alive" if alive else "ended" if ended else "dead", peer, self.cycles)

    def _ended(self, peer: str) -> bool:
        """Whether a part whose token ended had finished: it said it stops, or (lock-step) it
        sent the tick of the last cycle (under the lock)."""
        tick = self._ticks.get(peer)
        return tick is not None and bool(
            tick[0].flags & STOP or self.lockstep and tick[0].cycle >= self.cycles - 1)

    def _judge_gone(self) -> None:
        """Lock-step, at the end: a token's end can overtake the part's last tick (it is
        judged once the run is over: the lock-step wait failed the run if a tick never came)."""
        with self._condition:
            judged = [(peer, self._ended(peer)) for peer in sorted(self._gone)]
            self._gone.clear()
        for peer, ended in judged:
            self._event("ended" if ended else "dead", peer, self.cycles)

    # -- end -------------------------------------------------------------------------------
    def _event(self, kind: str, part: str, cycle: int, detail: str = "") -> None:
        event = PartEvent(kind, part, cycle, time.time_ns(), detail)
        self.events.append(event)
        if kind in ("dead", "stale"):
            log.warning("part '%s': %s %s at cycle %d %s", self.part, part, kind, cycle, detail)

    def _fail(self, reason: str) -> None:
        self.failure = reason
        log.error("part '%s': %s", self.part, reason)
        if self._executor is not None:
            self._executor.stop(f"part '{self.part}': {reason}")

    def close(self) -> None:
        self._judge_gone()
        for hook in self.before_close:
            try:
                hook()
            except Exception as error:  # noqa: BLE001 - the session must still close
                log.error("part '%s': %s failed at close: %s", self.part, hook, error)
        if self._transport is not None:
            if self.polled:  # the last queued puts (the stopping tick) leave before the token
                time.sleep(CLOSE_LINGER_S)  # ends: the peers then see an end, not a death
            self._transport.close()

    def report(self) -> dict:
        return {"part": self.part, "local": sorted(self.local), "cycles": self.cycles,
                "recording": self.recording,
                "failure": self.failure,
                "stopped_by": self.stopped_by, "channels": self.state.summary(),
                "link_threads": self.link_threads, "start_wait_ms": self.start_wait_ms,
                "superseded": dict(sorted(self.superseded.items())),
                "events": [e.to_dict() for e in self.events]}


def part_priority(deployment, name: str, top: int | None = None) -> int | None:
    """Rate-monotonic across the deployment's real-time parts, as the executor ranks the
    containers of one process: the fastest part's loop at `top` (RealtimeConfig's default
    priority), each slower rate one less, so a slower real-time part (coordination at 100 Hz)
    never delays a faster one's wake-up. None for a part that is not real time."""
    from mcaframe.executor import RealtimeConfig

    part = deployment.part(name)
    if not part.realtime:
        return None
    top = RealtimeConfig().priority if top is None else top
    assert top is not None
    rate = part.rate_hz or 0.0
    faster = {p.rate_hz or 0.0 for p in deployment.parts if p.realtime and (p.rate_hz or 0.0)
              > rate}
    return max(1, top - len(faster))


def _unique(items) -> list:
    seen: dict = {}
    for item in items:
        seen.setdefault(item, None)
    return list(seen)


def _module_slots(plan) -> dict[str, np.ndarray]:
    """Each leaf's slots in message order: its non-empty vectors, si so ci co (contiguous)."""
    layout = plan.layout
    out = {}
    for index in layout.leaves:
        start = layout.offsets[index]["si"]
        out[layout.nodes[index].path] = np.arange(start, start + layout.width(index),
                                                  dtype=np.intp)
    return out


def _dependents(plan, incoming: Sequence[Channel], local: frozenset[str]
                ) -> dict[str, tuple[str, ...]]:
    """Per channel: its consumers and every local leaf downstream of them within the part."""
    layout = plan.layout
    downstream: dict[str, set[str]] = {}
    for link in layout.links:
        src = layout.nodes[layout.node_of_slot(link.src)]
        dst = layout.nodes[layout.node_of_slot(link.dst)]
        if src.path in local and dst.path in local and not src.is_group and not dst.is_group:
            downstream.setdefault(src.path, set()).add(dst.path)
    result = {}
    for channel in incoming:
        reached = set()
        todo = [p for p in channel.consumers if p in local]
        while todo:
            path = todo.pop()
            if path in reached:
                continue
            reached.add(path)
            todo.extend(downstream.get(path, ()))
        result[channel.key] = tuple(sorted(reached))
    return result
