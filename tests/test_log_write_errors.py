"""A run never reports success when it lost data: a failed write (disk full, I/O error) surfaces
in the next cycle's observer hook, stops the run (or lets it go on unrecorded, by policy), and
the exit code and --json say so, with the seconds kept in the partial file."""

from __future__ import annotations

import errno
import io
import json
import subprocess

import pytest
from mcap.opcode import Opcode
from test_log_graphs import build, run

import mcaframe.log as mlog
from mcaframe.cli import main
from mcaframe.executor import Executor
from mcaframe.log.errors import LogWriteError, TruncatedLogWarning
from mcaframe.log.output import LogOutput


class _FillingDisk(io.RawIOBase):
    """A file that takes `room` bytes and then fails like a full disk (a short write first)."""

    def __init__(self, stream: io.FileIO, room: int):
        self.stream = stream
        self.room = room

    def writable(self) -> bool:
        return True

    def write(self, data) -> int:
        if self.room <= 0:
            raise OSError(errno.ENOSPC, "No space left on device")
        view = memoryview(data)[:self.room]
        n = self.stream.write(view)
        self.room -= n
        return n

    def close(self) -> None:
        self.stream.close()
        super().close()


# longer than the staging ring of any partition (65536 cycles at most): a full ring makes the
# loop thread flush itself, so the failure surfaces during the run however the writer thread
# is scheduled
LONG_S = 70.0


@pytest.fixture
def disk_with_room(monkeypatch):
    """LogOutput.open gives a stream that fails after `room[0]` bytes."""
    room = [200_000]
    opened = LogOutput.open

    def open_small(self):
        return _FillingDisk(opened(self), room[0])

    monkeypatch.setattr(LogOutput, "open", open_small)
    return room


def _readable_end(partial: str) -> float:
    with pytest.warns(TruncatedLogWarning):
        log = mlog.open(partial, relative=True)
    with log:
        return float(log.read("/robot/arm").times[-1])


@pytest.mark.parametrize("writer_thread", [True, False])
def test_a_full_disk_stops_the_run_and_says_what_was_kept(tmp_path, disk_with_room,
                                                          writer_thread):
    path = tmp_path / "full.mcap"
    plan = build().compile()
    recorder = mlog.Recorder(str(path), plan, writer_thread=writer_thread, flush_period_s=0.01)
    lines = []
    executor = Executor(plan, 1000.0, "sim", observers=[recorder], log=lines.append,
                        print_table=False)
    result = executor.run(duration=LONG_S)
    assert result.reason.startswith("recording failed: writing")
    assert "No space left on device" in result.reason
    cycles = executor.stats()["containers"]["main"]["cycles"]
    assert cycles < LONG_S * 1000  # stopped, not run to the end
    surfaced = [line for line in lines if "observer Recorder failed in on_cycle" in line]
    assert len(surfaced) == 1 and "the run stops" in surfaced[0]
    report = recorder.report()
    assert not report.complete and report.error and not path.exists()
    assert report.partial_file == str(tmp_path / "full.mcap.partial")
    assert 0 < report.seconds_kept < cycles / 1000.0
    assert report.seconds_kept == pytest.approx(_readable_end(report.partial_file))


def test_on_error_continue_runs_on_unrecorded_and_still_reports(tmp_path, disk_with_room):
    path = tmp_path / "full.mcap"
    plan = build().compile()
    # in the loop, a chunk every cycle: the disk fills up at the same cycle on every machine
    recorder = mlog.Recorder(str(path), plan, on_error="continue", writer_thread=False,
                             flush_period_s=1e-9)
    lines = []
    executor = Executor(plan, 1000.0, "sim", observers=[recorder], log=lines.append,
                        print_table=False)
    result = executor.run(duration=3.0)
    assert result.reason == "end"
    assert executor.stats()["containers"]["main"]["cycles"] == 3000
    assert any("goes on unrecorded" in line for line in lines)
    report = recorder.report()
    assert not report.complete and 0 < report.seconds_kept < 3.0
    assert report.seconds_kept == pytest.approx(_readable_end(report.partial_file))


def test_a_write_error_at_close_is_raised_there(tmp_path, disk_with_room):
    plan = build().compile()
    probe = mlog.Recorder(str(tmp_path / "probe.mcap"), plan, writer_thread=False)
    header = probe.bytes_written  # schemas, channels, metadata, attachments
    probe.discard()
    disk_with_room[0] = header + 100  # the description fits, the first chunk does not
    path = tmp_path / "end.mcap"
    recorder = mlog.Recorder(str(path), plan, writer_thread=False, flush_period_s=3600)
    run(plan, recorder, 100)  # all rows wait in the ring for close()
    with pytest.raises(LogWriteError, match="No space left on device"):
        recorder.close()
    report = recorder.report()
    assert not path.exists() and not report.complete and report.seconds_kept == 0.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["end.mcap.partial"]


class _DiskFullAfterFirstChunk(io.RawIOBase):
    """A file that takes the log's description and its first chunk whatever their size, then
    fails like a full disk: the loss is then the same however the writer thread is scheduled
    (a byte budget can fall inside the first chunk on a busy machine, and nothing is kept)."""

    def __init__(self, stream: io.FileIO):
        self.stream = stream
        self.chunks = 0

    def writable(self) -> bool:
        return True

    def write(self, data) -> int:
        if bytes(data[:1]) == bytes([Opcode.CHUNK]):  # a chunk goes out in one write
            self.chunks += 1
            if self.chunks > 1:
                raise OSError(errno.ENOSPC, "No space left on device")
        return self.stream.write(data)

    def close(self) -> None:
        self.stream.close()
        super().close()


def test_the_command_exits_nonzero_and_json_reports_the_loss(tmp_path, monkeypatch, capsys):
    opened = LogOutput.open
    monkeypatch.setattr(LogOutput, "open", lambda self: _DiskFullAfterFirstChunk(opened(self)))
    path = tmp_path / "run.mcap"
    code = main(["run", "example", "--sim", "--duration", str(LONG_S), "--record", str(path),
                 "--json"])
    out, err = capsys.readouterr()
    document = json.loads(out)
    assert code == 1 and document["exit_code"] == 1
    assert document["reason"].startswith("recording failed")
    recording = document["recording"]
    assert recording["complete"] is False and recording["partial_file"].endswith(".partial")
    assert recording["error"] in document["errors"]
    assert 0 < recording["seconds_kept"] < LONG_S
    assert "mcaframe: error: recording to" in err and "Traceback" not in err
    assert not path.exists()


def test_a_full_tmpfs(tmp_path, capsys):
    """The real thing where the test may mount a 1 MB tmpfs (root); else the same run with an
    injected full disk, so the case is always exercised."""
    mount = tmp_path / "small"
    mount.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mount)],
                             capture_output=True).returncode == 0
    patch = None
    if not mounted:
        patch = pytest.MonkeyPatch()
        opened = LogOutput.open
        patch.setattr(LogOutput, "open", lambda self: _FillingDisk(opened(self), 1 << 20))
    try:
        path = mount / "f.mcap"
        code = main(["run", "example", "--sim", "--duration", str(LONG_S), "--record",
                     str(path), "--json"])
        document = json.loads(capsys.readouterr().out)
        assert code == 1 and document["exit_code"] == 1 and document["errors"]
        recording = document["recording"]
        assert not recording["complete"] and "No space left on device" in recording["error"]
        assert 0 < recording["seconds_kept"] < LONG_S
        with pytest.warns(TruncatedLogWarning):
            log = mlog.open(recording["partial_file"], relative=True)
        with log:
            assert float(log.read("/example").times[-1]) == pytest.approx(
                recording["seconds_kept"])
        assert not path.exists()
    finally:
        if patch is not None:
            patch.undo()
        if mounted:
            subprocess.run(["umount", str(mount)], check=True)


def test_a_scenario_that_lost_its_log_is_no_success(tmp_path, disk_with_room, capsys):
    disk_with_room[0] = 100_000  # the header fits, the run does not
    path = tmp_path / "table2.mcap"
    code = main(["run", "armar", "--scenario", "table2", "--sim", "--record", str(path),
                 "--json"])
    verdict = json.loads(capsys.readouterr().out)
    assert code == 1 and verdict["success"] is False
    assert "No space left on device" in verdict["reason"]
    assert verdict["recording"]["complete"] is False and not path.exists()
    assert verdict["recording"]["partial_file"] == str(tmp_path / "table2.mcap.partial")
