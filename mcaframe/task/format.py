"""Reading a task description from TOML (`read_task`, `parse_task`): the file format of
docs/tasks.md. Errors are `TaskFormatError`s naming the file, the line and the field.

    [task]
    name = "fetch"
    [subtasks.grasp]
    subsystem = "right_arm"
    action = "grasp"
    parameters = { object = "bottle" }
    when = "person_detected"
    on_failure = "retry 1"
    [subtasks.drive]
    subsystem = "platform"
    action = "drive_to"
    parameters = { goal = "table" }
    after = ["grasp"]
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path
from typing import Any

from mcaframe.task.errors import TaskFormatError
from mcaframe.task.locate import Locator
from mcaframe.task.messages import text
from mcaframe.task.spec import FailurePolicy, SubtaskSpec, TaskSpec

TASK_FIELDS = ("name", "repeat", "doc", "catalogue", "world")
SUBTASK_FIELDS = ("subsystem", "subsystems", "action", "parameters", "after", "sync", "when",
                  "on_failure", "doc")
TOP_FIELDS = ("task", "subtasks", "catalogue")


def read_task(path: str | Path) -> TaskSpec:
    """The task in the TOML file ``path``."""
    path = Path(path)
    try:
        source = path.read_text(encoding="utf-8")
    except OSError as error:
        raise TaskFormatError(text("unreadable", where=str(path),
                                   detail=error.strerror or str(error)),
                              code="unreadable", file=str(path)) from None
    return parse_task(source, file=str(path))


def parse_task(source: str, *, file: str | None = None) -> TaskSpec:
    """The task in the TOML text ``source`` (``file`` names it in messages)."""
    name = file or "<task>"
    try:
        data = tomllib.loads(source)
    except tomllib.TOMLDecodeError as error:
        line = getattr(error, "lineno", None)
        detail = str(error)
        if line is None:  # Python < 3.14 puts the position in the text only
            found = re.search(r"\(at line (\d+), column \d+\)", detail)
            line = int(found.group(1)) if found else None
        where = f"{name}:{line}" if line else name
        raise TaskFormatError(text("toml-syntax", where=where, detail=detail), code="toml-syntax",
                              file=file, line=line) from None
    return _Reader(Locator(source, file), file).task(data)


def subtask_from_table(name: str, table: dict, *, where: str = "the subtask") -> SubtaskSpec:
    """Subtask ``name`` from the fields a ``[subtasks.<name>]`` table of a task file holds
    (an operator's insert request, say); errors name ``where`` and the field."""
    return _Reader(Locator("", where), None).subtask(name, table, {})


class _Reader:
    def __init__(self, locator: Locator, file: str | None):
        self.locator = locator
        self.file = file

    def error(self, code: str, table: tuple[str, ...], key: str | None,
              **fields: object) -> TaskFormatError:
        line = self.locator.line(table, key)
        return TaskFormatError(text(code, where=self.locator.where(table, key), **fields),
                               code=code, file=self.file, line=line, field=key)

    def typed(self, table: tuple[str, ...], owner: str, data: dict, key: str, kind: type | tuple,
              expected: str, default: Any = None) -> Any:
        if key not in data:
            return default
        value = data[key]
        if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
            raise self.error("wrong-type", table, key, owner=owner, field=key,
                             expected=expected, got=_describe(value))
        return value

    def unknown(self, table: tuple[str, ...], owner: str, data: dict,
                known: tuple[str, ...]) -> None:
        for key in data:
            if key not in known:
                raise self.error("unknown-field", table, key, owner=owner, field=key,
                                 known=", ".join(known))

    def task(self, data: dict) -> TaskSpec:
        self.unknown((), "the task file", data, TOP_FIELDS)
        head = self.typed((), "the task file", data, "task", dict, "a table", {})
        self.unknown(("task",), "[task]", head, TASK_FIELDS)
        name = self.typed(("task",), "[task]", head, "name", str, "a string")
        if name is None:
            raise self.error("missing-field", ("task",), None, owner="[task]", field="name")
        repeat = self.typed(("task",), "[task]", head, "repeat", bool, "true or false", False)
        doc = self.typed(("task",), "[task]", head, "doc", str, "a string", "")
        reference = self.typed(("task",), "[task]", head, "catalogue", str,
                               "a 'module:attribute' string")
        world = self.typed(("task",), "[task]", head, "world", str, "a world name")
        inline = None
        if "catalogue" in data:
            if reference is not None:
                raise self.error("bad-catalogue-reference", ("catalogue",), None,
                                 value="both [task] catalogue and a [catalogue] table")
            inline = self.typed((), "the task file", data, "catalogue", dict, "a table")
            from mcaframe.task.catalogue_toml import catalogue_from_dict
            inline = catalogue_from_dict(inline, self.locator, name)
        if reference is not None and ":" not in reference:
            raise self.error("bad-catalogue-reference", ("task",), "catalogue", value=reference)
        table = self.typed((), "the task file", data, "subtasks", dict, "a table of subtasks",
                           {})
        locations: dict = {(None, None): self.locator.where(("task",)),
                           (None, "name"): self.locator.where(("task",), "name"),
                           (None, "world"): self.locator.where(("task",), "world")}
        if not table:
            locations[(None, None)] = self.locator.where(("task",))
        subtasks = [self.subtask(key, value, locations) for key, value in table.items()]
        return TaskSpec(name, tuple(subtasks), repeat=repeat, doc=doc, catalogue=reference,
                        world=world, locations=locations, inline_catalogue=inline)

    def subtask(self, name: str, data: object, locations: dict) -> SubtaskSpec:
        table = ("subtasks", name)
        owner = f"subtask '{name}'"
        if not isinstance(data, dict):
            raise self.error("wrong-type", ("subtasks",), name, owner="[subtasks]", field=name,
                             expected="a table", got=_describe(data))
        locations[(name, None)] = self.locator.where(table)
        for key in data:
            locations[(name, key)] = self.locator.where(table, key)
        self.unknown(table, owner, data, SUBTASK_FIELDS)
        one = self.typed(table, owner, data, "subsystem", str, "a subsystem name")
        many = self.typed(table, owner, data, "subsystems", list, "a list of subsystem names")
        if one is not None and many is not None:
            raise self.error("both-subsystem-fields", table, "subsystems", subtask=name)
        if one is None and many is None:
            raise self.error("missing-field", table, None, owner=owner, field="subsystem")
        if many is not None and not all(isinstance(s, str) for s in many):
            raise self.error("wrong-type", table, "subsystems", owner=owner, field="subsystems",
                             expected="a list of subsystem names", got=_describe(many))
        locations.setdefault((name, "subsystem"), locations.get((name, "subsystems"),
                                                               locations[(name, None)]))
        action = self.typed(table, owner, data, "action", str, "an action name")
        if action is None:
            raise self.error("missing-field", table, None, owner=owner, field="action")
        parameters = self.typed(table, owner, data, "parameters", dict,
                                "a table of parameter values", {})
        for key in parameters:
            locations[(name, f"parameters.{key}")] = self.locator.where(
                (*table, "parameters"), key)
        after = data.get("after", [])
        if isinstance(after, str):
            after = [after]
        if not isinstance(after, list) or not all(isinstance(a, str) for a in after):
            raise self.error("wrong-type", table, "after", owner=owner, field="after",
                             expected="a list of subtask names", got=_describe(after))
        sync = self.typed(table, owner, data, "sync", str, "a synchronisation point name")
        when = self.typed(table, owner, data, "when", str, "an event name")
        doc = self.typed(table, owner, data, "doc", str, "a string", "")
        policy_text = self.typed(table, owner, data, "on_failure", str,
                                 "a failure policy string")
        policy = FailurePolicy(declared=False)
        if policy_text is not None:
            parsed = FailurePolicy.parse(policy_text)
            if parsed is None:
                raise self.error("bad-failure-policy", table, "on_failure", subtask=name,
                                 value=policy_text)
            policy = parsed
        return SubtaskSpec(name, tuple([one] if one is not None else many), action,
                           tuple(parameters.items()), tuple(after), sync, when, policy, doc)


def _describe(value: object) -> str:
    if isinstance(value, bool):
        return f"{str(value).lower()} (a boolean)"
    if isinstance(value, str):
        return f"'{value}' (a string)"
    if isinstance(value, (int, float)):
        return f"{value} (a number)"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a table"
    return type(value).__name__
