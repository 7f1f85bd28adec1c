"""The scenarios live in one package each under mcaframe.groups.scenarios; logs recorded under the
old flat module paths (mcaframe.groups.scenario_*) still replay."""

from __future__ import annotations

import importlib
import sys
import warnings
from pathlib import Path

import pytest

import mcaframe.groups
import mcaframe.log as mlog
from mcaframe.groups.moved_modules import MOVED, REMOVED, REMOVED_CLASSES
from mcaframe.groups.scenarios.table2 import scenario as table2
from mcaframe.log.errors import ReplayError
from mcaframe.log.rebuild import build_graph, rebuild_from_structure
from mcaframe.log.replay import check
from mcaframe.structure import Structure

GROUPS = Path(mcaframe.groups.__file__).parent
OLD_TABLE2 = {  # where the Table 2 scenario's classes were recorded from before the move
    "mcaframe.groups.scenarios.table2.tasks.": "mcaframe.groups.scenario_tasks.",
}


@pytest.fixture
def fresh_old_paths(monkeypatch):
    """Each test imports the old paths itself (and sees their warning), none leaks out."""
    for name in MOVED:
        monkeypatch.delitem(sys.modules, name, raising=False)


def test_groups_has_no_flat_scenario_files():
    assert sorted(p.name for p in GROUPS.glob("scenario_*.py")) == []
    packages = {p.parent.name for p in (GROUPS / "scenarios").glob("*/__init__.py")}
    assert packages == {"common", "table2", "fetch_and_place", "dual_arm", "person_tracking",
                        "tasks"}


@pytest.mark.parametrize("old", sorted(MOVED))
def test_an_old_path_names_its_new_location_and_serves_its_names(old, fresh_old_paths):
    with pytest.warns(DeprecationWarning, match=MOVED[old][0].replace(".", r"\.")):
        module = importlib.import_module(old)
    served: set[str] = set()
    for target in MOVED[old]:  # each name from the first new module that has it
        new = importlib.import_module(target)
        public = {n for n in vars(new) if not n.startswith("_")} - served
        assert public, target
        for name in public:
            assert getattr(module, name) is getattr(new, name)
        served |= public
    with pytest.raises(AttributeError, match="moved to"):
        module.no_such_name  # noqa: B018
    with pytest.raises(AttributeError, match=r"set it there"):
        module.run = None  # it would not reach the moved code


def test_an_unknown_old_looking_path_is_still_an_import_error(fresh_old_paths):
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("mcaframe.groups.scenario_nonexistent")


def test_a_log_with_old_class_paths_and_target_replays(tmp_path, fresh_old_paths):
    path = tmp_path / "table2.mcap"
    table2.run(sim=True, seed=1, duration=1.0, quiet=True, record=str(path))
    with mlog.open(str(path)) as log:
        recorded = log.structure.to_dict()
        for info in recorded["modules"]:
            for new_prefix, old_prefix in OLD_TABLE2.items():
                info["class"] = info["class"].replace(new_prefix, old_prefix)
        old = Structure.from_dict(recorded)
        assert any(m.class_path.startswith("mcaframe.groups.scenario_tasks.")
                   for m in old.modules)
        with pytest.warns(DeprecationWarning, match="table2"):
            rebuilt = rebuild_from_structure(old, live={"table2/a", "table2/a/task"})
        result = check(log, rebuilt, "a")
        assert result.passed and result.steps > 0
        assert max(result.errors.values()) == 0.0
        with pytest.warns(DeprecationWarning, match=r"scenarios\.table2\.scenario"):
            group = build_graph(old, target="mcaframe.groups.scenario_table2:build_group")
        assert [m.path for m in group.walk()] == [m.path for m in table2.build_group().walk()]


@pytest.mark.parametrize("removed", sorted(REMOVED))
def test_a_removed_module_says_what_replaced_it(removed):
    with pytest.raises(ModuleNotFoundError, match=r"runs as the task nets/tasks/\w+\.toml"):
        importlib.import_module(removed)


def test_a_log_naming_the_removed_fetch_task_replays_it_played_and_says_why_not_live(tmp_path):
    path = tmp_path / "table2.mcap"
    table2.run(sim=True, seed=1, duration=1.0, quiet=True, record=str(path))
    with mlog.open(str(path)) as log:
        recorded = log.structure.to_dict()
        (info,) = [m for m in recorded["modules"] if m["path"] == "table2/a/task"]
        info["class"] = "mcaframe.groups.scenario_fetch_task.FetchTask"  # as old logs hold it
        old = Structure.from_dict(recorded)
        with pytest.raises(ReplayError, match=r"cannot rebuild 'table2/a/task'.*FetchTask "
                                              r"state machine was removed"):
            rebuild_from_structure(old, live={"table2/a/task"})
        rebuilt = rebuild_from_structure(old, live=set())  # every module played from the log
        played = next(m for m in rebuilt.walk() if m.path == "table2/a/task")
        assert played.recorded_class == "mcaframe.groups.scenario_fetch_task.FetchTask"


@pytest.mark.parametrize("removed", sorted(REMOVED_CLASSES))
def test_a_log_naming_a_removed_class_says_what_replaced_it_when_checked(removed, tmp_path):
    path = tmp_path / "table2.mcap"
    table2.run(sim=True, seed=1, duration=0.2, quiet=True, record=str(path))
    with mlog.open(str(path)) as log:
        recorded = log.structure.to_dict()
    (info,) = [m for m in recorded["modules"] if m["path"] == "table2/a/task"]
    info["class"] = removed  # as an older log holds it
    old = Structure.from_dict(recorded)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # an old path (warned elsewhere)
        with pytest.raises(ReplayError, match=r"cannot rebuild 'table2/a/task': class .* is "
                                              r"gone: .* runs as the task nets/tasks/\w+\.toml"):
            rebuild_from_structure(old, live={"table2/a/task"})
