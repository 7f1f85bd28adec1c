"""What modules record beside their ports reaches the one log of a parts run from the part that
runs them: the same topics, bytes and log times as one process with the same boundaries."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from mcaframe import log
from mcaframe.cli import main

TESTS = Path(__file__).parent


def _run(argv):
    done = subprocess.run([sys.executable, "-m", "mcaframe", *argv], cwd=TESTS,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-3000:]
    return done


def test_side_topics_of_a_parts_run_equal_one_process(tmp_path, capsys):
    from parts_targets import LOGGED_DEPLOYMENT

    deployment = tmp_path / "logged.toml"
    deployment.write_text(LOGGED_DEPLOYMENT)
    common = ["--deployment", str(deployment), "--sim", "--duration", "0.3", "--rate", "100"]
    assert main(["run", "parts_targets:logged_pair", *common, "--record",
                 str(tmp_path / "a.mcap"), "--json"]) == 0
    _run(["launch", "parts_targets:logged_pair", "--parts", "fast,slow", *common,
          "--record", str(tmp_path / "b.mcap"), "--timeout", "90"])
    alone, parts = log.open(tmp_path / "a.mcap"), log.open(tmp_path / "b.mcap")
    sides = ["/robot/counter/raw", "/robot/counter/notes", "/can/counter"]
    assert set(sides) <= set(alone.topics)
    assert set(parts.topics) == set(alone.topics)
    for topic in [*sides, "/robot/counter", "/robot/reader"]:
        a = sorted((t, data) for t, _, data in alone.messages(topic))
        b = sorted((t, data) for t, _, data in parts.messages(topic))
        assert len(a) >= 30 and a == b, topic  # 30 cycles, and the last flush at close
    notes = [value for _, value in parts.read_json("/robot/counter/notes")]
    assert notes[-1] == {"closed": True}
    assert parts.config["parts"] == {"robot/counter": "fast", "robot/reader": "slow"}
    described = {p["name"]: p for p in parts.config["deployment"]["parts"]}
    assert described["fast"]["rate_hz"] == 200 and described["fast"]["realtime"] is True
    assert described["log"]["record"] is True


def test_side_topics_of_a_real_time_parts_run_reach_the_log_to_the_last_batch(tmp_path):
    """On the real clock the batches wait in Zenoh's queues for the recording part's loop:
    the topics declared before the first cycle, every cycle's notes and the batch each part
    sends as it closes are in the log, and no part reports an error."""
    from parts_targets import LOGGED_DEPLOYMENT

    deployment = tmp_path / "logged.toml"
    deployment.write_text(LOGGED_DEPLOYMENT)
    done = _run(["launch", "parts_targets:logged_pair", "--parts", "fast,slow",
                 "--deployment", str(deployment), "--duration", "0.5",
                 "--record", str(tmp_path / "real.mcap"), "--timeout", "90"])
    assert "error" not in done.stderr.lower(), done.stderr[-3000:]
    parts = log.open(tmp_path / "real.mcap")
    assert {"/robot/counter/raw", "/robot/counter/notes", "/can/counter"} <= set(parts.topics)
    notes = [value for _, value in parts.read_json("/robot/counter/notes")]
    assert len(notes) >= 50 and notes[-1] == {"closed": True}  # 100 cycles at 200 Hz
    assert len(list(parts.messages("/can/counter"))) >= 50
