"""The run state a log implies at a moment: which groups were switched off, the net marking.

Neither is stored separately, because neither needs to be: a gated group runs its control pass
iff `source.co[element] > 0.5` (the gate in the structure), and a coordination module publishes
its marking as elements `m_<place>` of its vectors; both are recorded every cycle like every
other element. So the state at T is read from the last recorded values at or before T (for a
gate: the value that decided the next cycle). Activation set by hand with `plan.set_active` is
not in the log and cannot be shown.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from mcaframe.errors import StructureError
from mcaframe.render.errors import RenderError
from mcaframe.structure import Structure

GATE_THRESHOLD = 0.5
RECENT_S = 1.0  # read this much log before T first, not the whole log


@dataclass
class LogState:
    time: float  # seconds from the log's first message
    inactive: frozenset[str] = frozenset()


def log_state(log: Any, structure: Structure, at: float) -> LogState:
    """Inactive groups and net markings in the open log `log` at `at` s from its start."""
    if at < 0:
        raise RenderError(f"--at must be >= 0 s, got {at:g}")
    start = log.start_ns / 1e9
    duration = log.duration_s
    if at > duration + 1e-9:
        raise RenderError(f"{log.path}: --at {at:g} s is past the end of the log ({duration:g} s)")
    t = start + at
    state = LogState(time=at)
    inactive = set()
    for gate in structure.gates:
        value = _element_at(log, structure, gate.source, "co", gate.element, t)
        if value is not None and not value > GATE_THRESHOLD:
            inactive.add(gate.group)
    state.inactive = frozenset(inactive)
    return state


def coordination_module(structure: Structure, net: Any) -> str | None:
    """Path of the module running `net`: the one whose sensor outputs hold `m_<place>` for
    every place of the net (how a coordination module publishes its marking)."""
    from mcaframe.coordination import place_element

    wanted = {place_element(p.name) for p in net.places}
    for module in structure.leaves:
        if wanted <= set(module.vectors.so):
            return module.path
    return None


def marking_at(
    log: Any, structure: Structure, module: str, net: Any, at: float
) -> dict[str, int] | None:
    """Tokens per place of `net` at `at` s, as `module` published them (None: not yet)."""
    from mcaframe.coordination import place_element

    t = log.start_ns / 1e9 + at
    tokens = {}
    for place in net.places:
        value = _element_at(log, structure, module, "so", place_element(place.name), t)
        if value is None:
            return None
        tokens[place.id] = int(round(value))
    return tokens


def _element_at(
    log: Any, structure: Structure, path: str, vector: str, element: str, t: float
) -> float | None:
    """Last recorded value of one element at or before log time t (None: not recorded yet)."""
    try:
        slot = structure.slot(path, vector, element)
    except StructureError as error:
        raise RenderError(f"{log.path}: {error}") from None
    from mcaframe.log.schema import topic_layouts

    granularity = log.recording.get("granularity", "module")
    for layout in topic_layouts(structure, granularity):
        if layout.topic not in log.topics:
            continue
        positions = (layout.indices == slot).nonzero()[0]
        if positions.size == 0:
            continue
        data = log.read(layout.topic, start=max(0.0, t - RECENT_S), end=t)
        if len(data) == 0:  # a slow topic: look further back
            data = log.read(layout.topic, end=t)
        if len(data) == 0:
            return None
        return float(data.values[-1, int(positions[0])])
    return None
