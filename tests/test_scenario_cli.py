"""`mcaframe run armar --scenario NAME --sim --json` reaches the scenarios through their entry
points and prints the verdict with the documented keys."""

from __future__ import annotations

import json
from importlib.metadata import entry_points

import pytest

from mcaframe.cli import main
from mcaframe.nets.tasks import task_file

SCENARIOS = {
    "armar.table2": "mcaframe.groups.scenarios.table2.scenario:run",
    "armar.fetch-and-place": "mcaframe.groups.scenarios.fetch_and_place.scenario:run",
    "armar.dual-arm": "mcaframe.groups.scenarios.dual_arm.scenario:run",
    "armar.person-tracking": "mcaframe.groups.scenarios.person_tracking.scenario:run",
}
KEYS = {"scenario", "success", "metrics", "firings", "duration_s", "reason"}


def _registered() -> dict[str, str]:
    return {ep.name: ep.value for ep in entry_points(group="mcaframe.scenarios")}


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_scenario_entry_point_names_its_run_function(name):
    assert _registered().get(name) == SCENARIOS[name]


def test_run_scenario_json_verdict(capsys):
    code = main(["run", "armar", "--scenario", "table2", "--sim", "--json", "--seed", "3"])
    verdict = json.loads(capsys.readouterr().out)
    assert code == 0
    assert KEYS <= set(verdict)
    assert verdict["scenario"] == "table2" and verdict["success"] is True
    assert verdict["metrics"]["transitions_fired"] == 10
    # the planner's net for nets/tasks/table2.toml fired them
    code = main(["task", "check", str(task_file("table2")), "--json"])
    transitions = json.loads(capsys.readouterr().out)["transitions"]
    assert code == 0 and set(verdict["firings"]) <= set(transitions)
    assert {"sync.abc.start", "task.restart"} <= set(verdict["firings"])


def test_unknown_scenario_is_a_clear_error(capsys):
    code = main(["run", "armar", "--scenario", "juggling", "--sim"])
    assert code == 1
    assert "no scenario 'juggling'" in capsys.readouterr().err


def test_scenario_without_options_refuses_an_unknown_flag(capsys):
    code = main(["run", "armar", "--scenario", "table2", "--sim", "--slips", "1"])
    assert code == 1
    assert "takes no option '--slips 1'" in capsys.readouterr().err


def test_unknown_flag_without_a_scenario_is_a_usage_error(capsys):
    code = main(["run", "example", "--sim", "--duration", "0.01", "--slips", "1"])
    assert code == 2
    assert "unrecognized arguments: --slips 1" in capsys.readouterr().err


def test_scenario_options_reach_the_scenario(monkeypatch, capsys):
    """A scenario declares its flags with `add_arguments`; the CLI parses them and passes them
    as keyword arguments."""
    import mcaframe.cli.run as run_command

    seen = {}

    def scenario(**kwargs):
        seen.update(kwargs)
        return {"scenario": "probe", "success": True, "metrics": {}, "firings": [],
                "duration_s": 0.0, "reason": ""}

    scenario.add_arguments = lambda parser: parser.add_argument("--slips", type=int, default=0)

    class EntryPoint:
        name = "armar.probe"

        def load(self):
            return scenario

    monkeypatch.setattr(run_command, "entry_points", lambda group: [EntryPoint()])
    assert main(["run", "armar", "--scenario", "probe", "--sim", "--slips", "2"]) == 0
    assert seen["slips"] == 2 and seen["sim"] is True
    assert main(["run", "armar", "--scenario", "probe", "--sim", "--slipz", "2"]) == 1
    assert "has no option '--slipz 2'" in capsys.readouterr().err
