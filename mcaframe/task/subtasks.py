"""Task descriptions with a subtask taken out: shared by the operator's edits of pending
subtasks and the cancel of a running one."""

from __future__ import annotations

from mcaframe.task.spec import SubtaskSpec, TaskSpec


def without_subtask(task: TaskSpec, name: str) -> TaskSpec:
    """``task`` without subtask ``name``; what waited for it waits for what it waited for."""
    subtask = task.subtask(name)
    assert subtask is not None, name
    kept = []
    for s in task.subtasks:
        if s.name == name:
            continue
        if name in s.after:
            after = [a for a in s.after if a != name]
            after += [a for a in subtask.after if a not in after]
            s = SubtaskSpec(s.name, s.subsystems, s.action, s.parameters, tuple(after),
                            s.sync, s.when, s.on_failure, s.doc)
        kept.append(s)
    return task.with_subtasks(kept)
