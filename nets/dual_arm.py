"""Coordination net of the dual-arm dumbbell lift (seed paper, Section 5, dual-arm tasks).

The dumbbell's centre follows one object trajectory, cut into segments (approach the handles,
close both grippers, lift, raise to the goal height); both arms' hand trajectories are derived
from it. The end of each segment is a synchronisation point: an arm that reaches it reports
`left_sync`/`right_sync` and is gated back to *ready* (its trajectory held), and only when both
are ready does the net start the next segment for both at once (Table 2's transition 7 pattern),
so neither arm can run ahead of the other by more than a segment's end.

`build(sync=False)` is the same task without those synchronisation transitions, the control
experiment (`load_net("dual_arm_no_sync")`): each arm has its own copy of the segment places and
starts its next segment as soon as it reports its own point. Only the go command that starts
both and the end of the task (both arms done) still join the arms.
"""

from __future__ import annotations

from mcaframe.petri import Net, Place, Transition

SEGMENTS = ("approach", "grasp", "lift", "raise")
GROUPS = ("left_arm", "right_arm")


def segment_place(segment: str, group: str | None = None) -> str:
    """The place marked while the task is in `segment`: one for both arms (`group` None, the
    synchronised net) or one per arm (the net without synchronisation)."""
    return f"seg_{segment}" if group is None else f"{group}_seg_{segment}"


def build(*, sync: bool = True) -> Net:
    """The net as Python: the source of dual_arm.pnml (with `sync=False`, of
    dual_arm_no_sync.pnml)."""
    places = [Place("at_start", initial=1, doc="dumbbell on its stand, arms at home")]
    if sync:
        places += [Place(segment_place(s), doc=f"segment '{s}' of the object trajectory")
                   for s in SEGMENTS]
    else:
        places += [Place(segment_place(s, arm), doc=f"{arm} in segment '{s}' of the object "
                         "trajectory") for arm in GROUPS for s in SEGMENTS]
    places += [Place("lifted", doc="dumbbell held at the goal height")]
    for arm in GROUPS:
        places += [Place(f"{arm}_ready", initial=1, doc=f"{arm} waits at a synchronisation point"),
                   Place(f"{arm}_active", group=arm, doc=f"{arm} follows its trajectory")]
    both_ready = ("left_arm_ready", "right_arm_ready")
    both_active = ("left_arm_active", "right_arm_active")
    first, last = SEGMENTS[0], SEGMENTS[-1]
    owners = (None,) if sync else GROUPS  # who has a copy of the segment places
    first_places = [segment_place(first, owner) for owner in owners]
    last_places = [segment_place(last, owner) for owner in owners]
    transitions = [
        Transition("t_left_sync", ["left_arm_active"], ["left_arm_ready"], name="left_sync",
                   event="left_sync", doc="the left hand reached its synchronisation point"),
        Transition("t_right_sync", ["right_arm_active"], ["right_arm_ready"], name="right_sync",
                   event="right_sync", doc="the right hand reached its synchronisation point"),
        Transition("t_start", ["at_start", *both_ready], [*first_places, *both_active],
                   name=f"start_{first}", event="go",
                   doc="the task begins: both arms start the first segment together"),
    ]
    for previous, segment in zip(SEGMENTS, SEGMENTS[1:], strict=False):
        if sync:
            transitions.append(Transition(
                f"t_start_{segment}", [segment_place(previous), *both_ready],
                [segment_place(segment), *both_active], name=f"start_{segment}",
                doc=f"both arms reached the end of '{previous}': start '{segment}' together"))
            continue
        for arm in GROUPS:
            side = arm.split("_")[0]
            transitions.append(Transition(
                f"t_{side}_start_{segment}",
                [segment_place(previous, arm), f"{arm}_ready"],
                [segment_place(segment, arm), f"{arm}_active"],
                name=f"{side}_start_{segment}",
                doc=f"{arm} reached the end of '{previous}': it starts '{segment}' at once"))
    transitions += [
        Transition("t_finish", [*last_places, *both_ready],
                   ["lifted", *both_ready], name="finish",
                   doc="both arms hold the dumbbell at the goal height"),
        Transition("t_restart", ["lifted"], ["at_start"], name="restart", event="restart",
                   doc="the operator puts the dumbbell back for another lift"),
    ]
    if sync:
        return Net("dual_arm", places, transitions, mode="ce",
                   doc="Lift a dumbbell with both arms, synchronised by the net "
                       "(seed paper, Sec. 5)")
    return Net("dual_arm_no_sync", places, transitions, mode="ce",
               doc="The dumbbell lift without synchronisation points: each arm on its own")
