"""Reading recordings back: per-topic numpy arrays of times and named values, streamed by chunk.

Why a reader of our own next to `mcap.reader`: decoding one message at a time in Python costs a
few µs, far too slow for 100 topics at 1 kHz. Port topics are fixed-size structs of float64, so
each chunk is decompressed once and every wanted topic is cut out of it with one strided numpy
view located by the chunk's message index. Only one chunk is in memory at a time.

A complete file is read through its summary (chunk indexes, statistics). A file without a valid
footer (killed recorder) is scanned record by record up to the last complete chunk, with a
TruncatedLogWarning saying where the data ends and how much of the file cannot be read.
"""

from __future__ import annotations

import io
import json
import os
import re
import struct
import threading
import warnings
from collections import deque
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import cached_property
from itertools import islice

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    ChunkIndex,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
)

from mcaframe.log import metadata as meta
from mcaframe.log.errors import LogError, TruncatedLogWarning
from mcaframe.log.mcap_file import MAGIC
from mcaframe.structure import Structure

_PAYLOAD = 9 + 2 + 4 + 8 + 8  # message record header bytes before the data
_PRIMITIVE_FLOAT = "float64"


@dataclass
class TopicData:
    """One topic's messages in a time range: times (s), values (N x elements), element names."""

    topic: str
    times: np.ndarray  # float64 seconds of log time
    log_time_ns: np.ndarray  # uint64, exact
    values: np.ndarray  # float64, shape (N, len(names))
    names: tuple[str, ...]
    sequences: np.ndarray  # uint32 cycle numbers

    def __len__(self) -> int:
        return len(self.times)

    def column(self, name: str) -> np.ndarray:
        try:
            return self.values[:, self.names.index(name)]
        except ValueError:
            raise LogError(f"topic '{self.topic}' has no element '{name}' "
                           f"(elements: {', '.join(self.names)})") from None

    __getitem__ = column


@dataclass
class TopicInfo:
    topic: str
    channel_id: int
    message_encoding: str
    schema_name: str
    kind: str  # "port" (float64 struct), "json" or "other"
    names: tuple[str, ...] | None
    message_count: int = 0
    nodes: tuple[str, ...] = ()


@dataclass
class _ChunkRef:
    offset: int
    length: int
    start_ns: int
    end_ns: int
    index_end: int  # end of the message index records following the chunk
    index: dict[int, int] = field(default_factory=dict)  # channel id -> message index offset
    index_complete: bool = True


def _flatten_ros2msg(schema_name: str, text: str) -> list[str] | None:
    """Dotted field names if the schema is float64 fields only (nested allowed), else None."""
    sections = re.split(r"^={3,}\s*$", text, flags=re.MULTILINE)
    types: dict[str, list[tuple[str, str]]] = {}
    top = None
    for index, section in enumerate(sections):
        lines = [ln.split("#")[0].strip() for ln in section.strip().splitlines()]
        name = schema_name if index == 0 else None
        fields = []
        for line in lines:
            if not line:
                continue
            if line.startswith("MSG:"):
                name = line.split()[1]
                continue
            parts = line.split()
            if len(parts) < 2 or "=" in line:
                continue  # constants carry no data
            fields.append((parts[0], parts[1]))
        if name is not None:
            types[name] = fields
            short = name.split("/")[0] + "/" + name.split("/")[-1]
            types[short] = fields
            if index == 0:
                top = name

    def flat(type_name: str, depth: int) -> list[str] | None:
        if depth > 32 or type_name not in types:
            return None
        out = []
        for ftype, fname in types[type_name]:
            if ftype == _PRIMITIVE_FLOAT:
                out.append(fname)
                continue
            inner = flat(ftype if "/" in ftype else _resolve(ftype, type_name), depth + 1)
            if inner is None:
                return None
            out += [f"{fname}.{n}" for n in inner]
        return out

    def _resolve(ftype: str, parent: str) -> str:
        return parent.split("/")[0] + "/" + ftype

    return flat(top, 0) if top else None


def _decompressor(compression: str):
    if compression == "zstd":
        import zstandard

        ctx = zstandard.ZstdDecompressor()
        return lambda data, size: ctx.decompress(data, max_output_size=size)
    if compression == "lz4":
        import lz4.frame

        return lambda data, size: lz4.frame.decompress(data)
    if compression == "":
        return lambda data, size: data
    raise LogError(f"chunk compression '{compression}' is not supported (zstd, lz4, none)")


def _parse(record_cls, body: bytes):
    return record_cls.read(ReadDataStream(io.BytesIO(body)))


class LogFile:
    """An open recording. Use `mcaframe.log.open(path)`; works as a context manager."""

    def __init__(self, path: str, *, warn: bool = True):
        self.path = str(path)
        try:
            self._stream = io.open(self.path, "rb")  # noqa: UP020 - `open` is ours here
        except OSError as error:
            raise LogError(f"cannot open log '{self.path}': {error}") from error
        self.size = os.fstat(self._stream.fileno()).st_size
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.chunks: list[_ChunkRef] = []
        self.metadata: dict[str, dict[str, str]] = {}
        self.attachments: dict[str, tuple[str, bytes]] = {}
        self.statistics: Statistics | None = None
        self.truncated = False
        self.missing = ""
        self._local = threading.local()
        self._plans: dict = {}
        self._io_lock = threading.Lock()
        head = self._stream.read(8)
        if head != MAGIC:
            self._stream.close()
            raise LogError(f"'{self.path}' is not an MCAP file (bad magic {head[:8]!r})")
        if not self._read_summary():
            self._scan()
            self.truncated = True
            if warn:
                warnings.warn(TruncatedLogWarning(self.missing), stacklevel=3)
        self.chunks.sort(key=lambda ref: (ref.start_ns, ref.offset))  # replay merges by time
        self.topics: dict[str, TopicInfo] = {}
        self._by_channel: dict[int, TopicInfo] = {}
        self._build_topics()

    # ---- opening -----------------------------------------------------------------------------
    def _read_at(self, offset: int, length: int) -> bytes:
        with self._io_lock:
            self._stream.seek(offset)
            return self._stream.read(length)

    def _read_summary(self) -> bool:
        if self.size < 8 + 9 + 20 + 8:
            return False
        tail = self._read_at(self.size - 8 - 29, 37)
        if tail[-8:] != MAGIC or tail[0] != Opcode.FOOTER:
            return False
        summary_start, _ = struct.unpack_from("<QQ", tail, 9)
        if summary_start == 0 or summary_start >= self.size:
            return False
        data = self._read_at(summary_start, self.size - 8 - 29 - summary_start)
        pos = 0
        chunk_indexes: list[ChunkIndex] = []
        metadata_indexes: list[MetadataIndex] = []
        attachment_indexes: list[AttachmentIndex] = []
        while pos + 9 <= len(data):
            opcode, length = struct.unpack_from("<BQ", data, pos)
            body = data[pos + 9:pos + 9 + length]
            pos += 9 + length
            if opcode == Opcode.SCHEMA:
                schema = _parse(Schema, body)
                self.schemas[schema.id] = schema
            elif opcode == Opcode.CHANNEL:
                channel = _parse(Channel, body)
                self.channels[channel.id] = channel
            elif opcode == Opcode.STATISTICS:
                self.statistics = _parse(Statistics, body)
            elif opcode == Opcode.CHUNK_INDEX:
                chunk_indexes.append(_parse(ChunkIndex, body))
            elif opcode == Opcode.METADATA_INDEX:
                metadata_indexes.append(_parse(MetadataIndex, body))
            elif opcode == Opcode.ATTACHMENT_INDEX:
                attachment_indexes.append(_parse(AttachmentIndex, body))
        for ci in chunk_indexes:
            end = ci.chunk_start_offset + ci.chunk_length + ci.message_index_length
            self.chunks.append(_ChunkRef(ci.chunk_start_offset, ci.chunk_length,
                                         ci.message_start_time, ci.message_end_time, end,
                                         dict(ci.message_index_offsets),
                                         bool(ci.message_index_offsets)))
        for mi in metadata_indexes:
            body = self._read_at(mi.offset + 9, mi.length - 9)
            record = _parse(Metadata, body)
            self.metadata[record.name] = dict(record.metadata)
        for ai in attachment_indexes:
            body = self._read_at(ai.offset + 9, ai.length - 9)
            record = _parse(Attachment, body)
            self.attachments[record.name] = (record.media_type, record.data)
        if not self.schemas and not self.channels and not self.chunks:
            # a summary without repeated schemas/channels: take them from the data section
            return self._scan(definitions_only=True) or True
        return True

    def _scan(self, definitions_only: bool = False) -> bool:
        """Walk the data section record by record (seeking over chunk bodies)."""
        stream = self._stream
        offset = 8
        last_chunk: _ChunkRef | None = None
        stray_messages = 0
        reason = ""
        while True:
            stream.seek(offset)
            head = stream.read(9)
            if len(head) == 0:
                reason = "the file ends without a summary"
                break
            if len(head) < 9:
                reason = f"a record header is cut off at byte {offset}"
                break
            opcode, length = struct.unpack("<BQ", head)
            end = offset + 9 + length
            if end > self.size:
                reason = self._describe_cut(opcode, offset, length)
                break
            if opcode == Opcode.CHUNK:
                if not definitions_only:
                    t0, t1 = struct.unpack("<QQ", stream.read(16))
                    last_chunk = _ChunkRef(offset, 9 + length, t0, t1, end, {})
                    self.chunks.append(last_chunk)
            elif opcode == Opcode.MESSAGE_INDEX:
                if last_chunk is not None and not definitions_only:
                    (channel_id,) = struct.unpack("<H", stream.read(2))
                    last_chunk.index[channel_id] = offset
                    last_chunk.index_end = end
            else:
                if opcode in (Opcode.DATA_END, Opcode.FOOTER):
                    reason = "the summary is missing or damaged (data section complete)"
                    break
                body = stream.read(length) if opcode != Opcode.MESSAGE else b""
                if opcode == Opcode.SCHEMA:
                    schema = _parse(Schema, body)
                    self.schemas.setdefault(schema.id, schema)
                elif opcode == Opcode.CHANNEL:
                    channel = _parse(Channel, body)
                    self.channels.setdefault(channel.id, channel)
                elif opcode == Opcode.METADATA:
                    record = _parse(Metadata, body)
                    self.metadata.setdefault(record.name, dict(record.metadata))
                elif opcode == Opcode.ATTACHMENT:
                    record = _parse(Attachment, body)
                    self.attachments.setdefault(record.name, (record.media_type, record.data))
                elif opcode == Opcode.MESSAGE:
                    stray_messages += 1
            offset = end
        if definitions_only:
            return True
        for ref in self.chunks:
            ref.index_complete = bool(ref.index)
        if self.chunks and not reason.startswith("the summary"):
            # the cut may have fallen among the last chunk's index records: scan that chunk
            self.chunks[-1].index_complete = False
        ends = [c.end_ns for c in self.chunks]
        data_end = f"{max(ends) / 1e9:.3f} s" if ends else "the start (no complete chunk)"
        self.missing = (f"'{self.path}' is truncated ({self.size} bytes): {reason}; readable "
                        f"data ends at log time {data_end} ({len(self.chunks)} complete chunks)")
        if stray_messages:
            self.missing += f"; {stray_messages} messages outside chunks are not read"
        return True

    def _describe_cut(self, opcode: int, offset: int, length: int) -> str:
        present = self.size - offset
        if opcode == Opcode.CHUNK and present >= 9 + 16:
            self._stream.seek(offset + 9)
            t0, t1 = struct.unpack("<QQ", self._stream.read(16))
            return (f"an incomplete chunk at byte {offset} ({present} of {9 + length} bytes "
                    f"present) covering log time {t0 / 1e9:.3f}..{t1 / 1e9:.3f} s is lost")
        if opcode == Opcode.MESSAGE_INDEX:
            return f"an incomplete message index at byte {offset}"
        return (f"an incomplete record (opcode 0x{opcode:02x}) at byte {offset} "
                f"({present} of {9 + length} bytes present) is lost")

    def _build_topics(self) -> None:
        counts: dict[int, int] = {}
        if self.statistics is not None:
            counts = dict(self.statistics.channel_message_counts)
        for cid, channel in sorted(self.channels.items()):
            schema = self.schemas.get(channel.schema_id)
            kind, names = "other", None
            fields = channel.metadata.get(meta.FIELDS_KEY)
            if channel.message_encoding == "json":
                kind = "json"
            elif channel.message_encoding == "cdr" and schema is not None:
                if fields is not None:
                    names = tuple(json.loads(fields))
                elif schema.encoding == "ros2msg":
                    flat = _flatten_ros2msg(schema.name, schema.data.decode())
                    names = tuple(flat) if flat is not None else None
                kind = "port" if names is not None else "other"
            nodes = tuple(json.loads(channel.metadata.get(meta.NODES_KEY, "[]")))
            info = TopicInfo(channel.topic, cid, channel.message_encoding,
                             schema.name if schema else "", kind, names, counts.get(cid, 0), nodes)
            self.topics[channel.topic] = info
            self._by_channel[cid] = info
        if self.statistics is None or self.truncated:
            self._count_from_indexes()

    def _count_from_indexes(self) -> None:
        for info in self.topics.values():
            info.message_count = 0
        for ref in self.chunks:
            if not ref.index_complete:
                records = self._records(ref)
                for cid, _ in self._scan_records(records):
                    if cid in self._by_channel:
                        self._by_channel[cid].message_count += 1
                continue
            region = self._index_region(ref)
            for cid, pos in ref.index.items():
                if cid in self._by_channel:
                    (n,) = struct.unpack_from("<I", region, pos - ref.offset - ref.length + 11)
                    self._by_channel[cid].message_count += n // 16

    # ---- self description ----------------------------------------------------------------------
    @cached_property
    def structure(self) -> Structure:
        """The recorded structure, read and checked once per open file."""
        entry = self.attachments.get(meta.STRUCTURE_ATTACHMENT)
        if entry is None:
            raise LogError(f"'{self.path}' holds no mcaframe structure "
                           f"(attachment '{meta.STRUCTURE_ATTACHMENT}' missing)")
        return Structure.from_json(
            entry[1], source=f"{self.path} (attachment {meta.STRUCTURE_ATTACHMENT})")

    @property
    def nets(self) -> dict[str, str]:
        """PNML of every coordination net in the log, by the path of the module running it
        ("" for a net given to the recorder explicitly)."""
        found = {}
        prefix, suffix = meta.MODULE_NET_PREFIX, ".pnml"
        for name, (_, data) in sorted(self.attachments.items()):
            if name.startswith(prefix) and name.endswith(suffix):
                found[name[len(prefix):-len(suffix)]] = data.decode()
        entry = self.attachments.get(meta.NET_ATTACHMENT)
        if entry and entry[1].decode() not in found.values():  # not one of the modules' nets
            found = {"": entry[1].decode(), **found}
        return found

    @property
    def net_pnml(self) -> str | None:
        """The log's first net (see `nets` for all of them)."""
        return next(iter(self.nets.values()), None)

    @property
    def config(self) -> dict:
        return meta.decode_config(self.metadata.get(meta.CONFIG_METADATA, {}))

    @property
    def recording(self) -> dict[str, str]:
        return dict(self.metadata.get(meta.RECORDING_METADATA, {}))

    @property
    def start_ns(self) -> int:
        if self.statistics is not None and not self.truncated and self.statistics.message_count:
            return self.statistics.message_start_time
        return min((c.start_ns for c in self.chunks), default=0)

    @property
    def end_ns(self) -> int:
        if self.statistics is not None and not self.truncated and self.statistics.message_count:
            return self.statistics.message_end_time
        return max((c.end_ns for c in self.chunks), default=0)

    @property
    def duration_s(self) -> float:
        return (self.end_ns - self.start_ns) / 1e9

    def firings(self) -> int:
        return sum(t.message_count for name, t in self.topics.items()
                   if name.endswith("/firings"))

    # ---- chunk access --------------------------------------------------------------------------
    def _records(self, ref: _ChunkRef) -> bytes:
        data = self._read_at(ref.offset, ref.length)
        if len(data) < ref.length or data[0] != Opcode.CHUNK:
            raise LogError(f"'{self.path}': no chunk record at byte {ref.offset}")
        t0, t1, usize, crc, clen = struct.unpack_from("<QQQII", data, 9)
        compression = data[9 + 32:9 + 32 + clen].decode()
        pos = 9 + 32 + clen
        (dlen,) = struct.unpack_from("<Q", data, pos)
        body = data[pos + 8:pos + 8 + dlen]
        # one decompressor per thread: zstd contexts must not be shared between threads
        mine = getattr(self._local, "decompressors", None)
        if mine is None:
            mine = self._local.decompressors = {}
        decompress = mine.get(compression)
        if decompress is None:
            decompress = mine[compression] = _decompressor(compression)
        return decompress(body, usize)

    def _index_region(self, ref: _ChunkRef) -> bytes:
        start = ref.offset + ref.length
        return self._read_at(start, ref.index_end - start)

    @staticmethod
    def _scan_records(records: bytes) -> Iterator[tuple[int, int]]:
        """(channel id, offset) of every message in a chunk, without an index (slow path)."""
        pos = 0
        while pos + 9 <= len(records):
            opcode, length = struct.unpack_from("<BQ", records, pos)
            if opcode == Opcode.MESSAGE:
                (cid,) = struct.unpack_from("<H", records, pos + 9)
                yield cid, pos
            pos += 9 + length

    def _locate(self, ref: _ChunkRef, wanted: set[int], records: bytes, region: bytes | None):
        """channel id -> (log times, record offsets) inside this chunk."""
        out: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        if ref.index_complete and region is not None:
            base = ref.offset + ref.length
            for cid in wanted:
                pos = ref.index.get(cid)
                if pos is None:
                    continue
                pos -= base
                (n,) = struct.unpack_from("<I", region, pos + 11)
                pairs = np.frombuffer(region, dtype="<u8", count=n // 8, offset=pos + 15)
                out[cid] = (pairs[0::2], pairs[1::2])
            return out
        found: dict[int, list[int]] = {}
        for cid, pos in self._scan_records(records):
            if cid in wanted:
                found.setdefault(cid, []).append(pos)
        for cid, positions in found.items():
            offsets = np.asarray(positions, dtype=np.uint64)
            raw = np.frombuffer(records, dtype=np.uint8)
            times = _gather(raw, offsets + 15, 8).view("<u8").ravel()
            out[cid] = (times, offsets)
        return out

    def _chunks_for(self, channel_ids: set[int], start_ns, end_ns) -> Iterator[_ChunkRef]:
        for ref in self.chunks:
            if end_ns is not None and ref.start_ns > end_ns:
                continue
            if start_ns is not None and ref.end_ns < start_ns:
                continue
            if ref.index_complete and not channel_ids & set(ref.index):
                continue
            yield ref

    # ---- public reading ------------------------------------------------------------------------
    def topic(self, topic: str) -> TopicInfo:
        info = self.topics.get(topic)
        if info is None:
            raise LogError(f"'{self.path}' has no topic '{topic}' "
                           f"(topics: {', '.join(sorted(self.topics)) or 'none'})")
        return info

    def iter_blocks(self, topics: list[str] | None = None, start: float | None = None,
                    end: float | None = None) -> Iterator[dict[str, TopicData]]:
        """Stream port topics chunk by chunk: {topic: TopicData} per chunk, log time in [start,
        end] seconds. Memory stays at one chunk, whatever the file size."""
        infos = [self.topic(t) for t in topics] if topics is not None else \
            [t for t in self.topics.values() if t.kind == "port"]
        for info in infos:
            if info.kind != "port":
                raise LogError(f"topic '{info.topic}' is not a float64 port topic "
                               f"(encoding {info.message_encoding}); use read_json()")
        by_id = {info.channel_id: info for info in infos}
        start_ns = None if start is None else int(round(start * 1e9))
        end_ns = None if end is None else int(round(end * 1e9))
        for ref, records, region in self._loaded(self._chunks_for(set(by_id), start_ns, end_ns)):
            raw = np.frombuffer(records, dtype=np.uint8)
            index = _regular_index(region) if region is not None else None
            if index is not None:
                cids, times, offsets = index
                mask = np.fromiter((c in by_id for c in cids.tolist()), dtype=bool,
                                   count=len(cids))
                if not mask.any():
                    continue
                block = _decode_regular(raw, cids[mask].tolist(), times[mask], offsets[mask],
                                        by_id, start_ns, end_ns, self._plans)
                if block is not None:
                    if block:
                        yield block
                    continue
            located = self._locate(ref, set(by_id), records, region)
            block = {}
            for cid, (times, offsets) in located.items():
                info = by_id[cid]
                data = _decode_port(raw, times, offsets, info, start_ns, end_ns, self.path)
                if data is not None:
                    block[info.topic] = data
            if block:
                yield block

    def _loaded(self, refs) -> Iterator[tuple[_ChunkRef, bytes, bytes | None]]:
        """(chunk, decompressed records, index region), read ahead on two helper threads so
        that decompression (which releases the GIL) overlaps with decoding, in file order."""
        def load(ref):
            records = self._records(ref)
            return ref, records, self._index_region(ref) if ref.index_complete else None

        refs = iter(refs)
        with ThreadPoolExecutor(2, thread_name_prefix="mcaframe-log-read") as pool:
            pending = deque(pool.submit(load, ref) for ref in islice(refs, 3))
            while pending:
                result = pending.popleft().result()
                following = next(refs, None)
                if following is not None:
                    pending.append(pool.submit(load, following))
                yield result

    def read(self, topic: str, start: float | None = None, end: float | None = None) -> TopicData:
        """All messages of one port topic (optionally in [start, end] s of log time)."""
        info = self.topic(topic)
        parts = [block[topic] for block in self.iter_blocks([topic], start, end)]
        return _concat(info, parts)

    def read_json(self, topic: str, start: float | None = None,
                  end: float | None = None) -> list[tuple[float, object]]:
        """(log time s, decoded object) for every message of a JSON topic."""
        info = self.topic(topic)
        if info.kind != "json":
            raise LogError(f"topic '{topic}' is not a JSON topic; use read()")
        start_ns = None if start is None else int(round(start * 1e9))
        end_ns = None if end is None else int(round(end * 1e9))
        out = []
        for ref in self._chunks_for({info.channel_id}, start_ns, end_ns):
            records = self._records(ref)
            region = self._index_region(ref) if ref.index_complete else None
            located = self._locate(ref, {info.channel_id}, records, region)
            if info.channel_id not in located:
                continue
            for t, pos in zip(*located[info.channel_id], strict=True):
                t, pos = int(t), int(pos)
                if (start_ns is not None and t < start_ns) or (end_ns is not None and t > end_ns):
                    continue
                (length,) = struct.unpack_from("<Q", records, pos + 1)
                out.append((t / 1e9, json.loads(records[pos + _PAYLOAD:pos + 9 + length])))
        out.sort(key=lambda item: item[0])
        return out

    def close(self) -> None:
        self._stream.close()

    def __enter__(self) -> LogFile:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _gather(raw: np.ndarray, starts: np.ndarray, width: int) -> np.ndarray:
    """raw[start:start+width] for every start, as an (n, width) uint8 array."""
    if len(starts) == 0:
        return np.zeros((0, width), dtype=np.uint8)
    starts = starts.astype(np.int64)
    if len(starts) > 1:
        steps = np.diff(starts)
        if steps[0] >= width and np.all(steps == steps[0]):
            view = np.lib.stride_tricks.as_strided(raw[starts[0]:], shape=(len(starts), width),
                                                   strides=(int(steps[0]), 1))
            return view.copy()
    return raw[starts[:, None] + np.arange(width)[None, :]]


def _decode_regular(raw, cids, times_all, offsets_all, by_id, start_ns, end_ns,
                    plans) -> dict | None:
    """All topics of a chunk at once when its messages repeat row by row (our writer's chunks).

    Then the chunk is K rows of S bytes with every topic at the same place in each row, and a
    strided float64 view per byte alignment gathers every topic's values in a few numpy calls.
    Returns None when the chunk is not regular (other writers): the per-topic path handles it.
    """
    k = offsets_all.shape[1]
    if len(cids) < 1 or k < 2:
        return None
    offsets = offsets_all.astype(np.int64)
    stride = int(offsets[0, 1] - offsets[0, 0])
    firsts = offsets[:, 0]
    if not np.array_equal(offsets, firsts[:, None] + stride * np.arange(k)[None, :]):
        return None
    times = np.ascontiguousarray(times_all[0], dtype=np.uint64)
    if not (times_all == times[None, :]).all():
        return None
    base = int(firsts.min())
    key = (stride, tuple(zip(cids, (firsts - base).tolist(), strict=True)))
    plan = plans.get(key)
    if plan is None:
        plan = _regular_plan(raw, cids, firsts, base, stride, by_id)
        if plan is None:
            return None
        plans[key] = plan
    spans, seq_offset = plan
    if base + k * stride > len(raw):
        return None
    rows = raw[base:base + k * stride].reshape(k, stride)
    sequences = rows[:, seq_offset:seq_offset + 4].copy().view("<u4").ravel()
    if start_ns is not None or end_ns is not None:
        keep = np.ones(k, dtype=bool)
        if start_ns is not None:
            keep &= times >= start_ns
        if end_ns is not None:
            keep &= times <= end_ns
        if not keep.any():
            return {}
        if not keep.all():
            times, sequences, rows = times[keep], sequences[keep], rows[keep]
    seconds = times / 1e9
    # each topic's doubles are one byte range of every row: a 2-D byte slice copy (rows of
    # memcpy) gives an aligned array to view as float64, whatever the record alignment
    return {by_id[cid].topic: TopicData(by_id[cid].topic, seconds, times,
                                        rows[:, a:b].copy().view("<f8"), by_id[cid].names,
                                        sequences)
            for cid, (a, b) in spans.items()}


def _regular_index(region: bytes):
    """(channel ids, times (M, K), offsets (M, K)) if every message index in the region has
    the same length (one record per channel per cycle, as our writer makes them), else None."""
    if len(region) < 15:
        return None
    (n,) = struct.unpack_from("<I", region, 11)
    size = 15 + n
    if n % 16 or len(region) % size:
        return None
    k = n // 16
    dtype = np.dtype([("op", "u1"), ("len", "<u8"), ("cid", "<u2"), ("n", "<u4"),
                      ("rec", "<u8", (k, 2))])
    index = np.frombuffer(region, dtype=dtype)
    if not ((index["op"] == Opcode.MESSAGE_INDEX).all() and (index["n"] == n).all()):
        return None
    return index["cid"], index["rec"][:, :, 0], index["rec"][:, :, 1]


def _regular_plan(raw, cids, firsts, base, stride, by_id):
    """Byte range of each topic's doubles within a row, and of the sequence number."""
    spans = {}
    for cid, first in zip(cids, firsts.tolist(), strict=True):
        n = len(by_id[cid].names)
        (length,) = struct.unpack_from("<Q", raw, first + 1)
        if raw[first] != Opcode.MESSAGE or length != 26 + 8 * n or raw[first + _PAYLOAD + 1] != 1:
            return None  # not a little-endian float64 struct of the expected size
        start = first - base + _PAYLOAD + 4
        if start + 8 * n > stride:
            return None
        spans[cid] = (start, start + 8 * n)
    return spans, int(firsts[0]) - base + 11


def _decode_port(raw, times, offsets, info: TopicInfo, start_ns, end_ns, path) -> TopicData | None:
    n_values = len(info.names)
    width = 4 + 8 * n_values
    first = int(offsets[0])
    (length,) = struct.unpack_from("<Q", raw, first + 1)
    if length - 22 != width:
        raise LogError(f"'{path}': topic '{info.topic}' message has {length - 22} data bytes, "
                       f"its schema needs {width}")
    sequences = _gather(raw, offsets + 11, 4).view("<u4").ravel()
    encapsulation = int(raw[first + _PAYLOAD + 1])
    values = _gather(raw, offsets + _PAYLOAD + 4, 8 * n_values).view(
        "<f8" if encapsulation & 1 else ">f8").astype(np.float64, copy=False)
    times = np.asarray(times, dtype=np.uint64)
    keep = None
    if start_ns is not None:
        keep = times >= start_ns
    if end_ns is not None:
        keep = (times <= end_ns) if keep is None else keep & (times <= end_ns)
    if keep is not None:
        if not keep.any():
            return None
        times, values, sequences = times[keep], values[keep], sequences[keep]
    return TopicData(info.topic, times / 1e9, times, values.reshape(len(times), n_values),
                     info.names, sequences)


def _concat(info: TopicInfo, parts: list[TopicData]) -> TopicData:
    n = len(info.names)
    if not parts:
        return TopicData(info.topic, np.zeros(0), np.zeros(0, dtype=np.uint64),
                         np.zeros((0, n)), info.names, np.zeros(0, dtype=np.uint32))
    ns = np.concatenate([p.log_time_ns for p in parts])
    values = np.concatenate([p.values for p in parts])
    seq = np.concatenate([p.sequences for p in parts])
    if len(ns) > 1 and np.any(np.diff(ns.astype(np.int64)) < 0):
        order = np.argsort(ns, kind="stable")
        ns, values, seq = ns[order], values[order], seq[order]
    return TopicData(info.topic, ns / 1e9, ns, values, info.names, seq)


def open_log(path: str, *, warn: bool = True) -> LogFile:
    """Open a recording for reading (a truncated file warns and reads what is complete)."""
    return LogFile(path, warn=warn)
