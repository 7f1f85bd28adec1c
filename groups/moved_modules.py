"""Old module paths of the scenarios, kept importable so that logs recorded before the scenarios
moved into ``mcaframe.groups.scenarios`` still replay.

A log stores each module's class path (``mcaframe.groups.scenario_fetch_task.FetchTask``) and
the demo printed replay TARGETs (``mcaframe.groups.scenario_fetch:build_group``); `mcaframe
replay` imports both. Importing an old path gives a stand-in module that looks each name up in
the module(s) the code now lives in, with a DeprecationWarning naming the new location.
Code that was removed (`REMOVED`, `REMOVED_CLASSES`: a module's `__removed__`) fails to import
with a message saying what replaced it, which `mcaframe replay` passes on: such a log still
replays with that module played from the log.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import types
import warnings
from typing import Any

_OLD = "mcaframe.groups."
_NEW = "mcaframe.groups.scenarios."

# old module -> the modules its names now live in, searched in this order
MOVED: dict[str, tuple[str, ...]] = {
    _OLD + "scenario_common": (_NEW + "common.run",),
    _OLD + "scenario_perception": (_NEW + "common.perception",),
    _OLD + "scenario_tasks": (_NEW + "table2.tasks", _NEW + "common.trigger"),
    _OLD + "scenario_table2": (_NEW + "table2.scenario",),
    _OLD + "scenario_fetch": (_NEW + "fetch_and_place.scenario", _NEW + "fetch_and_place.verdict"),
    _OLD + "scenario_fetch_faults": (_NEW + "fetch_and_place.faults",),
    _OLD + "scenario_fetch_bench": (_NEW + "fetch_and_place.bench",),
    _OLD + "scenario_dual_arm": (_NEW + "dual_arm.scenario", _NEW + "dual_arm.world",
                                 _NEW + "dual_arm.verdict"),
    _OLD + "scenario_tracking": (_NEW + "person_tracking.scenario",
                                 _NEW + "person_tracking.verdict"),
    _OLD + "scenario_tracking_task": (_NEW + "person_tracking.monitor",
                                      "mcaframe.groups.armar.tasks.mimic"),
    _OLD + "scenario_tracking_bearing": (_NEW + "person_tracking.bearing",),
    _OLD + "scenario_tracking_bench": (_NEW + "person_tracking.bench",),
}

FETCH_TASK_REMOVED = (
    "the FetchTask state machine was removed: fetch-and-place runs as the task "
    "nets/tasks/fetch_and_place.toml (a TaskRunner and ARMAR's task interfaces); a log that "
    "recorded it replays with that module played from the log, or record the run anew")
TRACKING_TASK_REMOVED = (
    "the TrackingTask state machine was removed: person tracking runs as the task "
    "nets/tasks/person_tracking.toml (a TaskRunner and ARMAR's task interfaces); a log that "
    "recorded it replays with that module played from the log, or record the run anew")
# removed module -> why, and what replaces it
DUAL_ARM_FOLLOWER_REMOVED = (
    "the dual-arm follower (HandFromObject) was removed: the dual-arm lift runs as the task "
    "nets/tasks/dual_arm.toml (a TaskRunner and ARMAR's task interfaces); a log that recorded "
    "it replays with that module played from the log, or record the run anew")
TABLE2_PLANNER_REMOVED = (
    "Table 2's stand-in planner and executor were removed: Table 2 runs as the task "
    "nets/tasks/table2.toml; a log that recorded them replays with them played from the log, "
    "or record the run anew")

REMOVED: dict[str, str] = {
    _OLD + "scenario_fetch_task": FETCH_TASK_REMOVED,
    _NEW + "fetch_and_place.task": FETCH_TASK_REMOVED,
    _NEW + "person_tracking.task": TRACKING_TASK_REMOVED,
    _NEW + "dual_arm.task": DUAL_ARM_FOLLOWER_REMOVED,
}

# classes removed from modules that still exist (a module's `__removed__`, which replay reads)
REMOVED_CLASSES: dict[str, str] = {
    _OLD + "scenario_tasks.TaskExecutor": TABLE2_PLANNER_REMOVED,
    _OLD + "scenario_tasks.TaskPlanner": TABLE2_PLANNER_REMOVED,
    _NEW + "table2.tasks.TaskExecutor": TABLE2_PLANNER_REMOVED,
    _NEW + "table2.tasks.TaskPlanner": TABLE2_PLANNER_REMOVED,
    _OLD + "scenario_dual_arm.HandFromObject": DUAL_ARM_FOLLOWER_REMOVED,
}


def removed_names(module: str) -> dict[str, str]:
    """What was removed from `module`, by name: the message saying what replaced it."""
    prefix = module + "."
    return {path[len(prefix):]: why for path, why in REMOVED_CLASSES.items()
            if path.startswith(prefix) and "." not in path[len(prefix):]}


class MovedModule(types.ModuleType):
    """Stands for an old module path: every attribute comes from the new module(s)."""

    def __init__(self, name: str, targets: tuple[str, ...]):
        super().__init__(name, f"moved to {', '.join(targets)}")
        self.__moved_to__ = targets
        self.__removed__ = removed_names(name)

    def __getattr__(self, attribute: str) -> Any:
        if attribute.startswith("__"):
            raise AttributeError(attribute)
        for target in self.__moved_to__:
            module = importlib.import_module(target)
            if hasattr(module, attribute):
                return getattr(module, attribute)
        raise AttributeError(f"module '{self.__name__}' (moved to "
                             f"{', '.join(self.__moved_to__)}) has no attribute '{attribute}'")

    def __setattr__(self, attribute: str, value: Any) -> None:
        # a name set here would not reach the code that reads it in the new module
        if not attribute.startswith("__"):
            raise AttributeError(f"cannot set '{attribute}' on '{self.__name__}': it moved to "
                                 f"{', '.join(self.__moved_to__)}; set it there")
        super().__setattr__(attribute, value)

    def __dir__(self) -> list[str]:
        names: set[str] = set()
        for target in self.__moved_to__:
            names.update(dir(importlib.import_module(target)))
        return sorted(names)


class _MovedFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds only the old paths in `MOVED` (and refuses those in `REMOVED`); asked after the
    ordinary finders found nothing."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname in REMOVED:
            raise ModuleNotFoundError(f"No module named '{fullname}': {REMOVED[fullname]}",
                                      name=fullname)
        if fullname not in MOVED:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)

    def create_module(self, spec):
        targets = MOVED[spec.name]
        warnings.warn(f"{spec.name} moved to {', '.join(targets)}; import it from there",
                      DeprecationWarning, stacklevel=2)
        return MovedModule(spec.name, targets)

    def exec_module(self, module) -> None:
        """Nothing to run: the names are looked up in the new modules on access."""


def install() -> None:
    """Make the old paths importable (once per process)."""
    if not any(isinstance(finder, _MovedFinder) for finder in sys.meta_path):
        sys.meta_path.append(_MovedFinder())
