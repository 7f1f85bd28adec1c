"""Coordination net of visual and acoustic person tracking (seed paper, Section 5).

While the person is seen, the head follows the person's head and both arms mimic the hands.
When the person walks beyond the head's pan range the platform turns until the head is centred
again. When the cameras lose the person every subsystem is gated back to ready; the person's
voice then activates the platform to turn the robot towards the direction of arrival until the
cameras find the person again. m0 is `lost` (nobody seen yet), so the net is reversible.
"""

from __future__ import annotations

from mcaframe.petri import Net, Place, Transition

GROUPS = ("head", "left_arm", "right_arm", "platform")

PLACES = (
    ("lost", 1, None, "nobody in view"),
    ("tracking", 0, None, "head follows the person, arms mimic the hands"),
    ("turning", 0, None, "person beyond the head's range: the platform turns after them"),
    ("orienting", 0, None, "person heard while lost: the platform turns to the voice"),
    ("head_ready", 1, None, "head is ready"), ("head_active", 0, "head", "head is active"),
    ("left_arm_ready", 1, None, "left arm is ready"),
    ("left_arm_active", 0, "left_arm", "left arm is active"),
    ("right_arm_ready", 1, None, "right arm is ready"),
    ("right_arm_active", 0, "right_arm", "right arm is active"),
    ("platform_ready", 1, None, "platform is ready"),
    ("platform_active", 0, "platform", "platform is active"),
)

_FOLLOW_READY = ("head_ready", "left_arm_ready", "right_arm_ready")
_FOLLOW_ACTIVE = ("head_active", "left_arm_active", "right_arm_active")

TRANSITIONS = (
    ("seen", "person_seen", ("lost", *_FOLLOW_READY), ("tracking", *_FOLLOW_ACTIVE),
     "the cameras see the person: head and arms follow"),
    ("out_of_range", "head_at_limit", ("tracking", "platform_ready"),
     ("turning", "platform_active"), "the head cannot turn further: the platform turns too"),
    ("centred", "head_centred", ("turning", "platform_active"), ("tracking", "platform_ready"),
     "the head is back near the middle of its range"),
    ("lost_tracking", "person_lost", ("tracking", *_FOLLOW_ACTIVE), ("lost", *_FOLLOW_READY),
     "the cameras lost the person"),
    ("lost_turning", "person_lost", ("turning", "platform_active", *_FOLLOW_ACTIVE),
     ("lost", "platform_ready", *_FOLLOW_READY), "the person was lost while turning"),
    ("heard", "voice_heard", ("lost", "platform_ready"), ("orienting", "platform_active"),
     "the microphones localise the person's voice: turn towards it"),
    ("reacquired", "person_seen", ("orienting", "platform_active", *_FOLLOW_READY),
     ("tracking", "platform_ready", *_FOLLOW_ACTIVE),
     "the cameras find the person again while turning to the voice"),
)


def build() -> Net:
    """The net as Python (the source of person_tracking.pnml)."""
    places = [Place(pid, initial=initial, group=group, doc=doc)
              for pid, initial, group, doc in PLACES]
    transitions = [Transition(f"t{k + 1}", pre, post, name=name, event=event, doc=doc)
                   for k, (name, event, pre, post, doc) in enumerate(TRANSITIONS)]
    return Net("person_tracking", places, transitions, mode="ce",
               doc="Follow a person visually, find them again by their voice (seed paper, Sec. 5)")
