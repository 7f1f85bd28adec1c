"""Every shipped target and scenario runs without the kernel's unconnected-inputs warning: what
a scenario leaves undriven it declares (`Group.leave_open`), with a reason."""

from __future__ import annotations

import logging
import warnings
from importlib.metadata import entry_points

import pytest

from mcaframe.cli import main

SCENARIOS = sorted(ep.name for ep in entry_points(group="mcaframe.scenarios"))
TARGETS = sorted(ep.name for ep in entry_points(group="mcaframe.targets"))
VARIANTS = {"armar.dual-arm": [[], ["--no-sync"]]}


def _run_quietly(args: list[str], caplog) -> None:
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="mcaframe"), warnings.catch_warnings():
        warnings.simplefilter("error")  # any Python warning fails too
        main(args)
    noted = [r.getMessage() for r in caplog.records if "not driven by any edge" in
             r.getMessage()]
    assert noted == [], noted


def test_every_shipped_scenario_is_checked():
    assert {"armar.table2", "armar.fetch-and-place", "armar.dual-arm",
            "armar.person-tracking"} <= set(SCENARIOS)
    assert {"example", "armar"} <= set(TARGETS)


@pytest.mark.parametrize("name", SCENARIOS)
def test_a_scenario_runs_without_unconnected_input_warnings(name, caplog, capsys):
    target, _, scenario = name.partition(".")
    for options in VARIANTS.get(name, [[]]):
        # a short run: building, compiling and starting it is where the warning would come
        _run_quietly(["run", target, "--scenario", scenario, "--sim", "--duration", "0.2",
                      "--json", *options], caplog)
        assert capsys.readouterr().out.startswith("{")


@pytest.mark.parametrize("name", TARGETS)
def test_a_target_runs_without_unconnected_input_warnings(name, caplog, capsys):
    _run_quietly(["run", name, "--sim", "--cycles", "5", "--json"], caplog)
    assert capsys.readouterr().out.startswith("{")


def test_the_scenarios_declare_why_and_the_structure_carries_it():
    from mcaframe.groups.scenarios.fetch_and_place.scenario import build_group

    plan = build_group().compile()
    assert plan.unconnected == []
    why = plan.left_open
    # the task runner drives every subsystem's interface and AbortBrakes every disable: only
    # the contact wrenches the world does not model are left open, and the perception of the
    # person-following actions and events (nobody is followed here)
    wrenches = {f"fetch_and_place/armar.si.{arm}_ext_{axis}" for arm in ("left_arm", "right_arm")
                for axis in ("fx", "fy", "fz", "tx", "ty", "tz")}
    following = {e for e, reason in why.items()
                 if "nobody is followed" in reason or "no person-tracking" in reason}
    assert set(why) == wrenches | following
    assert "fetch_and_place/armar.si.platform_search_heading" in following
    assert "fetch_and_place/coordination.si.voice_heard" in following
    assert all("no contact wrench" in why[e] for e in wrenches)
    declared = {str(e.ref): e.declared_by for e in plan.structure().left_open}
    assert declared["fetch_and_place/armar.si.right_arm_ext_fz"] == "fetch_and_place"
