"""MCAP recording of all port traffic, reading logs back as numpy arrays, and replay.

`Recorder(path, plan)` is the executor observer; `mcaframe.log.open(path)` reads a log;
`read_structure(path)` gives the `Structure` stored in it.
"""

from mcaframe.log.errors import LogError, ReplayError, TruncatedLogWarning
from mcaframe.log.metadata import read_structure
from mcaframe.log.reader import LogFile, TopicData, open_log
from mcaframe.log.recorder import Recorder

open = open_log  # noqa: A001 - `mcaframe.log.open(path)` is the documented entry point

__all__ = [
    "LogError",
    "LogFile",
    "Recorder",
    "ReplayError",
    "TopicData",
    "TruncatedLogWarning",
    "open",
    "open_log",
    "read_structure",
]
