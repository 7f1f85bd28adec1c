"""Errors of the Petri net engine: each names the net element (and file line) at fault."""

from __future__ import annotations

from mcaframe.errors import MCAFrameError, ParameterError, StructureError


class PetriError(MCAFrameError):
    """Base of every error raised by mcaframe.petri."""


class NetStructureError(PetriError, StructureError):
    """A net is built wrongly: unknown place, duplicate id, weight not allowed in this mode."""


class NotEnabledError(PetriError):
    """fire() was asked for a transition that is not enabled in the current marking."""


class GuardError(PetriError):
    """A guard expression uses something a guard may not (calls, attributes, unknown names)."""


class BudgetError(PetriError, ParameterError):
    """An analysis budget (states, memory, time) is not a positive number."""


class PNMLError(PetriError):
    """A PNML file is malformed or unsafe; the message names the element id and line."""

    def __init__(self, message: str, *, source: str = "", element: str | None = None,
                 line: int | None = None):
        self.source = source
        self.element = element
        self.line = line
        where = source or "<pnml>"
        if line is not None:
            where += f":{line}"
        if element:
            where += f" (element '{element}')"
        super().__init__(f"{where}: {message}")
