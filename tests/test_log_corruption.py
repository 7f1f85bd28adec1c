"""A damaged log never hands out a silently wrong value: every single-bit flip either reads back
exactly or is reported as the project's warning or error (and what is returned then is still
true); a chunk that claims to inflate to a gigabyte is refused without being inflated; every
reader error is one line on the command line."""

from __future__ import annotations

import json
import struct
import subprocess
import sys
import warnings
import zlib

import numpy as np
import pytest
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import Channel, ChunkIndex, DataEnd, Footer, Header, Schema, Statistics
from test_log_graphs import build

import mcaframe.log as mlog
from mcaframe.cli import build_parser, main
from mcaframe.errors import MCAFrameError
from mcaframe.log.errors import CorruptLogError, CorruptLogWarning, TruncatedLogWarning

PNML = '<?xml version="1.0"?><pnml><net id="n"/></pnml>'
OURS = (CorruptLogWarning, TruncatedLogWarning)


@pytest.fixture(scope="module")
def small_log(tmp_path_factory):
    """Six chunks of port traffic, JSON side topics, metadata, attachments and a summary."""
    path = tmp_path_factory.mktemp("flips") / "small.mcap"
    plan = build().compile()
    with mlog.Recorder(str(path), plan, writer_thread=False, flush_period_s=3600,
                       config={"target": "flips"}, net_pnml=PNML) as recorder:
        plan.start()
        partition = plan.partitions["main"]
        for k in range(300):
            partition.time.now = k * 0.001
            partition.time.dt = 0.001
            partition.cycle()
            recorder.on_cycle(partition, k * 0.001)
            if k % 50 == 49:
                recorder.log_firing(k * 0.001, "robot/net", f"t{k}", "tick")
                recorder.flush()
    return path


def read_all(path, **options) -> dict:
    """Everything a user reads from a log, in comparable form."""
    with mlog.open(str(path), **options) as log:
        out = {"config": log.config, "recording": log.recording, "nets": log.nets,
               "parameters": log.metadata.get("mcaframe.parameters"),
               "structure": log.structure, "duration": log.duration_s, "ports": {},
               "json": {}, "counts": {n: t.message_count for n, t in log.topics.items()}}
        for name, info in sorted(log.topics.items()):
            if info.kind == "port":
                data = log.read(name)
                out["ports"][name] = (data.names, {
                    int(t): (int(s), v.tobytes())
                    for t, s, v in zip(data.log_time_ns, data.sequences, data.values,
                                       strict=True)})
            elif info.kind == "json":
                out["json"][name] = log.read_json(name)
    return out


def _true_subset(got: dict, truth: dict) -> None:
    """After a warning: whatever was returned is what was recorded (parts may be missing)."""
    for name, (names, rows) in got["ports"].items():
        assert names == truth["ports"][name][0]
        for t, row in rows.items():
            assert truth["ports"][name][1][t] == row, (name, t)
    for name, entries in got["json"].items():
        assert all(entry in truth["json"][name] for entry in entries)
    for key in ("config", "recording", "nets", "structure"):
        assert got[key] in (truth[key], {}, None) or got[key] == truth[key], key


def _flip(whole: bytes, position: int, bit: int) -> bytes:
    data = bytearray(whole)
    data[position] ^= 1 << bit
    return bytes(data)


def _positions(path, whole: bytes, rng) -> list[int]:
    """60 random bytes, plus one in each kind of region (so each is always covered)."""
    with mlog.open(str(path)) as log:
        first = min(log.chunks, key=lambda ref: ref.offset)
        index = log.index
    summary_start = struct.unpack_from("<Q", whole, len(whole) - 8 - 29 + 9)[0]
    metadata_at = whole.index(b"mcaframe.config")
    attachment_at = whole.index(b"mcaframe.structure.json")
    regions = [
        first.offset + 60,                       # compressed records of a chunk
        first.offset + 9 + 24 + 1,               # the chunk's CRC field
        first.offset + 9 + 16 + 2,               # the chunk's uncompressed size
        first.offset + first.length + 20,        # a message index record
        metadata_at + 30,                        # a metadata record's entries
        attachment_at + 60,                      # the structure attachment's data
        summary_start + 40,                      # the summary
        len(whole) - 8 - 12,                     # the footer
        index.data_end + 3 if index.data_end else summary_start - 5,  # DataEnd
        20,                                      # the header record
    ]
    return regions + sorted(int(p) for p in rng.integers(0, len(whole), 60))


def test_sixty_bit_flips_read_back_exactly_or_are_reported(small_log, tmp_path, capsys):
    truth = read_all(small_log)
    whole = small_log.read_bytes()
    parser = build_parser()
    rng = np.random.default_rng(20)
    outcomes = {"exact": 0, "warned": 0, "refused": 0}
    for position in _positions(small_log, whole, rng):
        flipped = tmp_path / "flipped.mcap"
        flipped.write_bytes(_flip(whole, position, int(rng.integers(0, 8))))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                got = read_all(flipped)
            except MCAFrameError:
                outcomes["refused"] += 1
                got = None
        ours = [w for w in caught if issubclass(w.category, OURS)]
        others = [w for w in caught if not issubclass(w.category, OURS)]
        assert not others, (position, [str(w.message) for w in others])
        if got is not None:
            if ours:
                outcomes["warned"] += 1
                _true_subset(got, truth)
            else:
                assert got == truth, f"flip at byte {position} changed what is read, silently"
                outcomes["exact"] += 1
        for command in (["log", "info", str(flipped)], ["log", "verify", str(flipped)]):
            capsys.readouterr()
            args = parser.parse_args(command)
            try:  # what `mcaframe` does: only the project's errors become one-line messages
                args.func(args)
            except MCAFrameError:
                pass
            err = capsys.readouterr().err
            assert all(line.startswith("mcaframe: ") for line in err.splitlines()), err
    # the flips landed in chunks, indexes, definitions and the summary: each outcome occurs
    assert outcomes["warned"] and outcomes["exact"] and outcomes["refused"], outcomes


def test_a_damaged_chunk_is_skipped_with_its_offset_and_topics_or_refused(small_log, tmp_path):
    whole = small_log.read_bytes()
    with mlog.open(str(small_log)) as log:
        chunk = min(log.chunks, key=lambda ref: ref.offset)
        rows_per_chunk = len(log.read("/robot/arm")) // 6
    flipped = tmp_path / "value.mcap"
    flipped.write_bytes(_flip(whole, chunk.offset + chunk.length - 3, 4))  # compressed bytes
    with pytest.warns(CorruptLogWarning) as caught:
        with mlog.open(str(flipped)) as log:
            data = log.read("/robot/arm")
    message = str(caught[0].message)
    assert f"chunk at byte {chunk.offset}" in message and "/robot/arm" in message
    assert "log time 0.000..0.049 s" in message
    assert len(data) == 5 * rows_per_chunk and data.sequences[0] == rows_per_chunk
    with mlog.open(str(flipped), strict=True) as log, pytest.raises(CorruptLogError,
                                                                    match="chunk at byte"):
        log.read("/robot/arm")


def test_no_crc_reads_a_chunk_whose_crc_alone_is_wrong(small_log, tmp_path):
    whole = small_log.read_bytes()
    with mlog.open(str(small_log)) as log:
        chunk = min(log.chunks, key=lambda ref: ref.offset)
        truth = log.read("/robot/arm")
    flipped = tmp_path / "crc.mcap"
    flipped.write_bytes(_flip(whole, chunk.offset + 9 + 24, 0))  # the stored CRC
    with pytest.warns(CorruptLogWarning, match="fails its CRC check"):
        with mlog.open(str(flipped)) as log:
            assert len(log.read("/robot/arm")) == len(truth) * 5 // 6
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with mlog.open(str(flipped), verify_crc=False) as log:
            unchecked = log.read("/robot/arm")
    assert unchecked.values.tobytes() == truth.values.tobytes()


def test_verify_names_what_is_damaged(small_log, tmp_path, capsys):
    with mlog.open(str(small_log)) as log:
        chunk = sorted(log.chunks, key=lambda ref: ref.offset)[2]
        chunks = len(log.chunks)
    assert main(["log", "verify", str(small_log)]) == 0
    assert f"OK, {chunks} chunks" in capsys.readouterr().out
    whole = small_log.read_bytes()
    flipped = tmp_path / "damaged.mcap"
    flipped.write_bytes(_flip(whole, chunk.offset + 100, 0))
    assert main(["log", "verify", str(flipped), "--json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert not report["ok"] and len(report["problems"]) == 1
    assert f"chunk at byte {chunk.offset}" in report["problems"][0]


def test_the_reference_reader_checks_our_crcs(small_log):
    from mcap.reader import make_reader

    with open(small_log, "rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        messages = sum(1 for _ in reader.iter_messages())
        names = [m.name for m in reader.iter_metadata()]
    with mlog.open(str(small_log)) as log:
        assert messages == sum(t.message_count for t in log.topics.values())
    assert "mcaframe.config" in names


# ---- the chunk bomb ------------------------------------------------------------------------
GIB = 1 << 30


@pytest.fixture(scope="module")
def gigabyte_of_zeros():
    """An lz4 frame of 1 GiB of zeros (about 4 MB), made without holding the gigabyte."""
    import lz4.frame

    block = bytes(16 << 20)
    compressor = lz4.frame.LZ4FrameCompressor(compression_level=0)
    parts = [compressor.begin(source_size=GIB)]
    parts += [compressor.compress(block) for _ in range(GIB // len(block))]
    parts.append(compressor.flush())
    return b"".join(parts)


def _handmade(path, payload: bytes, declared: int, *, summary: bool = True) -> None:
    """A valid MCAP file with one port topic and one chunk that declares `declared` bytes."""
    def record(item) -> bytes:
        builder = RecordBuilder()
        item.write(builder)
        return builder.end()

    schema = Schema(id=1, name="bomb/msg/X", encoding="ros2msg", data=b"float64 x\n")
    channel = Channel(id=1, topic="/bomb", message_encoding="cdr", schema_id=1,
                      metadata={"mcaframe.fields": '["x"]', "mcaframe.kind": "port"})
    out = bytearray(b"\x89MCAP0\r\n")
    out += record(Header(profile="", library="handmade")) + record(schema) + record(channel)
    chunk_at = len(out)
    head = struct.pack("<QQQI", 0, 10**9, declared, 0) + struct.pack("<I", 3) + b"lz4"
    body = head + struct.pack("<Q", len(payload)) + payload
    out += struct.pack("<BQ", Opcode.CHUNK, len(body)) + body
    out += record(DataEnd(data_section_crc=0))
    if summary:
        start = len(out)
        summary_bytes = record(schema) + record(channel) + record(Statistics(
            message_count=declared // 43, schema_count=1, channel_count=1, attachment_count=0,
            metadata_count=0, chunk_count=1, message_start_time=0, message_end_time=10**9,
            channel_message_counts={1: declared // 43})) + record(ChunkIndex(
                message_start_time=0, message_end_time=10**9, chunk_start_offset=chunk_at,
                chunk_length=9 + len(body), message_index_offsets={1: chunk_at + 9 + len(body)},
                message_index_length=0, compression="lz4", compressed_size=len(payload),
                uncompressed_size=declared))
        out += summary_bytes
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, start, 0),
                         zlib.crc32(summary_bytes))
        out += record(Footer(summary_start=start, summary_offset_start=0, summary_crc=crc))
    out += b"\x89MCAP0\r\n"
    path.write_bytes(bytes(out))


@pytest.mark.parametrize("summary", [True, False])
def test_a_chunk_bomb_is_refused_without_inflating_it(tmp_path, gigabyte_of_zeros, summary):
    bomb = tmp_path / "bomb.mcap"
    _handmade(bomb, gigabyte_of_zeros, GIB, summary=summary)
    assert bomb.stat().st_size < 5 << 20
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with mlog.open(str(bomb)) as log:
            assert len(log.read("/bomb")) == 0
    damage = [str(w.message) for w in caught if issubclass(w.category, CorruptLogWarning)]
    assert len(damage) == 1 and "max_chunk_bytes" in damage[0] and str(GIB) in damage[0]
    with warnings.catch_warnings(), pytest.raises(CorruptLogError, match="max_chunk_bytes"):
        warnings.simplefilter("ignore", TruncatedLogWarning)  # no footer: summary=False
        mlog.open(str(bomb), strict=True)
    if not summary:
        return  # the command line is the same for both (below)
    # the command line, in a process of its own: one line, and no gigabyte allocated
    # VmHWM is this process's own peak (ru_maxrss would keep the forking pytest's across exec)
    probe = ("import sys\nfrom mcaframe.cli import main\ncode = main(sys.argv[1:])\n"
             "peak = [l.split()[1] for l in open('/proc/self/status') if l.startswith('VmHWM')]\n"
             "print('peak_kb', peak[0], file=sys.stderr)\nsys.exit(code)\n")
    for extra, code in ((["--limit", "3"], 0), (["--strict"], 1)):
        done = subprocess.run([sys.executable, "-c", probe, "log", "echo", str(bomb), "--topic",
                               "/bomb", *extra], capture_output=True, text=True, timeout=120)
        lines = done.stderr.splitlines()
        assert done.returncode == code, done.stderr
        assert int(lines[-1].split()[1]) < 512 * 1024  # kB: far below the gigabyte
        assert [line for line in lines[:-1] if line.startswith("mcaframe: ")] == lines[:-1]
        assert any("max_chunk_bytes" in line for line in lines[:-1])


def test_a_chunk_that_lies_about_its_size_is_cut_at_what_it_declares(tmp_path):
    import lz4.frame

    plenty = bytes(64 << 20)
    for store_size in (True, False):
        payload = lz4.frame.compress(plenty, compression_level=0, store_size=store_size)
        liar = tmp_path / f"liar_{store_size}.mcap"
        _handmade(liar, payload, 1 << 20)  # declares a megabyte, inflates to 64
        with pytest.warns(CorruptLogWarning) as caught, mlog.open(str(liar)) as log:
            assert len(log.read("/bomb")) == 0
        message = str(caught[0].message)
        assert "its header says 1048576" in message, message
