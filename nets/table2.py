"""The seed paper's coordination net (Section 4, Tables 1-2, Fig. 4) and its n-subsystem form.

Three subsystems A, B, C; place X1 means "X is active", X2 "X is ready"; m0 = all ready.
Transitions 1-3 end a subsystem's task, 4-10 start new tasks for one, two or all three
subsystems together (the synchronisation points 7-10). Under the side-condition firing rule this
gives the intended 8-state, live, safe, reversible net.

The scenario ``table2`` no longer runs this net: it runs the task ``tasks/table2.toml``, whose
compiled net has this net's reachability graph once projected onto the subsystems' ready/active
places (tests/test_task_table2.py). This net stays as the paper's reference for that test, the
net tools (``mcaframe net check table2``) and the benchmarks.

`table2_net()` is the source of ``table2.pnml`` (``python -m mcaframe.nets.regenerate``). The
generalisation to n subsystems (2n places, n "done" transitions and one "start" transition per
non-empty subset, n + 2^n - 1 in all) is what `mcaframe bench net` analyses for n = 8, 10, 12.
"""

from __future__ import annotations

from itertools import combinations
from string import ascii_uppercase

from mcaframe.petri import Net, Place, Transition
from mcaframe.petri.errors import NetStructureError

# Table 2 of the paper, row by row: (number, description, pre-condition, post-condition, event).
TABLE2_ROWS = (
    ("1", "Task of subsystem A is completed", ("A1",), ("A2",), "a_done"),
    ("2", "Task of subsystem B is completed", ("B1",), ("B2",), "b_done"),
    ("3", "Task of subsystem C is completed", ("C1",), ("C2",), "c_done"),
    ("4", "New task for subsystem A", ("A2", "B2", "C2"), ("A1", "B2", "C2"), "start_a"),
    ("5", "New task for subsystem B", ("A2", "B2", "C2"), ("A2", "B1", "C2"), "start_b"),
    ("6", "New task for subsystem C", ("A2", "B2", "C2"), ("A2", "B2", "C1"), "start_c"),
    ("7", "New tasks for subsystems A and B", ("A2", "B2", "C2"), ("A1", "B1", "C2"),
     "start_ab"),
    ("8", "New tasks for subsystems B and C", ("A2", "B2", "C2"), ("A2", "B1", "C1"),
     "start_bc"),
    ("9", "New tasks for subsystems A and C", ("A2", "B2", "C2"), ("A1", "B2", "C1"),
     "start_ac"),
    ("10", "New tasks for subsystems A, B and C", ("A2", "B2", "C2"), ("A1", "B1", "C1"),
     "start_abc"),
)

# Table 1 of the paper: the conditions.
TABLE1_ROWS = (
    ("A1", "Subsystem A is active"), ("A2", "Subsystem A is ready"),
    ("B1", "Subsystem B is active"), ("B2", "Subsystem B is ready"),
    ("C1", "Subsystem C is active"), ("C2", "Subsystem C is ready"),
)


def table2_net(*, events: bool = True, rule: str = "side-condition") -> Net:
    """The paper's Table 2 net. ``events=True`` binds each transition to its event name
    (a_done, start_ab, ...) as the coordination module uses it; ``events=False`` leaves every
    transition controllable (for simulation under a policy, e.g. the benchmark)."""
    places = [Place(pid, initial=1 if pid.endswith("2") else 0,
                    group=pid[0].lower() if pid.endswith("1") else None, doc=doc)
              for pid, doc in TABLE1_ROWS]
    transitions = [Transition(f"t{number}", pre, post, name=number,
                              event=event if events else None, doc=doc)
                   for number, doc, pre, post, event in TABLE2_ROWS]
    return Net("table2", places, transitions, mode="ce", rule=rule,
               doc="Coordinated task execution of three subsystems A, B, C (seed paper, Table 2)")


def subsystem_names(n: int) -> tuple[str, ...]:
    if not 1 <= n <= len(ascii_uppercase):
        raise NetStructureError(f"the Table 2 generalisation needs 1 <= n <= 26 subsystems, "
                                f"got {n}")
    return tuple(ascii_uppercase[:n])


def generalised_table2(n: int, *, events: bool = False) -> Net:
    """Table 2 for n subsystems: places X1 (active) and X2 (ready) per subsystem, m0 all ready;
    transitions 1..n end one task; then one transition per non-empty subset S (by size, then
    lexicographic) that needs every subsystem ready and starts the tasks of S together."""
    names = subsystem_names(n)
    places = []
    for x in names:
        places.append(Place(f"{x}1", group=x.lower(), doc=f"Subsystem {x} is active"))
        places.append(Place(f"{x}2", initial=1, doc=f"Subsystem {x} is ready"))
    transitions = [Transition(f"t{i + 1}", [f"{x}1"], [f"{x}2"], name=str(i + 1),
                              event=f"{x.lower()}_done" if events else None,
                              doc=f"Task of subsystem {x} is completed")
                   for i, x in enumerate(names)]
    ready = [f"{x}2" for x in names]
    number = n
    for size in range(1, n + 1):
        for subset in combinations(names, size):
            number += 1
            post = [f"{x}1" if x in subset else f"{x}2" for x in names]
            transitions.append(Transition(
                f"t{number}", ready, post, name=str(number),
                event=f"start_{''.join(subset).lower()}" if events else None,
                doc=f"New tasks for subsystems {', '.join(subset)}"))
    return Net(f"table2_n{n}", places, transitions, mode="ce",
               doc=f"Table 2 generalised to {n} subsystems")


def build() -> Net:
    """Registry entry point: `mcaframe.nets.load_net("table2")`."""
    return table2_net()
