"""`mcaframe net check|show` and `mcaframe bench net`: exit codes and JSON keys."""

from __future__ import annotations

import json

from mcaframe.cli import main
from mcaframe.petri import NetBuilder
from mcaframe.petri.pnml import write_pnml

CHECK_KEYS = {"places", "transitions", "states", "edges", "deadlocks", "dead_transitions",
              "live", "safe", "reversible", "p_invariants", "conflicts"}


def run_json(capsys, argv):
    code = main(argv)
    return code, json.loads(capsys.readouterr().out)


def test_check_table2_json(capsys):
    code, report = run_json(capsys, ["net", "check", "table2", "--json"])
    assert code == 0
    assert CHECK_KEYS <= set(report)
    assert report["states"] == 8 and report["deadlocks"] == []
    assert report["dead_transitions"] == [] and report["live"] is True
    assert report["live_transitions"] == [str(n) for n in range(1, 11)]
    assert report["safe"] is True and report["reversible"] is True
    assert report["p_invariants"] == [{"A1": 1, "A2": 1}, {"B1": 1, "B2": 1}, {"C1": 1, "C2": 1}]
    assert report["places"] == ["A1", "A2", "B1", "B2", "C1", "C2"]


def test_check_text_report(capsys):
    assert main(["net", "check", "table2"]) == 0
    out = capsys.readouterr().out
    assert "reachable markings: 8" in out and "A1 + A2; B1 + B2; C1 + C2" in out


def test_check_fails_on_deadlock(tmp_path, capsys):
    net = (NetBuilder("stuck").place("a", initial=1).place("b")
           .transition("go", ["a"], ["b"]).build())
    path = tmp_path / "stuck.pnml"
    write_pnml(net, path)
    code, report = run_json(capsys, ["net", "check", str(path), "--json"])
    assert code == 1
    assert report["deadlocks"] == [["go"]]


def test_check_fails_on_unsafe_ce_net(tmp_path, capsys):
    net = (NetBuilder("contact").place("a", initial=1).place("b", initial=1)
           .transition("t", ["a"], ["b"]).transition("u", ["b"], ["a"]).build())
    path = tmp_path / "contact.pnml"
    write_pnml(net, path)
    code, report = run_json(capsys, ["net", "check", str(path), "--json"])
    assert code == 1
    assert report["safe"] is False and report["deadlocks"] == [[]]


def test_check_literal_rule_option(capsys):
    code, report = run_json(capsys, ["net", "check", "table2", "--rule", "literal", "--json"])
    assert report["rule"] == "literal"
    assert report["dead_transitions"] == ["4", "5", "6", "7", "8", "9"]


def test_unknown_net_is_a_user_error(capsys):
    assert main(["net", "check", "no_such_net"]) == 1
    err = capsys.readouterr().err
    assert "'no_such_net' is neither a PNML file nor a registered net" in err
    assert "table2" in err


def test_show_writes_dot(tmp_path, capsys):
    out = tmp_path / "t2.dot"
    assert main(["net", "show", "table2", "-o", str(out)]) == 0
    assert "shape=circle" in out.read_text()


def test_bench_net_json_keys(capsys):
    code, result = run_json(capsys, ["bench", "net", "--json", "--firings", "2000",
                                     "--repeat", "1", "--n", "4", "3"])
    assert code == 0
    assert result["firings_per_s"] > 0
    assert [row["n"] for row in result["analysis"]] == [3, 4]
    assert [row["states"] for row in result["analysis"]] == [8, 16]
    assert all(set(row) >= {"n", "states", "seconds"} for row in result["analysis"])


def test_mode_option_reads_a_foreign_file_as_ce(tmp_path, capsys):
    net = (NetBuilder("loop", mode="pt").place("a", initial=1).place("b")
           .transition("go", ["a"], ["b"]).transition("back", ["b"], ["a"]).build())
    path = tmp_path / "loop.pnml"
    write_pnml(net, path)
    code, report = run_json(capsys, ["net", "check", str(path), "--mode", "ce", "--json"])
    assert code == 0 and report["mode"] == "ce" and report["live"] is True
