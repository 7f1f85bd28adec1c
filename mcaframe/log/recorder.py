"""Recorder: every port vector of every module, every cycle, into one self-describing MCAP file.

The executor calls `on_cycle(partition, t_intended)` after each partition cycle. The loop thread
only copies the partition's recorded elements into the next row of a preallocated ring (one
prebuilt slice copy for a DFS-contiguous plan) and stores the clock (now, dt, missed, cycle) and
the intended time. Turning rows into MCAP happens per block of cycles (see mcap_file.py: a few
numpy assignments for the whole block, whatever the number of topics), either on a writer
thread (default) or inside the loop at flush time (`writer_thread=False`). Which
arrangement and which topic granularity are the defaults was decided by measurement: see
`mcaframe bench record` and mcaframe/log/README.md.

Crash safety: the log is written to `<path>.partial` (output.py: checked, locked) and renamed to
`path` by `close()` once the summary is written, so `path` only ever holds a complete log. Rows
reach the partial file at least every `flush_period_s` (wall clock) as a complete chunk plus its
indexes written with one write call; a kill loses at most that window and leaves the partial
file, readable up to its last chunk. `close()` also runs on normal interpreter exit and after
KeyboardInterrupt unwinds the run. The file writes happen on the writer thread, which never
receives KeyboardInterrupt, so a SIGINT cannot tear a chunk in half.

A failed write (disk full, I/O error) ends the recording: the next `on_cycle` raises
LogWriteError (the executor reports it and drops the recorder) and, with `on_error="stop"`,
stops the run; the partial file keeps what was written, and `report()` says how many seconds.
"""

from __future__ import annotations

import atexit
import json
import logging
import os
import sys
import threading
import time
import warnings
import weakref
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np

from mcaframe.log import json_schemas as js
from mcaframe.log import log_topic
from mcaframe.log import metadata as meta
from mcaframe.log.errors import LogError, LogWriteError, UnattachedRecorderWarning
from mcaframe.log.failures import FAILURE_SCHEMA, FAILURE_SCHEMA_NAME, FAILURES_TOPIC, FailureMarks
from mcaframe.log.mcap_file import BlockBuffer, BlockLayout, McapFileWriter
from mcaframe.log.output import LogOutput, OutputReport
from mcaframe.log.schema import GRANULARITIES, TopicLayout, topic_layouts
from mcaframe.log.timebase import TimeBase, clock_kind

if TYPE_CHECKING:
    from mcaframe.coordination import CoordinationModule
    from mcaframe.executor import Executor
    from mcaframe.module import Module, SideRecording
    from mcaframe.partition import Partition
    from mcaframe.petri.state import Firing
    from mcaframe.plan import Plan
    from mcaframe.structure import Structure

log = logging.getLogger("mcaframe.log")

DEFAULT_GRANULARITY = "group"
CLOCK_TOPIC_PREFIX = "/mcaframe/clock/"
CLOCK_FIELDS = ("now", "dt", "missed", "cycle")
CLOCK_SCHEMA = "".join(f"float64 {name}\n" for name in CLOCK_FIELDS)
CLOCK_SCHEMA_NAME = "mcaframe/msg/PartitionClock"
STATS_TOPIC = "/mcaframe/stats"
PARAMETERS_TOPIC = "/mcaframe/parameters"  # every parameter change, with time and origin
DEFAULT_COMPRESSION = "lz4"
_RING_BYTES = 8 << 20  # staging memory per partition; a full ring forces an in-loop flush


def _row_copiers(buffer: np.ndarray, index: np.ndarray, values: np.ndarray) -> list:
    """Per ring row, one call that copies buffer[index] into it (no view built per cycle):
    a slice copy for a contiguous index (the plan lays subtrees out contiguously), a few slice
    copies for a few runs, one np.take otherwise."""
    runs: list[list[int]] = []  # [row_start, buffer_start, length]
    for position, element in enumerate(index.tolist()):
        if runs and runs[-1][1] + runs[-1][2] == element:
            runs[-1][2] += 1
        else:
            runs.append([position, element, 1])
    copiers = []
    for row in values:
        if len(runs) == 1:
            a, b, n = runs[0]
            copiers.append(partial(np.copyto, row[a:a + n], buffer[b:b + n]))
        elif len(runs) <= 3:
            pairs = [(row[a:a + n], buffer[b:b + n]) for a, b, n in runs]
            copiers.append(partial(_copy_pairs, pairs))
        else:
            copiers.append(partial(np.take, buffer, index, None, row))
    return copiers


def _copy_pairs(pairs: Iterable[tuple[np.ndarray, np.ndarray]]) -> None:
    for dst, src in pairs:
        np.copyto(dst, src)


def _nothing() -> None:
    """Copier of a partition that records no elements."""



def encode_frames(frames: Iterable[Any]) -> bytes:
    """The JSON message of `/can/<bus>` (json_schemas.CAN_SCHEMA) for python-can Messages or
    (arbitration_id, data[, is_rx]) tuples: the bytes `log_frames` writes (`json.dumps` of
    `frames_object`), built as text, at half its cost: a part that runs the drivers encodes
    its frames in its loop."""
    out = []
    for frame in frames:
        if hasattr(frame, "arbitration_id"):
            ident, data = frame.arbitration_id, frame.data
            rx = getattr(frame, "is_rx", True)
        else:
            ident, data, *rest = frame
            rx = rest[0] if rest else True
        out.append(f'{{"id": {int(ident)}, "data": "{bytes(data).hex()}", '
                   f'"rx": {"true" if rx else "false"}}}')
    return ('{"frames": [' + ", ".join(out) + "]}").encode()


def frames_object(frames: Iterable[Any]) -> dict:
    """The `/can/<bus>` message as an object (see `encode_frames`)."""
    out = []
    for frame in frames:
        if hasattr(frame, "arbitration_id"):
            out.append({"id": int(frame.arbitration_id), "data": bytes(frame.data).hex(),
                        "rx": bool(getattr(frame, "is_rx", True))})
        else:
            ident, data, *rest = frame
            out.append({"id": int(ident), "data": bytes(data).hex(),
                        "rx": bool(rest[0]) if rest else True})
    return {"frames": out}

class _Tap:
    """Staging ring of one partition: the loop thread writes rows, the writer reads them."""

    def __init__(self, name: str, layouts: list[TopicLayout], channel_ids: list[int],
                 buffer: np.ndarray, clock_channel: int):
        self.name = name
        self.layouts = layouts
        columns, start = [], 0
        for layout in layouts:
            columns.append((start, start + len(layout.indices)))
            start += len(layout.indices)
        self.width = start
        index = (np.concatenate([lay.indices for lay in layouts]) if layouts
                 else np.zeros(0, dtype=np.int64))
        # the partition's clock as the modules saw it (now, dt, missed, cycle) rides along in
        # every row: replay then gives modules the recorded dt, not one derived from log time
        columns.append((start, start + len(CLOCK_FIELDS)))
        self.block = BlockLayout.build(channel_ids + [clock_channel], columns)
        self.capacity = int(max(64, min(65536, _RING_BYTES // max(1, self.block.row_bytes))))
        self.values = np.zeros((self.capacity, self.width + len(CLOCK_FIELDS)))
        self.clock_rows = [row[self.width:] for row in self.values]
        self.times: list[float] = [0.0] * self.capacity  # seconds; ns computed per block
        self.sequences: list[int] = [0] * self.capacity
        self.records = BlockBuffer(self.block, self.capacity)
        self.copiers = _row_copiers(buffer, index, self.values[:, :self.width]) \
            if self.width else [_nothing] * self.capacity
        self.written = 0  # rows produced (loop thread only)
        self.taken = 0  # rows turned into chunks (writer side only)
        self.kept_s: float | None = None  # log time of the last row safely in the file
        self.high_water = self.capacity // 2
        self.sides: list[SideRecording] = []  # its modules' side topics (record_side_topics)
        self.last_flush = time.monotonic()
        self.frozen_columns: np.ndarray | None = None  # NaN from a failure on (failures.py)


@dataclass(frozen=True)
class ChannelInfo:
    """One channel of a recording: its topic, encodings and schema, as written to the file."""

    topic: str
    message_encoding: str  # "cdr" or "json"
    schema_name: str  # "mcaframe/msg/Armar", "foxglove.Log", ...
    schema_encoding: str  # "ros2msg" or "jsonschema"
    schema: str  # the schema's text


class Recorder:
    """Observer that records a plan's port traffic (plus JSON side topics) to an MCAP file.

    Use as `with Recorder(path, plan) as rec:` or call `close()`; both finish the file.
    `path` is a file name or a LogOutput (checked earlier by a command). An existing file is
    only replaced with `overwrite=True`, and only once the new log is complete. `on_error`:
    "stop" (default) or "continue" the run when a write fails (see the module docstring).
    `side_topics(module)` says which modules may add their own topics (default: every one).
    `start_epoch`: where log times start, "auto" (the wall clock at t0 of a real-time run,
    2000-01-01 for a simulated one), "wall", or ns since the Unix epoch (timebase.py).
    """

    def __init__(self, path: str | LogOutput, plan: Plan, *, flush_period_s: float = 0.1,
                 config: dict | None = None, net_pnml: str | None = None,
                 granularity: str = DEFAULT_GRANULARITY, writer_thread: bool = True,
                 compression: str = DEFAULT_COMPRESSION, stats_period_s: float = 1.0,
                 watch_nets: bool = True, overwrite: bool = False,
                 on_error: str | None = None,
                 side_topics: Callable[[Module], bool] | None = None,
                 start_epoch: str | int | None = None) -> None:
        if granularity not in GRANULARITIES:
            raise LogError(f"unknown granularity '{granularity}' (choose from {GRANULARITIES})")
        if not flush_period_s > 0:
            raise LogError(f"flush_period_s must be > 0 (got {flush_period_s})")
        output = path if isinstance(path, LogOutput) else LogOutput(
            path, overwrite=overwrite, on_error=on_error or "stop")
        self.output = output
        self.on_error = on_error or output.on_error
        if self.on_error not in ("stop", "continue"):
            raise LogError(f"unknown on_error policy '{on_error}' (stop or continue)")
        self.path = str(output)
        self.plan = plan
        self.flush_period_s = float(flush_period_s)
        self.granularity = granularity
        # log time = start epoch + run time (timebase.py); the output's choice unless given
        self.time_base = TimeBase(output.start_epoch if start_epoch is None else start_epoch)
        self.structure = plan.structure()
        self._closed = False
        self._stopping = False  # the writer thread is asked to end (before _closed is set)
        self._halted = False  # closed or failed: on_cycle takes the slow path
        self._failure: LogWriteError | None = None
        self._surfaced = False
        self._attached = False  # an executor started it (on_start), or a cycle reached it
        self._thread: threading.Thread | None = None
        stream = output.open()
        try:
            self._file = McapFileWriter(stream, output.partial, compression=compression)
            self._wants_side = side_topics or _every_module
            self._set_up(plan, config, net_pnml, writer_thread, stats_period_s, watch_nets)
        except BaseException:
            capture = getattr(self, "_capture", None)
            if capture is not None:
                capture.stop()
            output.discard()
            raise

    def _set_up(self, plan: Plan, config: dict | None, net_pnml: str | None,
                writer_thread: bool, stats_period_s: float, watch_nets: bool) -> None:
        self._lock = threading.Lock()
        self._json_channels: dict[str, int] = {}
        self._json_sequence: dict[str, int] = {}
        self._side_schemas: dict[str, tuple[str, str, str, str]] = {}  # add_topic's topics
        self._json_schemas: dict[str, tuple[str, dict]] = {}  # declared when first written
        self._pending: list[tuple[str, int, int, bytes | dict]] = []
        self._pending_lock = threading.Lock()
        self.firings = 0
        self.stats_period_s = stats_period_s
        self._executor: Executor | None = None
        self._stats_logged = time.monotonic()
        self.writer_cpu_s = 0.0  # CPU time the writer thread spent (benchmarks report it)
        self._json_flushed = time.monotonic()
        nets = _coordination_modules(plan) if watch_nets else []
        self._describe(config, net_pnml, nets)
        for module in nets:
            module.add_listener(self._firing_listener(module))
        # what modules record beside their ports (a CAN driver's frames on /can/<bus>), each
        # flushed after the cycles of its own partition: by the thread that fills it
        sides = {id(leaf): side for leaf in plan.leaves if self._wants_side(leaf)
                 and (side := leaf.record_side_topics(self)) is not None}
        self._side = list(sides.values())
        self._taps: dict[str, _Tap] = {}
        layouts = port_layouts(plan, self.structure, self.granularity)
        self.layouts = layouts
        for name in plan.partitions:
            mine = [lay for lay in layouts if lay.container == name]
            ids = [self._port_channel(lay) for lay in mine]
            self._taps[name] = _Tap(name, mine, ids, plan.buffer, self._clock_channel(name))
            self._taps[name].sides = [sides[id(m)] for m in plan.partitions[name].modules
                                      if id(m) in sides]
        self._by_partition_id: dict[int, _Tap] = {}
        # module failures: a record each, and NaN for the failed group's elements (failures.py)
        self._plan_errors = plan.errors
        self._failures = FailureMarks(self.structure, plan.links,
                                      {name: tap.layouts for name, tap in self._taps.items()})
        self.add_json_topic(FAILURES_TOPIC, FAILURE_SCHEMA_NAME, FAILURE_SCHEMA)
        # warnings, overruns and failures of the run also go to a foxglove.Log topic
        self.add_json_topic(log_topic.LOG_TOPIC, log_topic.LOG_SCHEMA_NAME,
                            log_topic.LOG_SCHEMA)
        self._unconnected_warning(plan)
        self._capture = log_topic.Capture(self._captured)
        self._capture.start()
        plan.add_parameter_listener(self._parameter_changed)
        self._wake = threading.Event()
        if writer_thread:
            thread = threading.Thread(target=self._writer_loop, name="mcaframe-recorder",
                                      daemon=True)
            self._thread = thread
            thread.start()
        self_ref = weakref.ref(self)
        self._atexit = partial(_close_at_exit, self_ref)
        atexit.register(self._atexit)

    # ---- set-up ------------------------------------------------------------------------------
    def _firing_listener(self, module: CoordinationModule) -> Callable[[Firing], None]:
        """Every firing of a coordination module, at its cycle's time, with the new marking."""
        places = [place.name for place in module.net.places]

        def on_firing(firing: Firing) -> None:
            marking = dict(zip(places, (int(n) for n in firing.marking.tokens), strict=True))
            self.log_firing(module.time.now, module.path, firing.name, firing.event, marking)

        return on_firing

    def _describe(self, config: dict | None, net_pnml: str | None,
                  nets: list[CoordinationModule]) -> None:
        f = self._file
        f.add_attachment(meta.STRUCTURE_ATTACHMENT, "application/json",
                         self.structure.to_json().encode())
        if net_pnml:
            f.add_attachment(meta.NET_ATTACHMENT, "application/xml", net_pnml.encode())
        if nets:
            from mcaframe.petri.pnml import write_pnml

            for module in nets:  # every net, named by the module that runs it
                f.add_attachment(meta.module_net_attachment(module.path), "application/xml",
                                 write_pnml(module.net).encode())
        f.add_metadata(meta.RECORDING_METADATA, {
            "format": meta.LOG_FORMAT,
            "granularity": self.granularity,
            "flush_period_s": repr(self.flush_period_s),
            "root": self.structure.root,
            "partitions": json.dumps(list(self.plan.partitions)),
            "started_unix": repr(time.time()),
        })
        f.add_metadata(meta.CONFIG_METADATA, meta.config_metadata(config))
        f.add_metadata(meta.PARAMETERS_METADATA, meta.parameters_metadata(self.structure))
        self._channel_of: dict[str, int] = {}
        self._schema_ids: dict[tuple[str, str], int] = {}  # one record per type, not per topic

    def _schema(self, name: str, encoding: str, text: str) -> int:
        key = (name, text)
        schema_id = self._schema_ids.get(key)
        if schema_id is None:
            schema_id = self._file.add_schema(name, encoding, text.encode())
            self._schema_ids[key] = schema_id
        return schema_id

    def _port_channel(self, layout: TopicLayout) -> int:
        schema_id = self._schema(layout.schema_name, "ros2msg", layout.schema_text)
        cid = self._file.add_channel(layout.topic, "cdr", schema_id,
                                     port_channel_metadata(layout))
        self._channel_of[layout.topic] = cid
        return cid

    def _clock_channel(self, partition: str) -> int:
        schema_id = self._schema(CLOCK_SCHEMA_NAME, "ros2msg", CLOCK_SCHEMA)
        return self._file.add_channel(f"{CLOCK_TOPIC_PREFIX}{partition}", "cdr", schema_id,
                                      clock_channel_metadata())

    def _parameter_changed(self, module: Any, name: str, previous: Any) -> None:
        """Every parameter change of the plan, at its module's time, with who made it."""
        if self._closed:
            return
        self.log_json(PARAMETERS_TOPIC, module.time.now,
                      parameter_change_record(module, name, previous))

    # ---- hot path ----------------------------------------------------------------------------
    def on_cycle(self, partition: Partition, t_intended: float) -> None:
        """Record the partition's vectors as they are after this cycle, at log_time t."""
        tap = self._by_partition_id.get(id(partition))
        if tap is None or self._halted:
            tap = self._tap_for(partition)
            if tap is None:
                return  # the recording failed and has been reported
        if tap.written - tap.taken >= tap.capacity:
            # writer fell behind a whole ring: flush here, drop nothing
            if not self._flush_in_loop(tap, self._flush_tap_locked):
                return
        if len(self._plan_errors) != self._failures.logged:
            self._note_failures(partition.name, t_intended)
        row = tap.written % tap.capacity
        tap.copiers[row]()
        if tap.frozen_columns is not None:
            tap.values[row, tap.frozen_columns] = np.nan
        clock = partition.time
        stamp = tap.clock_rows[row]
        stamp[0] = clock.now
        stamp[1] = clock.dt
        stamp[2] = clock.missed
        stamp[3] = clock.cycle
        if t_intended < 0:
            raise LogError(f"log time must be >= 0 s (got {t_intended} for '{partition.name}')")
        tap.times[row] = t_intended
        tap.sequences[row] = partition.cycle_count - 1  # cycle() has counted itself
        tap.written += 1
        for side in tap.sides:
            side.flush()
        if self._thread is not None:
            if tap.written - tap.taken >= tap.high_water:
                self._wake.set()
        elif time.monotonic() - tap.last_flush >= self.flush_period_s:
            self._flush_in_loop(tap, self._flush_due_locked)

    def _tap_for(self, partition: Partition) -> _Tap | None:
        if self._failure is not None:
            self._surface()
            return None
        if self._closed:
            raise LogError(f"recorder for '{self.path}' is closed")
        tap = self._taps.get(partition.name)
        if tap is None:
            raise LogError(f"partition '{partition.name}' is not part of the recorded plan "
                           f"(partitions: {', '.join(self._taps)})")
        self.time_base.resolve(self._executor)  # the run has its t0 by its first cycle
        self._by_partition_id[id(partition)] = tap
        return tap

    def on_start(self, executor: Executor) -> None:
        """Called by the executor before the first cycle: its timing statistics get recorded
        on `/mcaframe/stats` every `stats_period_s` (writer thread) and once at close; its
        clock decides the time base (timebase.py)."""
        self._executor = executor
        self._attached = True
        self._stats_logged = time.monotonic()  # the period counts from the run, not set-up
        if clock_kind(executor) == "simulated":  # a real clock has its t0 only once it runs
            self.time_base.resolve(executor)

    def _latest_time(self) -> float:
        latest = 0.0
        for tap in self._taps.values():
            if tap.written:
                latest = max(latest, tap.times[(tap.written - 1) % tap.capacity])
        return latest

    def _record_executor_stats(self) -> None:
        if self._executor is None:
            return
        try:
            stats = self._executor.stats()
        except Exception as error:  # noqa: BLE001 - statistics must never stop the recording
            log.warning("executor statistics not recorded at this point: %s: %s",
                        type(error).__name__, error)
            return
        self._stats_logged = time.monotonic()
        self.log_stats(self._latest_time(), stats)

    def _note_failures(self, partition: str, t_intended: float) -> None:
        """New module failures: records, and NaN columns from this row on (failures.py)."""
        frozen = self._failures.note(self._plan_errors, partition, t_intended,
                                     self._failure_record)
        for name, columns in frozen.items():
            self._taps[name].frozen_columns = columns

    # ---- side topics -------------------------------------------------------------------------
    def add_json_topic(self, topic: str, schema_name: str, schema: dict) -> None:
        """Declare a JSON topic with its own JSON schema (Foxglove shows its fields) before
        anything is logged on it; `log_json` on an undeclared topic uses a bare object schema."""
        with self._lock:
            if topic in self._json_channels:
                raise LogError(f"JSON topic '{topic}' is already declared in '{self.path}'")
            schema_id = self._schema(schema_name, "jsonschema", json.dumps(schema))
            self._json_channels[topic] = self._file.add_channel(topic, "json", schema_id,
                                                                {meta.KIND_KEY: "json"})
            with self._pending_lock:
                self._json_schemas[topic] = (schema_name, schema)

    def channels(self) -> list[ChannelInfo]:
        """Every channel this recording writes, as far as known now: the port and clock
        topics (fixed at set-up), then the JSON topics declared or written so far (a CAN bus
        or a net's firings appear with their first message). What a live view publishes."""
        out = [ChannelInfo(lay.topic, "cdr", lay.schema_name, "ros2msg", lay.schema_text)
               for lay in self.layouts]
        out += [ChannelInfo(f"{CLOCK_TOPIC_PREFIX}{name}", "cdr", CLOCK_SCHEMA_NAME, "ros2msg",
                            CLOCK_SCHEMA) for name in self._taps]
        with self._pending_lock:
            described = dict(self._json_schemas)
        out += [ChannelInfo(topic, "json", name, "jsonschema", json.dumps(schema))
                for topic, (name, schema) in described.items()]
        with self._lock:
            sides = dict(self._side_schemas)
        out += [ChannelInfo(topic, message_encoding, name, schema_encoding, text)
                for topic, (name, text, message_encoding, schema_encoding) in sides.items()]
        return out

    def add_topic(self, topic: str, schema_name: str, schema_text: str, *,
                  message_encoding: str = "cdr", schema_encoding: str = "ros2msg") -> None:
        """Declare a side topic with its own schema (ros2msg/cdr by default) before
        `log_message` writes on it. Declaring it again with the same schema is a no-op (several
        producers may share a topic); with another schema it is refused."""
        declared = (schema_name, schema_text, message_encoding, schema_encoding)
        with self._lock:
            known = self._side_schemas.get(topic)
            if known == declared:
                return
            if known is not None or topic in self._json_channels:
                raise LogError(f"topic '{topic}' is already declared in '{self.path}' with "
                               f"another schema ({known[0] if known else 'JSON'})")
            schema_id = self._file.add_schema(schema_name, schema_encoding, schema_text.encode())
            self._json_channels[topic] = self._file.add_channel(
                topic, message_encoding, schema_id, {meta.KIND_KEY: "side"})
            self._side_schemas[topic] = declared

    def log_message(self, topic: str, t: float, data: bytes) -> None:
        """One already encoded message on a topic declared with `add_topic`, at run time t."""
        if topic not in self._side_schemas:
            raise LogError(f"topic '{topic}' is not declared in '{self.path}' (add_topic first)")
        self._log_encoded(topic, t, data)

    def log_time_ns(self, t: float) -> int:
        """Log time (ns since the Unix epoch) of run time t (s). Header stamps inside side
        messages use it, so a viewer finds a transform or a scan at the log time it was
        recorded at. Side messages are made during cycles, when the time base is fixed."""
        self.time_base.resolve(self._executor)
        return self.time_base.start_epoch_ns + int(round(t * 1e9))

    def log_json(self, topic: str, t: float, obj: Any) -> None:
        """A JSON message on any topic (Foxglove decodes `json` channels natively); a topic not
        declared with `add_json_topic` gets a bare object schema. Non-finite floats are
        written as null (NaN is not JSON)."""
        if self._failure is not None:
            return  # reported once already; a listener inside a module must not fail for it
        self._queue(topic, t, js.encode(obj))

    def _log_encoded(self, topic: str, t: float, data: bytes) -> None:
        if self._failure is not None:
            return  # reported once already; a listener inside a module must not fail for it
        self._queue(topic, t, data)

    def _queue(self, topic: str, t: float, data: bytes | dict,
               schema: tuple[str, dict] | None = None) -> None:
        """A JSON message for the writer: bytes, or a foxglove.Log entry stamped at flush
        time (its timestamp needs the start epoch, fixed only once the run has begun)."""
        t_ns = int(round(t * 1e9))
        # only a short lock here: the loop thread must never wait for a chunk being written
        with self._pending_lock:
            if self._closed:
                raise LogError(f"recorder for '{self.path}' is closed")
            sequence = self._json_sequence.get(topic, 0)
            self._json_sequence[topic] = sequence + 1
            if schema is not None and topic not in self._json_schemas:
                self._json_schemas[topic] = schema
            self._pending.append((topic, t_ns, sequence, data))

    def log_entry(self, t: float | None, level: int, message: str, name: str = "mcaframe",
                  file: str = "", line: int = 0) -> None:
        """A foxglove.Log message on `/mcaframe/log` at run time t (s; None: now, see
        log_topic.py); level 1..5 = debug, info, warning, error, fatal."""
        if self._failure is not None or self._closed:
            return
        if t is None:
            t = self._now()
        record = {"level": level, "message": message, "name": name, "file": file,
                  "line": line}
        try:
            self._queue(log_topic.LOG_TOPIC, t, record)
        except LogError:
            pass  # closed meanwhile (a warning from another thread at the very end)

    def on_report(self, level: str, source: str, message: str, t: float) -> None:
        """What the executor reports while running (an overrun warning, an escalation), at
        the run time of the cycle it concerns: into the log topic."""
        self.log_entry(t, log_topic.LEVEL_NAMES.get(level, log_topic.WARNING), message,
                       source)

    def _captured(self, t: float | None, level: int, message: str, name: str, file: str,
                  line: int) -> None:
        """A log record or Python warning shown while recording (log_topic.Capture)."""
        self.log_entry(t, level, message, name, file, line)

    def _now(self) -> float:
        """Run time of something happening now: the wall clock in a real-time run, else the
        latest recorded cycle (simulated time has no "now" outside a cycle)."""
        base = self.time_base
        if base.resolved and base.clock == "real":
            return max(0.0, (time.time_ns() - base.start_epoch_ns) / 1e9)
        return self._latest_time()

    def _unconnected_warning(self, plan: Plan) -> None:
        unconnected = list(getattr(plan, "unconnected", None) or ())
        if unconnected:
            self.log_entry(0.0, log_topic.WARNING,
                           f"{self.structure.root}: {len(unconnected)} inputs not driven by "
                           f"any edge, read as 0 unless written from outside: "
                           f"{', '.join(map(str, unconnected))}", "mcaframe.plan")

    def _failure_record(self, topic: str, t: float, record: dict) -> None:
        """A module failure: its record, and the same as an ERROR on the log topic."""
        self.log_json(topic, t, record)
        self.log_entry(t, log_topic.ERROR, record.get("message") or record.get("error", ""),
                       record.get("path", ""), record.get("file") or "",
                       record.get("line") or 0)

    def log_firing(self, t: float, net_path: str, transition: str, event: str | None,
                   marking: dict | list | None = None) -> None:
        """One transition firing of a coordination net, with the event that caused it."""
        self.firings += 1
        obj: dict[str, str | dict | list | None] = {"transition": transition, "event": event}
        if marking is not None:
            obj["marking"] = marking
        self._described(f"/{net_path.strip('/')}/firings", t, obj,
                        (js.FIRING_SCHEMA_NAME, js.FIRING_SCHEMA))

    def log_marking(self, t: float, net_path: str, marking: dict | list) -> None:
        self._described(f"/{net_path.strip('/')}/marking", t, {"marking": marking},
                        (js.MARKING_SCHEMA_NAME, js.MARKING_SCHEMA))

    def log_stats(self, t: float, stats: dict) -> None:
        """Executor timing statistics (`Executor.stats()`, json_schemas.STATS_SCHEMA)."""
        self._described(STATS_TOPIC, t, stats, (js.STATS_SCHEMA_NAME, js.STATS_SCHEMA))

    def _described(self, topic: str, t: float, obj: Any, schema: tuple[str, dict]) -> None:
        """A message on one of mcaframe's own JSON topics, whose schema says its fields."""
        if self._failure is not None:
            return
        self._queue(topic, t, js.encode(obj), schema)

    def log_frames(self, t: float, frames: Iterable[Any], bus: str = "can0") -> None:
        """Raw CAN frames: python-can Messages or (arbitration_id, data[, is_rx]) tuples."""
        self._described(f"/can/{bus}", t, frames_object(frames),
                        (js.CAN_SCHEMA_NAME, js.CAN_SCHEMA))

    def log_encoded_frames(self, t: float, message: bytes, bus: str = "can0") -> None:
        """CAN frames already encoded by `encode_frames` (a part's side batch carries them)."""
        if self._failure is not None:
            return
        self._queue(f"/can/{bus}", t, message, (js.CAN_SCHEMA_NAME, js.CAN_SCHEMA))

    # ---- writing -----------------------------------------------------------------------------
    def _flush_in_loop(self, tap: _Tap, flush: Callable[[_Tap], None]) -> bool:
        """A flush on the loop thread; a write error is reported right here (raises once)."""
        with self._lock:
            if self._failure is None:
                try:
                    flush(tap)
                except Exception as error:  # noqa: BLE001 - reported as the recording's failure
                    self._fail(error)
        if self._failure is not None:
            self._surface()
            return False
        return True

    def _time_base_locked(self) -> int:
        """The start epoch (ns); its metadata record goes out before the first message."""
        if not self.time_base.written:
            self.time_base.resolve(self._executor)
            self._file.add_metadata(meta.TIME_METADATA, self.time_base.metadata())
            self.time_base.written = True
        return self.time_base.start_epoch_ns

    def _flush_tap_locked(self, tap: _Tap) -> None:
        end = tap.written
        start = tap.taken
        epoch = np.uint64(self._time_base_locked()) if end > start else np.uint64(0)
        while start < end:
            a = start % tap.capacity
            n = min(end - start, tap.capacity - a)
            # same rounding as int(round(t * 1e9)) per cycle, done once per block
            times = np.round(np.asarray(tap.times[a:a + n]) * 1e9).astype(np.uint64) + epoch
            sequences = np.maximum(np.asarray(tap.sequences[a:a + n], dtype=np.int64), 0)
            try:
                self._file.write_block(tap.records, times, sequences.astype(np.uint32),
                                       tap.values[a:a + n])
            except LogWriteError:
                if self._file.last_chunk_readable:
                    tap.kept_s = tap.times[a + n - 1]
                raise
            tap.kept_s = tap.times[a + n - 1]
            start += n
        tap.taken = end
        tap.last_flush = time.monotonic()

    def _flush_all_locked(self) -> None:
        for tap in self._taps.values():
            if tap.written > tap.taken:
                self._flush_tap_locked(tap)
        self._flush_json_locked(final=True)

    def _flush_json_locked(self, final: bool = False) -> None:
        """The pending side messages; before the time base is fixed (a real-time run fixes
        it at its t0, which may lie seconds after set-up) only when `final` (flush, close)."""
        if not (self.time_base.resolved or final):
            return
        with self._pending_lock:
            pending, self._pending = self._pending, []
        if pending:
            epoch = self._time_base_locked()
            messages = []
            for topic, t_ns, sequence, data in pending:
                if isinstance(data, dict):  # a log entry: stamped now that the epoch is known
                    data = js.encode(log_topic.entry(epoch, t_ns, **data))
                t_ns += epoch
                if t_ns < 0:
                    raise LogError(f"a message on '{topic}' lies {-t_ns / 1e9:.9f} s before the "
                                   "Unix epoch")
                cid = self._json_channels.get(topic)
                if cid is None:
                    with self._pending_lock:
                        described = self._json_schemas.get(topic)
                    name, schema = described or (topic.strip("/").replace("/", ".") or "json",
                                                 js.ANY_SCHEMA)
                    schema_id = self._schema(name, "jsonschema", json.dumps(schema))
                    cid = self._file.add_channel(topic, "json", schema_id,
                                                 {meta.KIND_KEY: "json"})
                    self._json_channels[topic] = cid
                messages.append((cid, t_ns, sequence, data))
            self._file.write_messages(messages)
        self._json_flushed = time.monotonic()

    def _flush_due_locked(self, tap: _Tap) -> None:
        """In-loop arrangement: this partition's rows (and side messages) are due."""
        if self._executor is not None and time.monotonic() - self._stats_logged >= \
                self.stats_period_s:
            self._record_executor_stats()
        self._flush_tap_locked(tap)
        if time.monotonic() - self._json_flushed >= 0.75 * self.flush_period_s:
            self._flush_json_locked()

    def flush(self) -> None:
        """Write everything recorded so far as complete chunks."""
        with self._lock:
            if self._failure is None:
                try:
                    self._flush_all_locked()
                except Exception as error:  # noqa: BLE001 - the recording's failure
                    self._fail(error)
        if self._failure is not None:
            self._surfaced = True
            raise self._failure

    def _writer_loop(self) -> None:
        clock = time.thread_time
        try:
            while not self._stopping:
                self._wake.wait(self.flush_period_s / 4)
                self._wake.clear()
                if self._stopping:
                    break
                started = clock()
                now = time.monotonic()
                if self._executor is not None and now - self._stats_logged >= \
                        self.stats_period_s:
                    self._record_executor_stats()
                with self._lock:
                    if self._failure is not None:
                        break  # an in-loop flush failed
                    for tap in self._taps.values():
                        due = now - tap.last_flush >= 0.75 * self.flush_period_s
                        if tap.written > tap.taken and (due or tap.written - tap.taken
                                                        >= tap.high_water):
                            self._flush_tap_locked(tap)
                    if now - self._json_flushed >= 0.75 * self.flush_period_s:
                        self._flush_json_locked()
                self.writer_cpu_s += clock() - started
        except BaseException as error:  # noqa: BLE001 - surfaced by the next on_cycle
            with self._lock:
                self._fail(error)

    # ---- failure -----------------------------------------------------------------------------
    def _kept_s(self) -> float:
        """Log time up to which every partition's rows are in the file."""
        kept = [tap.kept_s or 0.0 for tap in self._taps.values() if tap.written]
        return min(kept) if kept else 0.0

    def _fail(self, error: BaseException) -> None:
        """The recording is over: keep the partial file, remember why (call with the lock)."""
        if self._failure is not None:
            return
        cause = str(error) if isinstance(error, LogError) else f"{type(error).__name__}: {error}"
        kept = self._kept_s()
        output = self.output
        before = "was left as it was" if output.overwrite and os.path.exists(output.target) \
            else "was not written"
        message = (f"recording to '{self.path}' failed: {cause}; the first {kept:.3f} s of log "
                   f"time are readable in '{output.partial}', '{output.target}' {before}")
        self._failure = LogWriteError(message)
        self._failure_cause = cause
        self._halted = True
        output.keep_partial(message, kept)

    def _surface(self) -> None:
        """Raise the failure once, from the observer hook that notices it; with the "stop"
        policy the run is asked to stop first."""
        if self._surfaced:
            return
        self._surfaced = True
        if self.on_error == "stop":
            if self._executor is not None:
                self._executor.stop(f"recording failed: {self._failure_cause}")
            then = "the run stops (on_error=stop)"
        else:
            then = "the run goes on unrecorded (on_error=continue)"
        raise LogWriteError(f"{self._failure}; {then}") from self._failure

    @property
    def failure(self) -> LogWriteError | None:
        """Why the recording failed (None while it is fine and after a complete close)."""
        return self._failure

    def report(self) -> OutputReport:
        """Where the log is, whether it is complete, and how much of the run it holds."""
        return self.output.report()

    # ---- end ---------------------------------------------------------------------------------
    def _stop_writer(self) -> None:
        self.plan.remove_parameter_listener(self._parameter_changed)
        # the thread ends before the recorder counts as closed: statistics it is logging at
        # this moment still land, instead of failing the recording as written after close
        self._stopping = True
        self._capture.stop()
        if self._thread is not None:
            self._wake.set()
            self._thread.join()
        self._closed = True
        self._halted = True
        atexit.unregister(self._atexit)

    def close(self) -> None:
        """Flush, write the summary and footer, rename the file into place; safe to call twice.
        Raises LogWriteError if the recording failed and nobody was told yet."""
        if self._closed:
            return
        for side in self._side:  # the stop hooks' last frames (the boards' DISABLE) too
            side.close()
        anything = self._recorded_anything()
        if not (anything or self._attached):
            warnings.warn(UnattachedRecorderWarning(
                f"Recorder for '{self.path}' was closed without being attached to a run: the "
                "log holds no port messages; pass it in Executor(..., observers=[recorder]) "
                "or record with Executor(..., record=path)"), stacklevel=2)
        if self._failure is None and anything:
            self._record_executor_stats()
        self._stop_writer()
        with self._lock:
            if self._failure is None and not anything and self.output.target_exists():
                # the run ended before its first cycle: an empty log replaces nothing
                self.output.discard()
                return
            if self._failure is None:
                try:
                    self._flush_all_locked()
                    self._file.finish()
                    self.output.seconds_kept = self._latest_time()
                    self.output.commit()
                except Exception as error:  # noqa: BLE001 - the recording's failure
                    self._fail(error)
        if self._failure is not None and not self._surfaced:
            self._surfaced = True
            raise self._failure

    def _recorded_anything(self) -> bool:
        """Cycles or side messages; the log topic's own messages (the plan's compile-time
        warnings, written at set-up) do not make a run that never started a recording."""
        return any(tap.written for tap in self._taps.values()) or any(
            n for topic, n in self._json_sequence.items() if topic != log_topic.LOG_TOPIC)

    def discard(self) -> None:
        """Drop the recording without touching the target (the run it was for never started):
        the partial file is removed."""
        if self._closed:
            return
        self._stop_writer()
        self.output.discard()

    @property
    def bytes_written(self) -> int:
        return self._file.bytes_written

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _every_module(module: Module) -> bool:
    return True


def _close_at_exit(recorder_ref: weakref.ref[Recorder]) -> None:
    """Interpreter exit finishes an open recording; a failure is one line, not a traceback."""
    recorder = recorder_ref()
    if recorder is None:
        return
    try:
        recorder.close()
    except LogError as error:
        print(f"mcaframe: error: {error}", file=sys.stderr)


def port_layouts(plan: Plan, structure: Structure, granularity: str) -> list[TopicLayout]:
    """The port topics a recording (and a live view) of `plan` carries: `topic_layouts`, with a
    group whose container runs no leaf of its own sent with the first container."""
    layouts = topic_layouts(structure, granularity)
    first = next(iter(plan.partitions))
    for layout in layouts:
        if layout.container not in plan.partitions:
            layout.container = first
    return layouts


def port_channel_metadata(layout: TopicLayout) -> dict[str, str]:
    """A port channel's metadata: what mcaframe's reader needs beyond the ros2msg schema."""
    return {meta.KIND_KEY: "port", meta.FIELDS_KEY: json.dumps(list(layout.fields)),
            meta.NODES_KEY: json.dumps(list(layout.nodes))}


def clock_channel_metadata() -> dict[str, str]:
    return {meta.KIND_KEY: "clock", meta.FIELDS_KEY: json.dumps(list(CLOCK_FIELDS))}


def parameter_change_record(module: Any, name: str, previous: Any) -> dict:
    """What `/mcaframe/parameters` holds for one change (JSON-able)."""
    from mcaframe.parameter import change_origin, storage_name

    return {"module": module.path, "parameter": name,
            "value": getattr(module, storage_name(name)), "previous": previous,
            "origin": change_origin()}


def _coordination_modules(plan: Plan) -> list[CoordinationModule]:
    from mcaframe.coordination import CoordinationModule

    return [leaf for leaf in plan.leaves if isinstance(leaf, CoordinationModule)]
