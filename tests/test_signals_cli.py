"""Real signals to `python -m mcaframe run ... --record`: the stop hooks run (the CAN boards get
DISABLE), the log reads back complete with its summary, and the run reports itself interrupted
with exit code 128 + signal, for a TARGET run and for a scenario.

Each test waits for an event (a line on stderr, a file a hook writes), never a fixed sleep, and
every wait is bounded."""

from __future__ import annotations

import json
import os
import signal
import sys
from pathlib import Path

import can
import pytest
from child_process import ChildProcess

import mcaframe.log as mlog
from mcaframe.modules.can import protocol

TESTS = Path(__file__).resolve().parent


class Command(ChildProcess):
    """`python -m mcaframe ARGS`, run in ``out`` with the test hooks of cli_targets enabled."""

    def __init__(self, args: list[str], out: Path, stop_s: float = 0.0):
        env = dict(os.environ, MCAFRAME_TEST_OUT=str(out), MCAFRAME_TEST_STOP_S=str(stop_s),
                   PYTHONPATH=str(TESTS) + os.pathsep + os.environ.get("PYTHONPATH", ""))
        super().__init__([sys.executable, "-m", "mcaframe", *args], env=env, cwd=out)


def assert_complete_log(path: Path) -> None:
    """The recorder closed the file: it has its summary, statistics and the final stats."""
    with mlog.open(str(path)) as log:
        assert not log.truncated, log.missing
        assert log.statistics is not None and log.statistics.message_count > 0
        assert log.read_json("/mcaframe/stats")  # written by close()
        assert log.duration_s > 0.0


def disable_frames(path: Path) -> list[can.Message]:
    return [m for m in can.LogReader(str(path))
            if m.arbitration_id == protocol.COMMAND_ID and not m.is_rx
            and protocol.decode_command(bytes(m.data)) == (protocol.Command.DISABLE, 0)]


def last_logged_frame(path: Path, topic: str = "/can/robot/arm/driver") -> tuple[int, tuple]:
    """The last CAN frame the run's own log holds: (id, decoded command)."""
    with mlog.open(str(path)) as log:
        _, message = log.read_json(topic)[-1]
    frame = message["frames"][-1]
    assert not frame["rx"]
    return frame["id"], protocol.decode_command(bytes.fromhex(frame["data"]))


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_signal_stops_a_recorded_run_with_its_stop_hooks_and_summary(tmp_path, signum):
    log = tmp_path / "run.mcap"
    run = Command(["run", "cli_targets:example", "--duration", "60", "--rate", "200",
                   "--record", str(log), "--json"], tmp_path)
    run.wait_for_line("cycling")  # the run is under way
    run.process.send_signal(signum)
    code, out, err = run.finish()
    name = signal.Signals(signum).name
    assert code == 128 + signum, err
    result = json.loads(out)
    assert result["interrupted"] == name and result["exit_code"] == 128 + signum
    assert result["reason"] == f"interrupted by {name}"
    assert (tmp_path / "stopped").exists()  # the stop hooks ran
    assert_complete_log(log)


def test_boards_get_disable_when_a_run_is_interrupted(tmp_path):
    log = tmp_path / "arm.mcap"
    run = Command(["run", "cli_targets:can_arm", "--duration", "60", "--rate", "100",
                   "--record", str(log)], tmp_path)
    run.wait_for_line("cycling")
    run.process.send_signal(signal.SIGTERM)
    code, out, err = run.finish()
    assert code == 143, err
    assert "interrupted by SIGTERM" in out
    frames = list(can.LogReader(str(tmp_path / "frames.asc")))
    assert len(disable_frames(tmp_path / "frames.asc")) == 1  # the driver's stop hook
    assert frames[-1].arbitration_id == protocol.COMMAND_ID  # and nothing was sent after it
    assert_complete_log(log)
    # the run's own log ends its CAN topic with that DISABLE
    assert last_logged_frame(log) == (protocol.COMMAND_ID, (protocol.Command.DISABLE, 0))


def test_second_sigint_during_slow_stop_hooks_waits_for_them(tmp_path):
    log = tmp_path / "arm.mcap"
    run = Command(["run", "cli_targets:can_arm", "--duration", "60", "--rate", "100",
                   "--record", str(log)], tmp_path, stop_s=1.0)
    run.wait_for_line("cycling")
    run.process.send_signal(signal.SIGINT)
    run.wait_for_file(tmp_path / "stopping")  # the slow hook has begun (1 s)
    run.process.send_signal(signal.SIGINT)  # a user pressing Ctrl-C twice
    code, out, err = run.finish()
    assert code == 130, err
    assert "SIGINT again: waiting at most 5 s for the stop hooks" in err
    assert "exiting now" not in err
    assert (tmp_path / "stopped").exists()
    assert len(disable_frames(tmp_path / "frames.asc")) == 1  # the driver stopped after it
    assert_complete_log(log)
    assert last_logged_frame(log) == (protocol.COMMAND_ID, (protocol.Command.DISABLE, 0))


def test_interrupted_scenario_is_reported_as_interrupted_not_failed(tmp_path):
    run = Command(["run", "armar", "--scenario", "table2", "--duration", "60"], tmp_path)
    run.wait_for_line("clock")  # the executor started (table2 takes about 7 s of real time)
    run.process.send_signal(signal.SIGINT)
    code, out, err = run.finish()
    assert code == 130, err
    assert out.startswith("scenario table2: INTERRUPTED in "), out
    assert "reason:   interrupted by SIGINT after" in out and "FAILURE" not in out
