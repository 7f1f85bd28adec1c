"""Coordination net of the dual-arm dumbbell lift (seed paper, Section 5, dual-arm tasks).

The dumbbell's centre follows one object trajectory, cut into segments (approach the handles,
close both grippers, lift, raise to the goal height); both arms' hand trajectories are derived
from it. The end of each segment is a synchronisation point: an arm that reaches it reports
`left_sync`/`right_sync` and is gated back to *ready* (its trajectory held), and only when both
are ready does the net start the next segment for both at once (Table 2's transition 7 pattern),
so neither arm can run ahead of the other by more than a segment's end.
"""

from __future__ import annotations

from mcaframe.petri import Net, Place, Transition

SEGMENTS = ("approach", "grasp", "lift", "raise")
GROUPS = ("left_arm", "right_arm")


def build() -> Net:
    """The net as Python (the same as dual_arm.pnml; a test keeps them equal)."""
    places = [Place("at_start", initial=1, doc="dumbbell on its stand, arms at home")]
    places += [Place(f"seg_{s}", doc=f"segment '{s}' of the object trajectory") for s in SEGMENTS]
    places += [Place("lifted", doc="dumbbell held at the goal height")]
    for arm in GROUPS:
        places += [Place(f"{arm}_ready", initial=1, doc=f"{arm} waits at a synchronisation point"),
                   Place(f"{arm}_active", group=arm, doc=f"{arm} follows its trajectory")]
    both_ready = ("left_arm_ready", "right_arm_ready")
    both_active = ("left_arm_active", "right_arm_active")
    transitions = [
        Transition("t_left_sync", ["left_arm_active"], ["left_arm_ready"], name="left_sync",
                   event="left_sync", doc="the left hand reached its synchronisation point"),
        Transition("t_right_sync", ["right_arm_active"], ["right_arm_ready"], name="right_sync",
                   event="right_sync", doc="the right hand reached its synchronisation point"),
        Transition("t_start", ["at_start", *both_ready], [f"seg_{SEGMENTS[0]}", *both_active],
                   name=f"start_{SEGMENTS[0]}", event="go",
                   doc="the task begins: both arms start the first segment together"),
    ]
    for previous, segment in zip(SEGMENTS, SEGMENTS[1:], strict=False):
        transitions.append(Transition(
            f"t_start_{segment}", [f"seg_{previous}", *both_ready],
            [f"seg_{segment}", *both_active], name=f"start_{segment}",
            doc=f"both arms reached the end of '{previous}': start '{segment}' together"))
    transitions += [
        Transition("t_finish", [f"seg_{SEGMENTS[-1]}", *both_ready], ["lifted", *both_ready],
                   name="finish", doc="both arms hold the dumbbell at the goal height"),
        Transition("t_restart", ["lifted"], ["at_start"], name="restart", event="restart",
                   doc="the operator puts the dumbbell back for another lift"),
    ]
    return Net("dual_arm", places, transitions, mode="ce",
               doc="Lift a dumbbell with both arms, synchronised by the net (seed paper, Sec. 5)")
