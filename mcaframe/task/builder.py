"""Writing a task in Python: `TaskBuilder` gives the same `TaskSpec` as the TOML file.

    task = (TaskBuilder("fetch")
            .subtask("grasp", "right_arm", "grasp", parameters={"object": "bottle"},
                     when="person_detected", on_failure="retry 1")
            .subtask("drive", "platform", "drive_to", parameters={"goal": "table"},
                     after=["grasp"])
            .build())

Messages about a subtask name the file and line of its ``subtask(...)`` call.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Mapping

from mcaframe.task.errors import TaskFormatError
from mcaframe.task.messages import text
from mcaframe.task.spec import DEFAULT_POLICY, FailurePolicy, SubtaskSpec, TaskSpec


class TaskBuilder:
    """Fluent construction of a `TaskSpec`; ``build()`` runs the same checks as reading TOML."""

    def __init__(self, name: str, *, repeat: bool = False, doc: str = "",
                 catalogue: str | None = None, world: str | None = None):
        self.name, self.repeat, self.doc, self.catalogue = name, repeat, doc, catalogue
        self.world = world
        self._subtasks: list[SubtaskSpec] = []
        self._locations: dict = {(None, None): _caller()}

    def subtask(self, name: str, subsystems: str | Iterable[str], action: str, *,
                parameters: Mapping[str, object] | None = None,
                after: str | Iterable[str] = (), sync: str | None = None,
                when: str | None = None, on_failure: str | FailurePolicy | None = None,
                doc: str = "") -> TaskBuilder:
        where = _caller()
        self._locations[(name, None)] = where
        if isinstance(on_failure, str):
            policy = FailurePolicy.parse(on_failure)
            if policy is None:
                raise TaskFormatError(text("bad-failure-policy", where=where, subtask=name,
                                           value=on_failure), code="bad-failure-policy",
                                      field="on_failure")
        else:
            policy = on_failure or DEFAULT_POLICY
        self._subtasks.append(SubtaskSpec(
            name, (subsystems,) if isinstance(subsystems, str) else tuple(subsystems), action,
            tuple((parameters or {}).items()), (after,) if isinstance(after, str) else
            tuple(after), sync, when, policy, doc))
        return self

    def build(self) -> TaskSpec:
        return TaskSpec(self.name, tuple(self._subtasks), repeat=self.repeat, doc=self.doc,
                        catalogue=self.catalogue, world=self.world,
                        locations=self._locations)


def _caller() -> str:
    """"FILE:LINE" of the user's call into the builder."""
    frame = sys._getframe(2)
    return f"{frame.f_code.co_filename}:{frame.f_lineno}"
