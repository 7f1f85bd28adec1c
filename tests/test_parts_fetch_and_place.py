"""Fetch-and-place as three parts in lock-step (execution, coordination, world) prints the
keys `mcaframe run` prints and the same metrics, to the last digit, as one process with the
same one-cycle boundaries (`mcaframe run --deployment`); the recording part's one MCAP file
holds the same topics as that process's log, every message the same bytes at the same log time
(the ports, and the side topics each part sends it: the drivers' CAN frames, /tf, the scenes,
the scans, the grid, the structure image), and says which part ran each module, so
`mcaframe graph` draws the parts from it."""

from __future__ import annotations

import json
import subprocess
import sys

from mcaframe.groups.armar.deployment import deployment
from mcaframe.groups.scenarios.fetch_and_place.scenario import run

DURATION = "4"  # person detected, the grasp under way: every part busy and talking


def test_three_parts_in_lock_step_equal_one_process_with_the_boundaries(tmp_path):
    alone = run(sim=True, quiet=True, duration=float(DURATION), deployment=deployment(),
                record=str(tmp_path / "alone.mcap"))
    plain = run(sim=True, quiet=True, duration=float(DURATION))
    launched = subprocess.run(
        [sys.executable, "-m", "mcaframe", "launch", "armar", "--parts",
         "execution,coordination,world", "--scenario", "fetch-and-place", "--sim", "--json",
         "--duration", DURATION, "--timeout", "150", "--record", str(tmp_path / "parts.mcap")],
        capture_output=True, text=True, timeout=200)
    parts = json.loads(launched.stdout)
    assert parts.pop("recording")["complete"]
    assert list(parts) == list(plain) == list(alone)
    assert list(parts["metrics"]) == list(alone["metrics"])
    for key in ("wall_s",):  # measured, not computed
        alone["metrics"].pop(key), parts["metrics"].pop(key)
    assert parts["metrics"] == alone["metrics"]
    assert parts["firings"] == alone["firings"] == ["look.start", "look.completed",
                                                    "grasp.start"]
    assert parts["duration_s"] == alone["duration_s"]
    assert parts["success"] == alone["success"] and parts["reason"] == alone["reason"]
    assert parts["failures"] == alone["failures"] == []
    for name in ("execution", "coordination", "world"):  # the output is prefixed per part
        assert f"[{name:<12}] part '{name}': 400 cycles" in launched.stderr
    _same_logs(tmp_path / "alone.mcap", tmp_path / "parts.mcap")


def _same_logs(alone_path, parts_path):
    import numpy as np

    from mcaframe import log

    alone, parts = log.open(alone_path), log.open(parts_path)
    assert set(parts.topics) == set(alone.topics)
    ports = [t for t in alone.topics if alone.topic(t).kind == "port"]
    assert "/fetch_and_place/armar" in ports and len(ports) > 10
    for topic in ports:
        a, b = alone.read(topic).values, parts.read(topic).values
        assert a.shape == b.shape and np.array_equal(a, b, equal_nan=True), topic
    # the side topics come from the parts that run their modules: the same bytes, log times
    sides = [t for t in alone.topics if t not in ports and t != "/mcaframe/stats"]
    for topic in ("/can/fetch_and_place/armar/right_arm/driver", "/tf", "/tf_static",
                  "/robot_description", "/fetch_and_place/bottle/scene",
                  "/fetch_and_place/armar/platform/front_laser/scan"):
        assert topic in sides and any(True for _ in alone.messages(topic)), topic
    for topic in sides:  # the reader yields chunk by chunk: compare in log-time order
        a = sorted((t, data) for t, _, data in alone.messages(topic))
        b = sorted((t, data) for t, _, data in parts.messages(topic))
        assert a == b, topic
    firings = "/fetch_and_place/coordination/firings"  # the task runner's, from its part
    assert [v for _, v in parts.read_json(firings)] == [v for _, v in alone.read_json(firings)]
    assert [v["transition"] for _, v in alone.read_json(firings)] == \
        ["look.start", "look.completed", "grasp.start"]
    where = parts.config["parts"]
    assert where["fetch_and_place/armar/right_arm/driver"] == "execution"
    assert where["fetch_and_place/coordination"] == "coordination"  # the task runner
    assert where["fetch_and_place/armar/right_arm/task/interface"] == "coordination"
    assert where["fetch_and_place/bottle"] == "world"
    _draws_the_parts(parts_path)


def _draws_the_parts(path):
    from mcaframe.render.graph_sources import load_source
    from mcaframe.render.parts_graph import parts_graph

    source = load_source(str(path))
    assert source.parts is not None
    dot = parts_graph(source.structure, source.parts).source
    for label in ("part execution · 500 Hz · real time",
                  "part coordination · 100 Hz · real time", "part world · 100 Hz · real time",
                  "part recorder · records the run"):
        assert label in dot
    assert 'class="sensor cross-part"' in dot and 'class="control cross-part"' in dot
