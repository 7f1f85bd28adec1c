"""`mcaframe run --overrun POLICY` on the real clock: a 1 kHz loop slowed to ~20 Hz by a 50 ms
module is reported as overloaded (exit 0 under skip), and fails under escalate, after the
safe_state() hooks."""

from __future__ import annotations

import json

from mcaframe.cli import main

SLOW = ["run", "cli_targets:slow", "--rate", "1000", "--duration", "0.4"]


def test_default_policy_reports_the_overload_clearly(capsys):
    assert main([*SLOW, "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    (entry,) = result["overloaded"]
    # every cycle takes 50 ms against a 1 ms deadline
    assert entry["container"] == "main" and entry["overrun_fraction"] == 1.0
    assert entry["missed"] >= 40 * entry["cycles"] - entry["cycles"]
    assert entry["achieved_rate_hz"] < 25.0
    assert result["escalations"] == [] and result["exit_code"] == 0


def test_text_output_names_the_overload(capsys):
    assert main(SLOW) == 0
    captured = capsys.readouterr()
    assert "  overloaded: container 'main' overran in 100 % of" in captured.out
    assert "warning: container 'main' overloaded:" in captured.err


def test_escalate_brings_the_robot_to_its_safe_state_and_fails(capsys):
    assert main([*SLOW, "--overrun", "escalate:3/10", "--json"]) == 1
    result = json.loads(capsys.readouterr().out)
    assert "too many overruns" in result["reason"]
    (line,) = result["escalations"]
    assert line.startswith("container 'main': escalate (stop after 3 overruns in 10 cycles) "
                           "triggered at cycle 2: safe_state() called on robot/sleeper")
    assert result["stats"]["containers"]["main"]["cycles"] == 3


def test_escalate_safe_state_goes_on_and_still_fails(capsys):
    assert main([*SLOW, "--overrun", "main=escalate:2/10:safe-state", "--json"]) == 1
    result = json.loads(capsys.readouterr().out)
    assert result["reason"] == "end" and len(result["escalations"]) >= 2
    assert all(line.endswith("the run goes on and ends as failed")
               for line in result["escalations"])


def test_bad_policies_are_refused_before_the_run(capsys, tmp_path):
    log = tmp_path / "never.mcap"
    assert main([*SLOW, "--overrun", "escalate:5", "--record", str(log)]) == 1
    assert "overrun policy 'escalate:5': give OVERRUNS/WINDOW" in capsys.readouterr().err
    assert not log.exists()
    assert main(["run", "armar", "--scenario", "table2", "--sim", "--overrun", "skip"]) == 2
    assert "--overrun applies to a TARGET run" in capsys.readouterr().err
