"""Failures fail: a module failure anywhere makes `mcaframe run` exit 1 (also with --json and
for scenarios), names the user's file and line, and is marked in the log. Also a TARGET module
(`test_run_failures:build_failing`)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from mcap.reader import make_reader

import mcaframe.log as mlog
from mcaframe import Group, Module
from mcaframe.cli import main
from mcaframe.executor import Executor
from mcaframe.log.failures import FAILURE_SCHEMA_NAME, FAILURES_TOPIC

FAIL_AT = 50


def _line_of(text: str) -> int:
    return next(n for n, line in enumerate(Path(__file__).read_text().splitlines(), 1)
                if text in line)


class Encoder(Module):
    """Counts its cycles; the left one loses its encoder at FAIL_AT."""

    sensor_outputs = ("n",)

    def __init__(self, name: str, fail_at: int | None = None):
        super().__init__(name)
        self.fail_at = fail_at

    def sense(self) -> None:
        if self.time.cycle == self.fail_at:
            raise RuntimeError("encoder lost")  # the user's line
        self.so[0] += 1.0


def build_failing() -> Group:
    """robot/left/encoder fails at cycle FAIL_AT; robot/right/encoder runs on; both exported."""
    robot = Group("robot")
    for side, fail_at in (("left", FAIL_AT), ("right", None)):
        group = robot.add(Group(side))
        group.add(Encoder("encoder", fail_at))
        group.export("so", group.child("encoder"))
        robot.export("so", group, rename={"n": f"n_{side}"})
    return robot


TARGET = "test_run_failures:build_failing"
RAISE_LINE = _line_of('raise RuntimeError("encoder lost")  # the user\'s line')


def test_a_subgroup_failure_exits_1_and_names_the_users_line(capsys):
    assert main(["run", TARGET, "--sim", "--cycles", "100", "--rate", "100"]) == 1
    out = capsys.readouterr().out
    assert out.startswith(f"{TARGET}: module error: module 'robot/left/encoder' failed")
    assert (f"FAILED: 'robot/left/encoder' in sense() at cycle {FAIL_AT} at "
            f"{__file__}:{RAISE_LINE} in sense(): RuntimeError: encoder lost") in out
    # the run stopped at the failure: the right side ran the failing cycle, no more
    assert "robot.so: n_left=50, n_right=51" in out


def test_json_reports_the_failure_with_path_phase_cycle_file_and_line(capsys):
    assert main(["run", TARGET, "--sim", "--cycles", "100", "--rate", "100", "--json"]) == 1
    document = json.loads(capsys.readouterr().out)
    assert document["exit_code"] == 1 and document["reason"].startswith("module error:")
    [failure] = document["failures"]
    assert {k: failure[k] for k in ("path", "unit", "phase", "cycle", "file", "line",
                                    "function", "type")} == {
        "path": "robot/left/encoder", "unit": "robot/left", "phase": "sense",
        "cycle": FAIL_AT, "file": __file__, "line": RAISE_LINE, "function": "sense",
        "type": "RuntimeError"}
    assert failure["time"] == FAIL_AT / 100 and failure["error"] == "RuntimeError: encoder lost"
    assert document["errors"] == [failure["message"]]


def test_keep_going_runs_the_other_groups_to_the_end_and_still_exits_1(capsys):
    code = main(["run", TARGET, "--sim", "--cycles", "100", "--rate", "100", "--json",
                 "--keep-going"])
    document = json.loads(capsys.readouterr().out)
    assert code == 1 and document["exit_code"] == 1 and document["reason"] == "end"
    assert [f["path"] for f in document["failures"]] == ["robot/left/encoder"]
    assert document["outputs"]["so"] == {"n_left": 50.0, "n_right": 100.0}


def test_keep_going_is_refused_for_a_scenario(capsys):
    assert main(["run", "armar", "--scenario", "table2", "--sim", "--keep-going"]) == 2
    assert "--keep-going applies to a plain run of TARGET" in capsys.readouterr().err


def test_the_real_time_executor_fails_the_run_too():
    result = Executor(build_failing().compile(), 200.0, "real", print_table=False,
                      log=lambda line: None, handle_signals=False).run(cycles=120)
    assert result.exit_code == 1 and [e.cycle for e in result.errors] == [FAIL_AT]
    assert result.errors[0].location.line == RAISE_LINE


def test_a_module_failure_makes_the_scenario_a_failure(monkeypatch, capsys):
    from mcaframe.groups.scenarios.table2.tasks import WorkInterface

    original = WorkInterface.control

    def control(self):
        if self.path == "table2/b/task" and self.ticks == 4:
            raise ValueError("task b: actuator model diverged")  # scenario failure line
        original(self)

    monkeypatch.setattr(WorkInterface, "control", control)
    assert main(["run", "armar", "--scenario", "table2", "--sim", "--json"]) == 1
    verdict = json.loads(capsys.readouterr().out)
    assert verdict["success"] is False and "module errors" in verdict["reason"]
    [failure] = verdict["failures"]
    assert (failure["path"], failure["phase"], failure["file"], failure["line"]) == (
        "table2/b/task", "control", __file__, _line_of("# scenario failure line"))


def test_the_log_marks_the_failed_group_and_log_info_shows_the_failure(tmp_path, capsys):
    path = tmp_path / "failed.mcap"
    assert main(["run", TARGET, "--sim", "--cycles", "100", "--rate", "100", "--keep-going",
                 "--record", str(path)]) == 1
    capsys.readouterr()
    with mlog.open(str(path), relative=True) as log:
        left, right, root = log.read("/robot/left"), log.read("/robot/right"), log.read("/robot")
        [(t, record)] = log.read_json(FAILURES_TOPIC)
    before, after = left.sequences < FAIL_AT, left.sequences >= FAIL_AT
    assert before.sum() == FAIL_AT and after.sum() == 100 - FAIL_AT
    # no frozen value passes as live: every element of the failed group is NaN from the
    # failing cycle on, the root's export of it too; the other group is untouched
    assert np.isfinite(left.values[before]).all() and np.isnan(left.values[after]).all()
    assert np.isnan(root["so.n_left"][after]).all()
    assert np.isfinite(root["so.n_left"][before]).all()
    assert np.isfinite(right.values).all() and right["encoder.so.n"][-1] == 100.0
    assert t == FAIL_AT / 100  # the log time of the failing cycle
    assert (record["path"], record["unit"], record["cycle"], record["line"]) == (
        "robot/left/encoder", "robot/left", FAIL_AT, RAISE_LINE)
    assert {m["topic"]: m["fields"] for m in record["marked"]} == {
        "/robot": ["so.n_left"], "/robot/left": ["so.n", "encoder.so.n"]}

    assert main(["log", "info", str(path)]) == 0
    out = capsys.readouterr().out
    assert (f"FAILURE: 'robot/left/encoder' in sense() at cycle {FAIL_AT} (t=0.5 s) at "
            f"{__file__}:{RAISE_LINE}: RuntimeError: encoder lost; 'robot/left' stopped") in out
    assert main(["log", "info", str(path), "--json"]) == 0
    assert [f["path"] for f in json.loads(capsys.readouterr().out)["failures"]] == [
        "robot/left/encoder"]


def test_the_failure_topic_has_a_json_schema_listing_its_fields(tmp_path):
    path = tmp_path / "failed.mcap"
    plan = build_failing().compile()
    with mlog.Recorder(str(path), plan) as recorder:
        Executor(plan, 100.0, observers=[recorder], log=lambda line: None).run(cycles=60)
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        channel = next(c for c in summary.channels.values() if c.topic == FAILURES_TOPIC)
        schema = summary.schemas[channel.schema_id]
        messages = [json.loads(m.data) for _, c, m in reader.iter_messages(
            topics=[FAILURES_TOPIC])]
    assert (channel.message_encoding, schema.encoding, schema.name) == (
        "json", "jsonschema", FAILURE_SCHEMA_NAME)
    document = json.loads(schema.data)
    fields = {"path", "unit", "phase", "cycle", "time", "error", "file", "line", "marked"}
    assert fields <= set(document["properties"]) and fields <= set(document["required"])
    [message] = messages
    assert set(document["required"]) <= set(message)  # the record has what its schema names
