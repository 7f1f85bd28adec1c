"""ARMAR's task catalogue: what the robot offers the planning level (docs/tasks.md, contract 1).

Subsystems are the robot's five subsystem groups; each gates its ``task`` subgroup and has its
task-interface module there (``<subsystem>/task/interface``). Objects and poses come from the
world model the scenarios share (`mcaframe.modules.world.fetch_scene`): the bottle and the
person are tracked by the cameras (their live positions reach the interfaces), the table has
its global model pose. Paths are relative to the group holding the robot group ``armar``.
"""

from __future__ import annotations

from mcaframe.modules.world import dumbbell_scene, fetch_scene
from mcaframe.task.catalogue import (
    ActionSpec,
    Catalogue,
    EventSpec,
    ObjectSpec,
    ParameterSpec,
    PoseSpec,
    SubsystemSpec,
)

ROBOT = "armar"
ARMS = ("left_arm", "right_arm")
TRACKED = ("bottle", "person")
"""Objects whose live position the cameras deliver (``<object>_visible/_x/_y/_z`` inputs)."""
HANDS = ("left_hand", "right_hand")
"""The person's hands, which the cameras deliver to the arms (to mimic them)."""
OBJECT_HALF_HEIGHT = 0.1  # the bottle
SHOULDER_OFFSET = 0.22  # a shoulder sits this far to the side of the platform centre
ARM_ACTIONS = ("grasp", "place", "release", "move_to", "lift_with_both_arms", "mimic_person",
               "approach_bar", "grasp_bar", "carry_bar")
HEAD_ACTIONS = ("look_at", "track_person", "follow_person")
PLATFORM_ACTIONS = ("drive_to", "turn_after_person", "turn_to_voice")
TORSO_RANGE = (-0.5, 0.5)
APPROACH_RANGE = (0.03, 0.3)
BAR_WIDTH = 0.30  # the dumbbell's distance between its grasp points (m)
BAR_REST_HEIGHT = 0.03  # its centre lies this far above the stand (m)


def _subsystem(name: str, actions: tuple[str, ...], doc: str) -> SubsystemSpec:
    return SubsystemSpec(name, group=f"{ROBOT}/{name}/task",
                         interface=f"{ROBOT}/{name}/task/interface", actions=actions, doc=doc)


def _poses() -> tuple[PoseSpec, ...]:
    scene = fetch_scene()
    table = scene.table
    px, py = scene.place_target
    dock_y = py + SHOULDER_OFFSET
    return (
        PoseSpec("table_place", (px, py, table.top, 0.0, 0.0, 0.0),
                 doc="where a bottle goes on the table (on its top)"),
        PoseSpec("table_place_left", (px, py - 0.05, table.top, 0.0, 0.0, 0.0),
                 doc="the place on the table for the left hand (the platform docks for the "
                     "right hand)"),
        PoseSpec("table_dock", (table.x - table.half_x - 0.5, dock_y, 0.0, 0.0, 0.0, 0.0),
                 doc="platform pose in front of the table, right shoulder at the place"),
        PoseSpec("table_dock_left", (table.x - table.half_x - 0.5, py - SHOULDER_OFFSET - 0.05,
                                     0.0, 0.0, 0.0, 0.0),
                 doc="platform pose in front of the table, left shoulder at the place"),
        PoseSpec("hand_over_point", (0.45, 0.0, 1.0, 0.0, 0.0, 0.0),
                 doc="in front of the chest at the start pose, where one hand passes an "
                     "object to the other"),
        PoseSpec("home", (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), doc="the start pose of the platform"),
    )


def _person_actions() -> tuple[ActionSpec, ...]:
    """Following a person by sight and sound (the seed paper's person tracking)."""
    degrees = (1.0, 90.0)
    return (
        ActionSpec("follow_person", doc="keep the gaze on the person (the tracked head, or "
                                        "the fused bearing the perception delivers); done "
                                        "when the cameras lost them"),
        ActionSpec("mimic_person", (ParameterSpec(
            "hand", "object", doc="the person's hand to mirror (left_arm: right_hand)"),),
            doc="the hand mirrors the person's hand (relative to their shoulder, mapped to "
                "the robot's); done when the cameras lost the person"),
        ActionSpec("turn_after_person", (
            ParameterSpec("head_range", range=degrees, default=55.0,
                          doc="head pan beyond which the platform turns after the person (deg)"),
            ParameterSpec("centred", range=degrees, default=10.0,
                          doc="head pan under which it stops turning (deg)")),
            doc="stand, and turn on the spot after a person who leaves the head's pan range "
                "until the head is near the middle again; done when the cameras lost them"),
        ActionSpec("turn_to_voice", (
            ParameterSpec("retarget", range=degrees, default=15.0,
                          doc="a heading goal this far off the voice's bearing is renewed "
                              "(deg)"),),
            doc="turn on the spot until the cameras face the voice's bearing (perception's "
                "search bearing); done when they see the person"),
    )


def _dumbbell() -> ObjectSpec:
    stand = dumbbell_scene().table
    return ObjectSpec("dumbbell", (stand.x, stand.y, stand.top + BAR_REST_HEIGHT, 0.0, 0.0, 0.0),
                      doc="a two-handled bar on its stand, along the world y axis (its centre)")


def _bar_actions(pose: ParameterSpec, obj: ParameterSpec) -> tuple[ActionSpec, ...]:
    """One arm's share of a bar held by both hands (tasks/bar.py); the task's sync points start
    both arms' shares together."""
    width = ParameterSpec("width", range=(0.05, 1.0), default=BAR_WIDTH,
                          doc="distance between the bar's grasp points (m)")
    return (
        ActionSpec("approach_bar", (obj, width, ParameterSpec(
            "clearance", range=(0.0, 0.4), default=0.10, doc="above the handle (m)")),
            doc="move the hand above its handle of the bar"),
        ActionSpec("grasp_bar", (obj, width),
                   doc="move the hand onto its handle and close the gripper"),
        ActionSpec("carry_bar", (pose, width, ParameterSpec(
            "duration", range=(0.1, 60.0), default=2.0, doc="s")),
            doc="carry the bar's centre to target (position) on a minimum-jerk path, the "
                "hands under object-level control once both hold it"),
    )


def catalogue() -> Catalogue:
    """ARMAR's catalogue (registered as the ``armar`` task catalogue)."""
    scene = fetch_scene()
    table = scene.table
    pose = ParameterSpec("target", "pose", doc="a named pose or x, y, z, roll, pitch, yaw")
    obj = ParameterSpec("object", "object", doc="an object of the world model")
    return Catalogue(
        "armar",
        subsystems=(
            _subsystem("head", HEAD_ACTIONS, "pan/tilt head with the stereo camera"),
            _subsystem("left_arm", ARM_ACTIONS, "left arm and gripper"),
            _subsystem("right_arm", ARM_ACTIONS, "right arm and gripper"),
            _subsystem("torso", ("move_joints",), "waist yaw, pitch, roll"),
            _subsystem("platform", PLATFORM_ACTIONS, "mobile platform"),
        ),
        actions=(
            ActionSpec("grasp", (obj, ParameterSpec(
                "approach", range=APPROACH_RANGE, default=0.10,
                doc="the hand first stops this far short of the object (m)")),
                doc="reach the object, close the gripper; done when the wrist feels its "
                    "weight"),
            ActionSpec("place", (pose,), doc="put the held object down with its base on "
                                             "target, open, retract"),
            ActionSpec("release", doc="open the gripper and back off 8 cm; done when the wrist "
                                      "no longer feels the object (the other hand or a "
                                      "support has it)"),
            ActionSpec("move_to", (pose,), doc="move the hand to target (position)"),
            ActionSpec("lift_with_both_arms", (
                ParameterSpec("height", range=(0.0, 0.4), default=0.1, doc="m"),),
                subsystems=ARMS, doc="both hands lift by height from where they are"),
            ActionSpec("look_at", (obj, ParameterSpec(
                "hold", range=(0.0, 600.0), default=0.0,
                doc="then keep the gaze on the (moving) object this long (s)")),
                doc="turn the gaze onto the object; done when on target (and held)"),
            ActionSpec("track_person", (
                ParameterSpec("duration", range=(0.1, 600.0), default=5.0, doc="s"),),
                doc="keep the gaze on the person for duration"),
            ActionSpec("move_joints", (
                ParameterSpec("joints", "vector", size=3, range=TORSO_RANGE,
                              doc="torso yaw, pitch, roll (rad)"),),
                doc="minimum-jerk move of the torso to the joint angles"),
            ActionSpec("drive_to", (
                ParameterSpec("goal", "pose", doc="x, y and yaw are used"),),
                doc="collision-free drive to the goal on the occupancy grid"),
            *_person_actions(),
            *_bar_actions(pose, obj),
        ),
        objects=(
            ObjectSpec("bottle", doc="the bottle (tracked by the cameras)"),
            ObjectSpec("person", doc="the person's head (tracked by the cameras)"),
            ObjectSpec("table", (table.x, table.y, table.top, 0.0, 0.0, 0.0),
                       doc="the table top's centre"),
            ObjectSpec("left_hand", doc="the person's left hand (tracked by the cameras)"),
            ObjectSpec("right_hand", doc="the person's right hand (tracked by the cameras)"),
            _dumbbell(),
        ),
        poses=_poses(),
        events=(
            EventSpec("person_detected", doc="a person is visible and close enough to hand "
                                             "something over"),
            EventSpec("person_seen", doc="the cameras see the person (a debounced track)"),
            EventSpec("voice_heard", doc="the microphones localise a voice while the cameras "
                                         "do not see the person"),
        ),
        doc="ARMAR-like humanoid: head, two arms, torso, mobile platform",
    )
