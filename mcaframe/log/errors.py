"""Errors and warnings of the recorder, the log reader and replay."""

from __future__ import annotations

from mcaframe.errors import MCAFrameError


class LogError(MCAFrameError):
    """A log file cannot be written or read as asked (names the file and what is wrong)."""


class ReplayError(MCAFrameError):
    """Replay or re-simulation cannot run: the graph cannot be rebuilt or does not match the log."""


class TruncatedLogWarning(UserWarning):
    """The file was cut off (crash or kill): data up to the last complete chunk is readable."""
