"""The executor's own errors, all MCAFrameError subclasses so the CLI prints them."""

from mcaframe.errors import MCAFrameError


class ExecutorError(MCAFrameError):
    """The executor was configured or used wrongly (unknown container, bad rate, run twice)."""


class OverrunEscalation(ExecutorError):
    """An escalating overrun policy stopped the run: too many overruns within its window."""
