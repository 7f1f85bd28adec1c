"""`mcaframe run` and `python -m mcaframe`: real runs, and clear refusals of bad arguments."""

import json
import subprocess
import sys

from mcaframe.cli import main


def test_run_example_in_simulated_time_reports_json(capsys):
    assert main(["run", "example", "--sim", "--duration", "3", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["reason"] == "end" and result["exit_code"] == 0
    assert result["stats"]  # executor statistics came back
    # both axes settled on the stepped target (0 between 2 s and 4 s)
    assert abs(result["outputs"]["so"]["q_axis_a"]) < 0.05


def test_bad_arguments_are_refused_with_a_message(capsys):
    assert main(["run", "example", "--sim", "--duration", "1", "--rate", "fast"]) == 1
    assert "'fast' is not a number of Hz" in capsys.readouterr().err
    for bad in ("-1", "nan", "inf"):
        assert main(["run", "example", "--sim", "--duration", bad]) == 2
        assert "--duration must be a finite number of seconds > 0" in capsys.readouterr().err
    assert main(["run", "nothing_here", "--sim", "--duration", "1"]) == 1
    assert "unknown TARGET 'nothing_here'" in capsys.readouterr().err
    assert main(["run", "armar", "--scenario", "juggling", "--sim"]) == 1
    assert "no scenario 'juggling'" in capsys.readouterr().err


def test_python_dash_m_is_the_same_command():
    done = subprocess.run([sys.executable, "-m", "mcaframe", "--help"], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0
    for command in ("run", "graph", "net", "log", "replay", "bench", "demo"):
        assert command in done.stdout


def test_the_python_api_refuses_a_duration_that_is_not_finite():
    import pytest

    from mcaframe.executor import Executor, ExecutorError
    from mcaframe.groups.example import build_example

    plan = build_example().compile()
    for duration in (float("nan"), float("inf"), 0.0):
        with pytest.raises(ExecutorError, match="finite number of seconds"):
            Executor(plan, 100.0, "sim", print_table=False).run(duration=duration)
    with pytest.raises(ExecutorError, match="whole number"):
        Executor(plan, 100.0, "sim", print_table=False).run(cycles=2.5)
