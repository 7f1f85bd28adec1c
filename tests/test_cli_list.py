"""`mcaframe --version` and `mcaframe list`: what is installed, found as the commands find it."""

import json
from importlib.metadata import version

import pytest

import mcaframe
from mcaframe.cli import main


def test_version_is_the_installed_distributions(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"mcaframe {version('mcaframe')}"
    assert mcaframe.__version__ == version("mcaframe")


def test_list_json_names_what_the_other_commands_accept(capsys):
    assert main(["list", "--json"]) == 0
    found = json.loads(capsys.readouterr().out)
    assert set(found) == {"targets", "scenarios", "demos", "benchmarks", "nets"}
    assert {"armar", "example"} <= set(found["targets"])
    assert "armar --scenario fetch-and-place" in found["scenarios"]
    assert {"kernel", "rt", "record", "peers", "net", "can", "armar", "servo"} <= \
        set(found["benchmarks"])
    assert "table2" in found["nets"] and "Table 2" in found["nets"]["table2"]
    assert all(summary for kind in found.values() for summary in kind.values())


def test_every_listed_benchmark_and_net_is_accepted(capsys):
    main(["list", "--json"])
    found = json.loads(capsys.readouterr().out)
    for net in found["nets"]:
        assert main(["net", "check", net, "--json"]) in (0, 1)
        assert json.loads(capsys.readouterr().out)
    for benchmark in found["benchmarks"]:
        with pytest.raises(SystemExit) as stop:
            main(["bench", benchmark, "--help"])
        assert stop.value.code == 0
    capsys.readouterr()


def test_list_one_kind_in_text(capsys):
    assert main(["list", "nets"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("nets:\n") and "table2" in out and "targets:" not in out
    with pytest.raises(SystemExit):
        main(["list", "robots"])
    assert "invalid choice: 'robots'" in capsys.readouterr().err
