"""Operator commands with arguments: what `Module.operator_commands` may offer besides a
no-argument callable.

A live view offers each command as the service `/mcaframe/task/<name>`, whose request body is a
JSON object: the command's arguments (and "module" when several modules offer it). The
arguments are checked against their declarations before the command runs, so a command's code
sees only values of the declared JSON types; anything else is refused with CommandRefused
naming the argument, what it expected and what it got.

    def operator_commands(self):
        return {"drop": OperatorCommand(self.drop_pending, doc="drop a pending subtask",
                                          arguments={"name": Argument("string", "its name")})}

`at_boundary` (default True): the command runs in the module's container between two of its
cycles, as a no-argument command does. A command that is thread-safe on its own and may take
long (a task edit verifies a whole net) sets it False and runs in the caller's thread.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from mcaframe.errors import CommandRefused

JSON_TYPES = ("string", "number", "integer", "boolean", "object", "array", "string[]")


@dataclass(frozen=True)
class Argument:
    """One argument: its JSON type ("string[]" is an array of strings), what it means, and
    whether a request may leave it out (then the command gets `default`)."""

    type: str
    doc: str = ""
    required: bool = True
    default: Any = None

    def __post_init__(self) -> None:
        if self.type not in JSON_TYPES:
            raise ValueError(f"argument type must be one of {', '.join(JSON_TYPES)} "
                             f"(got {self.type!r})")

    def schema(self) -> dict:
        """Its JSON schema (what a Foxglove Service Call panel shows)."""
        if self.type == "string[]":
            return {"type": "array", "items": {"type": "string"}, "description": self.doc}
        return {"type": self.type, "description": self.doc}

    def accepts(self, value: Any) -> bool:
        if self.type == "string[]":
            return isinstance(value, list) and all(isinstance(v, str) for v in value)
        if isinstance(value, bool):
            return self.type == "boolean"
        kinds: dict[str, type | tuple[type, ...]] = {
            "string": str, "number": (int, float), "integer": int, "boolean": bool,
            "object": dict, "array": list}
        return isinstance(value, kinds[self.type])


@dataclass(frozen=True)
class OperatorCommand:
    """`action(**arguments)` once the request's arguments are checked."""

    action: Callable[..., object]
    arguments: Mapping[str, Argument] = field(default_factory=dict)
    doc: str = ""
    at_boundary: bool = True

    def checked(self, name: str, request: Mapping[str, Any]) -> dict[str, Any]:
        """The keyword arguments for `action` from a request, or CommandRefused naming the
        argument that is unknown, missing or of the wrong type."""
        known = ", ".join(self.arguments) or "none"
        for key in request:
            if key not in self.arguments:
                raise CommandRefused(f"'{name}' has no argument '{key}' (arguments: {known})")
        out = {}
        for key, argument in self.arguments.items():
            if key not in request:
                if argument.required:
                    doc = f": {argument.doc}" if argument.doc else ""
                    raise CommandRefused(f"'{name}' needs the argument '{key}' "
                                         f"({argument.type}{doc})")
                out[key] = argument.default
                continue
            value = request[key]
            if not argument.accepts(value):
                raise CommandRefused(f"'{name}': argument '{key}' must be {_a(argument.type)}, "
                                     f"got {value!r}")
            out[key] = value
        return out

    def __call__(self, **arguments: Any) -> object:
        return self.action(**arguments)


def as_command(offered: Callable[[], object] | OperatorCommand) -> OperatorCommand:
    """A module's offer as a command: a plain callable takes no arguments."""
    return offered if isinstance(offered, OperatorCommand) else OperatorCommand(offered)


def _a(json_type: str) -> str:
    names = {"string[]": "a list of strings", "integer": "an integer", "object": "an object",
             "array": "an array"}
    return names.get(json_type, f"a {json_type}")
