"""JSON Schemas of a TaskRunner's log topics (``/<runner>/task_net``, ``/swaps``,
``/firings``), so Foxglove and any validator know their fields."""

from __future__ import annotations

from typing import Any

DRAFT = "https://json-schema.org/draft/2020-12/schema"
_NAMES = {"type": "array", "items": {"type": "string"}}

TASK_NET_SCHEMA_NAME = "mcaframe.TaskNet"
TASK_NET_SCHEMA: dict[str, Any] = {
    "$schema": DRAFT,
    "title": "task net",
    "description": "A net the task runner runs from now on: the first, or one swapped in after "
                   "a replan or an operator's edit, with the marking it starts from.",
    "type": "object",
    "properties": {
        "version": {"type": "integer", "minimum": 1, "description": "1 for the first net"},
        "reason": {"type": "string", "description": "initial, or why it was swapped in"},
        "task": {"type": "string", "description": "the task's name"},
        "subtasks": {**_NAMES, "description": "the task's subtasks, in file order"},
        "marked": {**_NAMES, "description": "the places marked when it takes over"},
        "pnml": {"type": "string", "description": "the net as PNML"},
    },
    "required": ["version", "reason", "task", "subtasks", "marked", "pnml"],
}

SWAP_SCHEMA_NAME = "mcaframe.TaskSwap"
SWAP_SCHEMA: dict[str, Any] = {
    "$schema": DRAFT,
    "title": "task net swap or refusal",
    "description": "A swap to a new net (kind swap: from, to, reason), or a replan or edit "
                   "that was refused, declined or discarded (kind replan-*/edit-*: the subtask "
                   "or reason, and the problems).",
    "type": "object",
    "properties": {
        "t": {"type": "number", "description": "run time (s)"},
        "kind": {"type": "string"},
        "from": {"type": "integer"}, "to": {"type": "integer"},
        "reason": {"type": "string"}, "subtask": {"type": "string"},
        "problems": _NAMES, "error": {"type": "string"},
    },
    "required": ["t", "kind"],
}

FIRING_SCHEMA_NAME = "mcaframe.TaskFiring"
FIRING_SCHEMA: dict[str, Any] = {
    "$schema": DRAFT,
    "title": "task net firing",
    "description": "A transition of the running task net fired, at the log time of its cycle.",
    "type": "object",
    "properties": {
        "transition": {"type": "string", "description": "the transition that fired"},
        "event": {"type": ["string", "null"], "description": "the event that enabled it"},
        "version": {"type": "integer", "minimum": 1, "description": "the net it fired in"},
        "subtask": {"type": ["string", "null"], "description": "the subtask it belongs to"},
        "marked": {**_NAMES, "description": "the places marked after the firing"},
    },
    "required": ["transition", "event", "version", "subtask", "marked"],
}


def declare(recorder, path: str) -> None:
    """Declare the runner's three topics with their schemas on ``recorder``."""
    for topic, name, schema in (("task_net", TASK_NET_SCHEMA_NAME, TASK_NET_SCHEMA),
                                ("swaps", SWAP_SCHEMA_NAME, SWAP_SCHEMA),
                                ("firings", FIRING_SCHEMA_NAME, FIRING_SCHEMA)):
        recorder.add_json_topic(f"/{path}/{topic}", name, schema)
