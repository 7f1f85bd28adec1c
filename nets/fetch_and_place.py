"""Coordination net of the fetch-and-place scenario (seed paper, Section 5, mobile manipulation).

All subsystems start *ready*. The right arm (and the head, which looks at the hand-over) become
*active* when the person is detected; a grasp confirmed by the wrist load activates the platform,
which drives to the table while the arm holds the bottle; placing is done by right arm, platform
and head together. A failed grasp is retried once (the `retry` token) and reported the second
time (`aborted`); a driver fault in any phase also ends in `aborted`, with every subsystem gated
back to ready: the net-driven safe state. `finished` and `aborted` return to `waiting` on the
operator's `restart`, so the net is deadlock-free, live and reversible (`mcaframe net check`).
"""

from __future__ import annotations

from mcaframe.petri import Net, Place, Transition

GROUPS = ("right_arm", "platform", "head")

PLACES = (
    # (id, initially marked, group bound to it, doc)
    ("waiting", 1, None, "waiting for the person to offer the bottle"),
    ("grasping", 0, None, "first grasp attempt"),
    ("regrasping", 0, None, "second grasp attempt after a failed one"),
    ("retry", 1, None, "one retry of the grasp is still available"),
    ("driving", 0, None, "carrying the bottle to the table"),
    ("placing", 0, None, "putting the bottle down on the table"),
    ("finished", 0, None, "bottle placed; all subsystems ready"),
    ("aborted", 0, None, "task given up (failed grasps or a fault); all subsystems ready"),
    ("right_arm_ready", 1, None, "right arm is ready"),
    ("right_arm_active", 0, "right_arm", "right arm is active"),
    ("platform_ready", 1, None, "platform is ready"),
    ("platform_active", 0, "platform", "platform is active"),
    ("head_ready", 1, None, "head is ready"),
    ("head_active", 0, "head", "head is active"),
)

TRANSITIONS = (
    # (name, event, pre, post, doc)
    ("person_detected", "person_detected",
     ("waiting", "right_arm_ready", "head_ready"),
     ("grasping", "right_arm_active", "head_active"),
     "the cameras see the person offering: arm and head start the grasp"),
    ("grasp_ok", "grasp_ok",
     ("grasping", "right_arm_active", "platform_ready"),
     ("driving", "right_arm_ready", "platform_active"),
     "the wrist feels the bottle: the arm holds, the platform drives"),
    ("grasp_retry", "grasp_failed",
     ("grasping", "retry"), ("regrasping",),
     "the gripper closed on nothing: try once more"),
    ("regrasp_ok", "grasp_ok",
     ("regrasping", "right_arm_active", "platform_ready"),
     ("driving", "right_arm_ready", "platform_active", "retry"),
     "the second attempt holds the bottle"),
    ("grasp_give_up", "grasp_failed",
     ("regrasping", "right_arm_active", "head_active"),
     ("aborted", "right_arm_ready", "head_ready", "retry"),
     "the second attempt failed too: report and stop"),
    ("arrived", "arrived",
     ("driving", "right_arm_ready"), ("placing", "right_arm_active"),
     "the platform reached the table: arm, platform and head place the bottle"),
    ("placed", "placed",
     ("placing", "right_arm_active", "platform_active", "head_active"),
     ("finished", "right_arm_ready", "platform_ready", "head_ready"),
     "the bottle stands on the table and the hand is clear"),
    ("fault_grasp", "fault",
     ("grasping", "right_arm_active", "head_active"),
     ("aborted", "right_arm_ready", "head_ready"),
     "a driver fault while grasping: every subsystem to ready"),
    ("fault_regrasp", "fault",
     ("regrasping", "right_arm_active", "head_active"),
     ("aborted", "right_arm_ready", "head_ready", "retry"),
     "a driver fault during the second attempt"),
    ("fault_drive", "fault",
     ("driving", "platform_active", "head_active"),
     ("aborted", "platform_ready", "head_ready"),
     "a driver fault while driving"),
    ("fault_place", "fault",
     ("placing", "right_arm_active", "platform_active", "head_active"),
     ("aborted", "right_arm_ready", "platform_ready", "head_ready"),
     "a driver fault while placing"),
    ("restart", "restart", ("finished",), ("waiting",), "the operator starts a new task"),
    ("recover", "restart", ("aborted",), ("waiting",), "the operator restarts after an abort"),
)


def build() -> Net:
    """The net as Python (the source of fetch_and_place.pnml)."""
    places = [Place(pid, initial=initial, group=group, doc=doc)
              for pid, initial, group, doc in PLACES]
    transitions = [Transition(f"t{k + 1}", pre, post, name=name, event=event, doc=doc)
                   for k, (name, event, pre, post, doc) in enumerate(TRANSITIONS)]
    return Net("fetch_and_place", places, transitions, mode="ce",
               doc="Fetch a bottle from a person and place it on the table (seed paper, Sec. 5)")
