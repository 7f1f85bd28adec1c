"""Operator edits of a running task: reorder, cancel or insert pending subtasks.

Each function returns an edit for `TaskRunner.edit`, which applies it to the running task's
description and its progress, compiles the result from where the task is, verifies it, and
only then queues the swap; an edit touching a subtask that already started is refused with
`TaskEditError`.

    runner.edit(cancel("wave"))
    runner.edit(insert(SubtaskSpec("look", ("b",), "wait"), before=["lift"]))
    runner.edit(reorder("drive", after=["wave"]))
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

from mcaframe.task.compile import Progress
from mcaframe.task.errors import TaskEditError
from mcaframe.task.spec import SubtaskSpec, TaskSpec
from mcaframe.task.subtasks import without_subtask

Edit = Callable[[TaskSpec, Progress], TaskSpec]
"""An edit: the new task from the running one and its progress (`TaskRunner.edit` verifies
it before it is applied)."""


def _pending(task: TaskSpec, progress: Progress, name: str, what: str) -> SubtaskSpec:
    subtask = task.subtask(name)
    if subtask is None:
        raise TaskEditError(f"task '{task.name}': cannot {what} '{name}': no such subtask "
                            f"(subtasks: {', '.join(task.names)})")
    state = progress.states.get(name, "pending")
    if state != "pending":
        raise TaskEditError(f"task '{task.name}': cannot {what} '{name}': it is {state}; only "
                            "pending subtasks can be changed")
    return subtask


def cancel(name: str) -> Edit:
    """Drop pending subtask ``name``; what waited for it waits for what it waited for."""

    def edit(task: TaskSpec, progress: Progress) -> TaskSpec:
        _pending(task, progress, name, "cancel")
        owner = task.alternative_of(name)
        if owner is not None:
            raise TaskEditError(f"task '{task.name}': cannot cancel '{name}': it is the "
                                f"alternative of '{owner}' (change '{owner}' instead)")
        return without_subtask(task, name)

    return edit


def insert(subtask: SubtaskSpec, *, before: Iterable[str] = ()) -> Edit:
    """Add ``subtask`` (its own ``after`` says what it waits for); the pending subtasks in
    ``before`` wait for it."""
    before = tuple(before)

    def edit(task: TaskSpec, progress: Progress) -> TaskSpec:
        if task.subtask(subtask.name) is not None:
            raise TaskEditError(f"task '{task.name}': cannot insert '{subtask.name}': a subtask "
                                "of that name exists")
        for name in before:
            _pending(task, progress, name, "put a subtask before")
        changed = []
        for s in task.subtasks:
            if s.name in before and subtask.name not in s.after:
                s = SubtaskSpec(s.name, s.subsystems, s.action, s.parameters,
                                (*s.after, subtask.name), s.sync, s.when, s.on_failure, s.doc)
            changed.append(s)
        return task.with_subtasks([*changed, subtask])

    return edit


def reorder(name: str, *, after: Iterable[str]) -> Edit:
    """Pending subtask ``name`` now runs after exactly the subtasks in ``after``."""
    after = tuple(after)

    def edit(task: TaskSpec, progress: Progress) -> TaskSpec:
        s = _pending(task, progress, name, "reorder")
        changed = [SubtaskSpec(x.name, x.subsystems, x.action, x.parameters, after, x.sync,
                               x.when, x.on_failure, x.doc) if x.name == name else x
                   for x in task.subtasks]
        del s
        return task.with_subtasks(changed)

    return edit
