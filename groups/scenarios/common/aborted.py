"""The verdict line of a task whose net ended in its safe state, shared by the task worlds."""

from __future__ import annotations

from collections.abc import Mapping, Sequence


def aborted_failure(failures: Sequence[Mapping]) -> str:
    """Why the task net aborted: the last subtask failure (a TaskRunner's ``failures``) that
    led there, or only that it aborted."""
    last = failures[-1] if failures else None
    why = (f"subtask '{last['subtask']}' failed on {last['subsystem']} with code "
           f"{last['failure']:g}") if last else "aborted"
    return f"the task net ended in its safe state (task.aborted): {why}"
