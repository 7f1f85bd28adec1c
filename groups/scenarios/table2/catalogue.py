"""The task catalogue of the Table 2 world: the paper's three abstract subsystems A, B and C.

Each subsystem is a group (``a``, ``b``, ``c``, gated by the task runner) with its task
interface ``task`` inside (`tasks.WorkInterface`); each offers one action, ``work``: a task of
random length drawn from ``[shortest, longest]`` seconds, worked on only while the group is
active. Paths are relative to the world's root group, which holds the runner.
"""

from __future__ import annotations

from mcaframe.task.catalogue import ActionSpec, Catalogue, ParameterSpec, SubsystemSpec

SUBSYSTEMS = ("a", "b", "c")
LENGTH_RANGE = (0.0, 60.0)
SHORTEST_S, LONGEST_S = 0.2, 1.5


def catalogue() -> Catalogue:
    """The catalogue ``nets/tasks/table2.toml`` names (``[task] catalogue``)."""
    return Catalogue(
        "table2",
        subsystems=tuple(SubsystemSpec(name, group=name, interface=f"{name}/task",
                                       actions=("work",),
                                       doc=f"subsystem {name.upper()} of the paper's Table 2")
                         for name in SUBSYSTEMS),
        actions=(ActionSpec("work", (
            ParameterSpec("shortest", range=LENGTH_RANGE, default=SHORTEST_S,
                          doc="shortest task length (s)"),
            ParameterSpec("longest", range=LENGTH_RANGE, default=LONGEST_S,
                          doc="longest task length (s); not below shortest")),
            doc="work on a task of random length while active, then report it done"),),
        doc="the seed paper's Table 2 experiment: three subsystems that execute tasks",
    )
