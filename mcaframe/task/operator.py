"""A task runner's operator commands: what a live view offers as `/mcaframe/task/<name>`.

- `cancel_current` `{"name"?}`: drop the running subtask (the only one when no name is given):
  its subsystems stop, what waited for it goes on (`TaskRunner.cancel_running`);
- `restart_current` `{"name"?}`: start the running subtask over (`TaskRunner.restart_running`);
- `drop` `{"name"}`: drop a pending subtask (`edits.cancel`; not `cancel`, which an arm's
  task interface offers for its running grasp);
- `reorder` `{"name", "after": [...]}`: a pending subtask now runs after exactly these;
- `insert` `{"subtask": {...}, "before"?: [...]}`: add a subtask, given as the table a task
  file has under `[subtasks.<name>]` plus its "name" (`edits.insert`).

Each change is compiled from where the task is and verified before it is queued; a refused one
answers with the verification's reasons (CommandRefused). A sound one is applied at the
runner's next cycle; the answer waits for that (up to APPLY_TIMEOUT_S) and says whether it was
applied, with the new net's version.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from mcaframe.errors import CommandRefused
from mcaframe.operator_command import Argument, OperatorCommand
from mcaframe.task.edits import cancel, insert, reorder
from mcaframe.task.errors import TaskEditError, TaskError, TaskFormatError, TaskRejected
from mcaframe.task.format import subtask_from_table

if TYPE_CHECKING:
    from mcaframe.task.runner import TaskRunner

APPLY_TIMEOUT_S = 5.0


def runner_commands(runner: TaskRunner) -> dict[str, OperatorCommand]:
    def current(restart: bool) -> OperatorCommand:
        what = "restart" if restart else "cancel"

        def act(name: str | None = None) -> dict:
            return _answer(runner, lambda: runner.queue_running(
                name, restart=restart, reason=f"operator: {what} running "
                f"'{runner.running_subtask(name)}'"))

        return OperatorCommand(act, {"name": Argument(
            "string", "the running subtask (may be left out when only one runs)",
            required=False)}, doc=f"{what} the running subtask", at_boundary=False)

    def drop_pending(name: str) -> dict:
        return _answer(runner, lambda: runner.queue_edit(
            cancel(name), reason=f"operator: drop '{name}'"))

    def reorder_pending(name: str, after: list[str]) -> dict:
        return _answer(runner, lambda: runner.queue_edit(
            reorder(name, after=after), reason=f"operator: '{name}' after {after}"))

    def insert_subtask(subtask: dict, before: list[str]) -> dict:
        table = dict(subtask)
        name = table.pop("name", None)
        if not isinstance(name, str) or not name:
            raise CommandRefused("insert: the subtask needs a \"name\" (a string) beside the "
                                 "fields of a [subtasks.<name>] table")
        try:
            spec = subtask_from_table(name, table, where="the insert request")
        except TaskFormatError as error:
            raise CommandRefused(f"insert: {error}") from None
        return _answer(runner, lambda: runner.queue_edit(
            insert(spec, before=before), reason=f"operator: insert '{name}' before {before}"))

    pending = "a pending subtask"
    return {
        "cancel_current": current(False),
        "restart_current": current(True),
        "drop": OperatorCommand(drop_pending, {"name": Argument("string", pending)},
                                  doc="drop a pending subtask", at_boundary=False),
        "reorder": OperatorCommand(reorder_pending, {
            "name": Argument("string", pending),
            "after": Argument("string[]", "the subtasks it runs after, exactly")},
            doc="make a pending subtask run after exactly the given ones", at_boundary=False),
        "insert": OperatorCommand(insert_subtask, {
            "subtask": Argument("object", "a [subtasks.<name>] table and its \"name\""),
            "before": Argument("string[]", "pending subtasks that wait for it",
                               required=False, default=[])},
            doc="add a subtask", at_boundary=False),
    }


def _answer(runner: TaskRunner, queue: Any) -> dict:
    """Verify and queue (refusals as CommandRefused with the reasons), then wait for the
    runner's cycle to apply it."""
    try:
        queued = queue()
    except TaskRejected as error:
        raise CommandRefused(f"{runner.path}: edit refused: "
                             + "; ".join(p.message for p in error.problems)) from None
    except (TaskEditError, TaskError) as error:
        raise CommandRefused(str(error)) from None
    applied = queued.wait(APPLY_TIMEOUT_S)
    if applied is False:
        raise CommandRefused(f"{runner.path}: edit '{queued.reason}' verified but not applied: "
                             + "; ".join(queued.problems))
    answer = {"edit": queued.reason, "applied": bool(applied),
              "net_version": queued.report.task_net.version,
              "subtasks": list(queued.task.names)}
    if applied is None:
        answer["note"] = (f"queued: applies at the runner's next cycle (none ran within "
                          f"{APPLY_TIMEOUT_S:g} s)")
    return answer
