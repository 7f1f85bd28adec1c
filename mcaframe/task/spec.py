"""A task description as data: subtasks, their order, synchronisation, events and failure
handling. `format.read_task` (TOML) and `builder.TaskBuilder` (Python) both produce a `TaskSpec`,
and the same description gives an equal `TaskSpec` either way.

Building one checks what needs no robot: names, known dependencies, no dependency cycle, valid
failure policies and alternatives. What needs the robot (actions, parameters, subsystems) is
checked against a catalogue by `check.check_task`.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType

from mcaframe.task.catalogue import valid_name
from mcaframe.task.errors import TaskFormatError
from mcaframe.task.messages import names, text

_POLICY = re.compile(
    r"^\s*(?:(?P<abort>abort)|retry\s+(?P<retries>\d+)(?:\s+then\s+(?:(?P<then_abort>abort)|"
    r"alternative\s+(?P<then_alt>\S+)))?|alternative\s+(?P<alt>\S+))\s*$")


@dataclass(frozen=True)
class FailurePolicy:
    """What a failure of a subtask leads to: up to ``retries`` new attempts, then ``then``
    ("abort": the whole task stops in the safe state, every subsystem ready; "alternative":
    subtask ``alternative`` runs instead and its completion counts as this one's).
    ``declared`` is False for the default (abort) of a subtask that names none: a runner with
    a replanner asks it instead."""

    retries: int = 0
    then: str = "abort"
    alternative: str | None = None
    declared: bool = True

    def __str__(self) -> str:
        final = "abort" if self.then == "abort" else f"alternative {self.alternative}"
        return f"retry {self.retries} then {final}" if self.retries else final

    @classmethod
    def parse(cls, value: str) -> FailurePolicy | None:
        """"abort", "retry 2", "alternative fetch_other", "retry 1 then alternative x"; None
        when ``value`` is none of them."""
        match = _POLICY.match(value) if isinstance(value, str) else None
        if match is None:
            return None
        if match.group("abort"):
            return cls()
        if match.group("alt"):
            return cls(0, "alternative", match.group("alt"))
        retries = int(match.group("retries"))
        if match.group("then_alt"):
            return cls(retries, "alternative", match.group("then_alt"))
        return cls(retries)


DEFAULT_POLICY = FailurePolicy(declared=False)


def freeze(value: object) -> object:
    """Lists become tuples, so parameter values compare and hash."""
    if isinstance(value, (list, tuple)):
        return tuple(freeze(v) for v in value)
    return value


@dataclass(frozen=True)
class SubtaskSpec:
    """One subtask: ``action`` with ``parameters`` on ``subsystems`` (one, or as many as the
    action occupies), after the subtasks in ``after``; ``sync`` names a synchronisation point
    (subtasks with the same ``sync`` start in one transition); ``when`` an event the start waits
    for; ``on_failure`` the failure policy."""

    name: str
    subsystems: tuple[str, ...]
    action: str
    parameters: tuple[tuple[str, object], ...] = ()
    after: tuple[str, ...] = ()
    sync: str | None = None
    when: str | None = None
    on_failure: FailurePolicy = DEFAULT_POLICY
    doc: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "subsystems", tuple(self.subsystems))
        object.__setattr__(self, "after", tuple(self.after))
        params = self.parameters.items() if isinstance(self.parameters, Mapping) \
            else self.parameters
        object.__setattr__(self, "parameters", tuple((k, freeze(v)) for k, v in params))

    @property
    def parameter_dict(self) -> dict[str, object]:
        return dict(self.parameters)


@dataclass(frozen=True)
class TaskSpec:
    """A whole task. ``repeat`` starts it again once every subtask is done (a cyclic task like
    the paper's Table 2 net); ``catalogue`` is a "module:attribute" reference to the catalogue
    the task is written for (optional); ``world`` names the world the target runs it in (the
    target's own choice of names; None for its default). ``locations`` maps (subtask or None,
    field or None) to "FILE:LINE" for messages; it does not take part in comparisons."""

    name: str
    subtasks: tuple[SubtaskSpec, ...]
    repeat: bool = False
    doc: str = ""
    catalogue: str | None = None
    world: str | None = None
    locations: Mapping[tuple[str | None, str | None], str] = field(
        default_factory=dict, compare=False, repr=False)
    inline_catalogue: object = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "subtasks", tuple(self.subtasks))
        object.__setattr__(self, "locations", MappingProxyType(dict(self.locations)))
        _check_structure(self)

    # ---- lookups
    def where(self, subtask: str | None = None, field: str | None = None) -> str:
        """Where (subtask, field) was written: "FILE:LINE", or "task 'NAME'"."""
        for key in ((subtask, field), (subtask, None), (None, field), (None, None)):
            if key in self.locations:
                return self.locations[key]
        return f"task '{self.name}'"

    def subtask(self, name: str) -> SubtaskSpec | None:
        return next((s for s in self.subtasks if s.name == name), None)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.subtasks)

    @property
    def standby(self) -> frozenset[str]:
        """Subtasks that run only as another's alternative."""
        return frozenset(s.on_failure.alternative for s in self.subtasks
                         if s.on_failure.alternative)

    @property
    def regular(self) -> tuple[SubtaskSpec, ...]:
        """Subtasks of the normal flow (all but the alternatives), in order."""
        standby = self.standby
        return tuple(s for s in self.subtasks if s.name not in standby)

    def alternative_of(self, name: str) -> str | None:
        """The subtask ``name`` stands in for, if it is an alternative."""
        return next((s.name for s in self.subtasks if s.on_failure.alternative == name), None)

    def with_subtasks(self, subtasks, **changes) -> TaskSpec:
        """A copy with other subtasks (an edit or a replanned task); locations are kept."""
        return replace(self, subtasks=tuple(subtasks), **changes)


def _error(spec: TaskSpec, code: str, at: str | None = None, at_field: str | None = None,
           **fields: object) -> TaskFormatError:
    where = spec.where(at, at_field)
    line = None
    file = None
    if ":" in where and where.rsplit(":", 1)[1].isdigit():
        file, number = where.rsplit(":", 1)
        line = int(number)
    return TaskFormatError(text(code, where=where, **fields), code=code, file=file, line=line,
                           field=at_field)


def _check_structure(spec: TaskSpec) -> None:
    if not valid_name(spec.name):
        raise _error(spec, "bad-name", None, "name", owner="task", name=spec.name)
    if not spec.subtasks:
        raise _error(spec, "no-subtasks", task=spec.name)
    seen: set[str] = set()
    for s in spec.subtasks:
        owner = f"subtask '{s.name}'"
        if not valid_name(s.name):
            raise _error(spec, "bad-name", s.name, None, owner="subtask", name=s.name)
        if s.name in seen:
            raise _error(spec, "duplicate-subtask", s.name, subtask=s.name)
        seen.add(s.name)
        for sub in s.subsystems:
            if not valid_name(sub):
                raise _error(spec, "bad-name", s.name, "subsystem", owner=owner, name=sub)
        if not s.subsystems:
            raise _error(spec, "missing-field", s.name, "subsystem", owner=owner,
                         field="subsystem")
        if s.sync is not None and not valid_name(s.sync):
            raise _error(spec, "bad-name", s.name, "sync", owner=owner, name=s.sync)
    known = names(spec.names)
    for s in spec.subtasks:
        for other in s.after:
            if other == s.name:
                raise _error(spec, "self-dependency", s.name, "after", subtask=s.name)
            if other not in seen:
                raise _error(spec, "unknown-dependency", s.name, "after", subtask=s.name,
                             other=other, known=known)
        alt = s.on_failure.alternative
        if alt is not None and alt not in seen:
            raise _error(spec, "unknown-alternative", s.name, "on_failure", subtask=s.name,
                         other=alt, known=known)
    _check_alternatives(spec)
    cycle = _cycle(spec)
    if cycle:
        raise _error(spec, "dependency-cycle", cycle[0], "after",
                     cycle=" -> ".join(cycle))


def _check_alternatives(spec: TaskSpec) -> None:
    owner: dict[str, str] = {}
    for s in spec.subtasks:
        alt = s.on_failure.alternative
        if alt is None:
            continue
        if alt == s.name:
            raise _error(spec, "alternative-loop", s.name, "on_failure",
                         cycle=f"{s.name} -> {s.name}")
        if alt in owner:
            raise _error(spec, "alternative-twice", s.name, "on_failure", other=alt,
                         first=owner[alt], second=s.name)
        owner[alt] = s.name
    for alt, failing in owner.items():
        standby = spec.subtask(alt)
        assert standby is not None
        waiter = next((s.name for s in spec.subtasks if alt in s.after), None)
        if standby.after or standby.sync or standby.when or waiter:
            field_name = "after" if standby.after else "sync" if standby.sync else \
                "when" if standby.when else None
            raise _error(spec, "alternative-in-flow", alt if waiter is None else waiter,
                         field_name if waiter is None else "after", other=alt, subtask=failing,
                         waiter=waiter or "none")
    for start in owner.values():  # a chain of alternatives must end
        chain, current = [start], spec.subtask(start)
        while current is not None and current.on_failure.alternative:
            nxt = current.on_failure.alternative
            if nxt in chain:
                raise _error(spec, "alternative-loop", start, "on_failure",
                             cycle=" -> ".join([*chain, nxt]))
            chain.append(nxt)
            current = spec.subtask(nxt)


def _cycle(spec: TaskSpec) -> list[str] | None:
    """A dependency cycle (first subtask repeated at the end), or None."""
    after = {s.name: s.after for s in spec.subtasks}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(name: str) -> list[str] | None:
        state[name] = 1
        stack.append(name)
        for other in after[name]:
            if state.get(other) == 1:
                return stack[stack.index(other):] + [other]
            if other not in state:
                found = visit(other)
                if found:
                    return found
        stack.pop()
        state[name] = 2
        return None

    for s in spec.subtasks:
        if s.name not in state:
            found = visit(s.name)
            if found:
                return found  # "a -> b": a runs after b
    return None
