"""Errors of the simulated world."""

from mcaframe.errors import MCAFrameError


class WorldError(MCAFrameError):
    """A world description is inconsistent (a script step, a shape, a target off the table)."""
