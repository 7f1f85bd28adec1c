"""Module failures in a recording: a record of each, and marks so frozen values never pass as
live data.

When a module fails, the kernel stops its top-level group (the failure's *unit*): from the
failing cycle on, the unit's vectors keep whatever they last held. The recorder writes a topic
as fixed rows (a group topic is one contiguous range of the plan buffer per cycle, written as
blocks of cycles), so leaving the unit out of its topic would change the row layout mid-file.
Instead the recorder writes NaN into every element of the unit, and into the root's exported
elements copied from it, in every row from the failing cycle on: Foxglove draws a gap, numpy
readers see nan, and `replay --check` knows where comparing has to end. Each failure also gets
one JSON message on FAILURES_TOPIC (schema FAILURE_SCHEMA): who failed, in which phase, cycle
and time, with which error, where in the user's code, and which topics carry the marks.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable, Sequence

import numpy as np

from mcaframe.log.schema import TopicLayout
from mcaframe.structure import Structure

FAILURES_TOPIC = "/mcaframe/failures"
FAILURE_SCHEMA_NAME = "mcaframe.ModuleFailure"
_NULLABLE_STRING = {"type": ["string", "null"]}
FAILURE_SCHEMA = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "mcaframe module failure",
    "description": "A module raised in sense() or control(); from this cycle on the elements "
                   "listed in 'marked' are NaN in the log (the failed group no longer runs).",
    "type": "object",
    "properties": {
        "path": {"type": "string", "description": "full path of the module that raised"},
        "unit": {"type": "string", "description": "top-level group the failure stopped"},
        "container": {**_NULLABLE_STRING, "description": "executor container (partition)"},
        "phase": {"type": "string", "enum": ["sense", "control"],
                  "description": "the method that raised"},
        "cycle": {"type": "integer", "description": "the container's cycle number"},
        "time": {"type": ["number", "null"],
                 "description": "the cycle's time as the module saw it, s since the run's t0"},
        "error": {"type": "string", "description": "exception type and message"},
        "type": {"type": "string", "description": "exception type"},
        "file": {**_NULLABLE_STRING,
                 "description": "the user's source file where the exception was raised"},
        "line": {"type": ["integer", "null"], "description": "line in that file"},
        "function": {**_NULLABLE_STRING, "description": "function of that line"},
        "message": {"type": "string", "description": "the full report, as printed"},
        "marked": {
            "type": "array",
            "description": "elements written as NaN from this cycle on, per topic",
            "items": {"type": "object",
                      "properties": {"topic": {"type": "string"},
                                     "fields": {"type": "array", "items": {"type": "string"}}},
                      "required": ["topic", "fields"]},
        },
    },
    "required": ["path", "unit", "phase", "cycle", "time", "error", "type", "file", "line",
                 "marked"],
}


class FailureMarks:
    """Which recorded columns each failure freezes, per staging ring (one per container).

    `taps` maps a container name to the layouts its ring records, in column order. `links`
    are the plan's element links: a root export copied from a failed unit's slot is marked
    too, since it goes on repeating the frozen value."""

    def __init__(self, structure: Structure, links: Iterable,
                 taps: dict[str, Sequence[TopicLayout]]):
        # node path -> its buffer slots
        self._slots_of = {module.path: list(module.slots()) for module in structure.modules}
        self._nodes = [module.path for module in structure.modules]
        self._views = [(link.src, link.dst) for link in links if link.phase == "view"]
        self._columns: dict[str, tuple[np.ndarray, list[tuple[str, int, tuple[str, ...]]]]] = {}
        for name, layouts in taps.items():
            index = (np.concatenate([lay.indices for lay in layouts]) if layouts
                     else np.zeros(0, dtype=np.int64))
            spans, start = [], 0
            for layout in layouts:
                spans.append((layout.topic, start, layout.fields))
                start += len(layout.indices)
            self._columns[name] = (index, spans)
        self._lock = threading.Lock()
        self._marked = 0  # failures of the plan whose columns are marked
        self._written: set[int] = set()  # failures (by position) whose record is written
        self.logged = 0  # records written: the recorder's per-cycle check compares with it
        self._frozen: dict[str, np.ndarray] = {}  # container -> its ring's frozen columns
        self._pending: dict[int, dict] = {}  # records marked but not yet written

    def note(self, errors: Sequence, partition: str, t: float,
             log_json: Callable[[str, float, dict], None]) -> dict[str, np.ndarray | None]:
        """Take in the plan's failures (`errors`, as `Plan.errors`) as container `partition`
        records its cycle at log time `t`: new ones are marked at once, whichever container
        sees them first; each record is written by its own container's next recorded cycle,
        the failing one, so it carries that cycle's log time. Returns every container's
        frozen columns (None: nothing frozen) for its ring."""
        with self._lock:
            errors = list(errors)
            if len(errors) < self._marked:  # Plan.reset(): the failed groups run again
                self._marked = self.logged = len(errors)
                self._written = set(range(len(errors)))
                self._frozen.clear()
                self._pending.clear()
            for error in errors[self._marked:]:
                record, columns = self._mark(error)
                for name, hit in columns.items():
                    previous = self._frozen.get(name)
                    self._frozen[name] = hit if previous is None else np.union1d(previous, hit)
                self._pending[id(error)] = record
                self._marked += 1
            for number, error in enumerate(errors):
                if number in self._written or (error.container != partition
                                               and error.container in self._columns):
                    continue
                log_json(FAILURES_TOPIC, t, self._pending.pop(id(error)))
                self._written.add(number)
            self.logged = len(self._written)
            return {name: self._frozen.get(name) for name in self._columns}

    def frozen_slots(self, unit: str) -> np.ndarray:
        """Buffer slots that stop being live when `unit` fails."""
        inside = [path for path in self._nodes if path == unit or path.startswith(unit + "/")]
        slots = {slot for path in inside for slot in self._slots_of[path]}
        slots.update(dst for src, dst in self._views if src in slots)
        return np.fromiter(sorted(slots), dtype=np.int64, count=len(slots))

    def _mark(self, error) -> tuple[dict, dict[str, np.ndarray]]:
        """A ModuleError's record (FAILURE_SCHEMA) and, per container, the ring columns it
        freezes."""
        unit = error.unit or error.path
        slots = self.frozen_slots(unit)
        columns: dict[str, np.ndarray] = {}
        marked = []
        for name, (index, spans) in self._columns.items():
            hit = np.flatnonzero(np.isin(index, slots))
            if not hit.size:
                continue
            columns[name] = hit
            for topic, start, fields in spans:
                inside = hit[(hit >= start) & (hit < start + len(fields))] - start
                if inside.size:
                    marked.append({"topic": topic, "fields": [fields[k] for k in inside]})
        return {**error.to_dict(), "unit": unit, "marked": marked}, columns


def read_failure_times(log) -> list[tuple[float, dict]]:
    """(log time of the failing cycle in s, record) of every failure in an open log, in time
    order; empty when there was none (or the log predates failure records)."""
    if FAILURES_TOPIC not in log.topics:
        return []
    return log.read_json(FAILURES_TOPIC)


def read_failures(log) -> list[dict]:
    """The failure records of an open log, in time order."""
    return [record for _, record in read_failure_times(log)]
