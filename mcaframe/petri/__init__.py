"""Condition/event and place/transition Petri nets: engine, analysis, PNML, drawing.

    from mcaframe.petri import NetBuilder, RandomPolicy, analyse
    net = (NetBuilder("arm")
           .place("ready", initial=1).place("active", group="arm")
           .transition("go", ["ready"], ["active"], event="person_detected")
           .transition("done", ["active"], ["ready"], event="grasp_done")
           .build())
    state = net.new_state()          # mutable marking; the Net never changes
    state.post_event("person_detected")
    report = analyse(net)            # reachability, deadlocks, liveness, invariants, ...
    report = analyse(net, max_memory=256 << 20, timeout=10)  # budgets; report.stopped_by
"""

from mcaframe.petri.analysis import NetReport, analyse
from mcaframe.petri.budget import Budget
from mcaframe.petri.errors import (
    BudgetError,
    GuardError,
    NetStructureError,
    NotEnabledError,
    PetriError,
    PNMLError,
)
from mcaframe.petri.guards import Guard
from mcaframe.petri.marking import OMEGA, Marking
from mcaframe.petri.net import Net, NetBuilder, Place, Transition
from mcaframe.petri.policy import Policy, PriorityPolicy, RandomPolicy
from mcaframe.petri.state import Firing, NetState

__all__ = [
    "Budget", "BudgetError", "Firing", "Guard", "GuardError", "Marking", "Net", "NetBuilder",
    "NetReport", "NetState", "NetStructureError", "NotEnabledError", "OMEGA", "PNMLError",
    "PetriError", "Place", "Policy", "PriorityPolicy", "RandomPolicy", "Transition", "analyse",
]
