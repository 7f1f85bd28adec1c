"""The whole ARMAR-like robot: one group of the five subsystems, ready for a coordination net.

    armar
      head, left_arm, right_arm, torso, platform    (each a Group with a `task` subgroup)

Sensor edges inside: the platform's base pose (base_x, base_y, base_theta) and the torso's
joint angles feed the kinematics of head and arms, so their targets are world-frame points.
The robot's own elements are the subsystems' task interfaces, prefixed with the subsystem
name: `right_arm_target_x`, `head_gaze_mode`, `platform_goal_x`, `torso_move`, ... (inputs),
`right_arm_status`, `head_camera_x`, `platform_base_x`, ... (outputs). A coordination net
added to this group (or to a parent) gates `<subsystem>/task` groups (TASK_GROUPS): gating a
task holds its commands while the servo keeps ramping to them and handles faults and the enable
sequence (the CAN driver keeps its boards alive in either case).

Timing of status outputs: a new target reaches a task module in the control pass; its status
outputs (sense pass) answer it from the next cycle on. A net that sends a target and then
waits for `status == REACHED` should first see the status leave REACHED (PLANNING, MOVING),
or compare the target it sent with the measured hand pose, rather than trust the first cycle.
"""

from __future__ import annotations

from pathlib import Path

from mcaframe import Group
from mcaframe.modules.kinematics.robot_model import BASE_COORDINATES
from mcaframe.modules.kinematics.robot_state import RobotStatePublisher
from mcaframe.modules.kinematics.wrist_ft import SurfaceContact
from mcaframe.modules.platform.obstacle_map import ObstacleMap
from mcaframe.task.catalogue import Catalogue

from .arm import build_arm
from .head import build_head
from .model import SUBSYSTEMS, TORSO_JOINTS, load_model, subsystem_joints
from .platform import build_platform
from .tasks.bar import OTHER_HAND
from .tasks.catalogue import catalogue as task_catalogue
from .tasks.platform import HEAD_PAN
from .torso import build_torso

TASK_GROUPS = {name: f"{name}/task" for name in SUBSYSTEMS}
SHARED_INPUTS = tuple(f"q_{j}" for j in TORSO_JOINTS) + BASE_COORDINATES


def build_robot(
    *,
    model_path: str | Path | None = None,
    known_map: ObstacleMap | None = None,
    world_map: ObstacleMap | None = None,
    start: tuple[float, float, float] = (0.0, 0.0, 0.0),
    contacts: tuple[SurfaceContact, ...] = (),
    driver_options: dict | None = None,
    name: str = "armar",
    tasks: bool | Catalogue = False,
) -> Group:
    """The robot group. `tasks=True` (or a catalogue) gives every subsystem its task
    interface for the planning level (mcaframe.groups.armar.tasks): the subsystems' target
    inputs are then the interfaces', a TaskRunner drives them (`wire_runner`), and each arm's
    gripper command is the robot's controller output `<side>_arm_grip`. `driver_options` go
    to every JointDriver (e.g. interface/channel for hardware: one bus per subsystem;
    board_timing="thread" runs the simulated boards concurrently instead of in lock with the
    bus)."""
    robot = load_model(model_path)
    root = Group(name, doc="ARMAR-like humanoid: head, two arms, torso, mobile platform")
    options = dict(driver_options or {})
    catalogue = (tasks if isinstance(tasks, Catalogue) else task_catalogue()) if tasks else None
    head = root.add(build_head(robot, driver_options=options, tasks=catalogue))
    left = root.add(build_arm("left", robot, contacts=contacts, driver_options=options,
                              tasks=catalogue))
    right = root.add(build_arm("right", robot, contacts=contacts, driver_options=options,
                               tasks=catalogue))
    torso = root.add(build_torso(robot, driver_options=options, tasks=catalogue))
    platform = root.add(build_platform(robot, known_map=known_map, world_map=world_map,
                                       start=start, driver_options=options, tasks=catalogue))
    base = {n: n for n in BASE_COORDINATES}
    torso_q = {f"q_{j}": f"q_{j}" for j in TORSO_JOINTS}
    if catalogue is not None:  # each arm's task interface sees the other hand (bar actions)
        for arm, other in ((left, right), (right, left)):
            root.sensor_edge(other, arm, {f"hand_{a}": f"other_hand_{a}" for a in "xyz"})
            root.cross_edge(other, "co", arm, "si", {"grip": "other_grip"})
    for group in (head, left, right):
        root.sensor_edge(platform, group, base)
        root.sensor_edge(torso, group, torso_q)
    if catalogue is not None:  # turn_after_person turns once the head is beyond its range
        root.sensor_edge(head, platform, {"q_head_pan": HEAD_PAN})
    # the robot for a 3D viewer: URDF and transforms from the measured joints, when recorded
    state = root.add(RobotStatePublisher("state", robot))
    for group in (head, left, right, torso, platform):
        root.sensor_edge(group, state, {f"q_{j}": f"q_{j}" for j in subsystem_joints(group.name)})
    root.sensor_edge(platform, state, base)
    for group in (head, left, right, torso, platform):
        for vector in ("ci", "so"):
            names = list(group.element_names(vector))
            root.export(vector, group, names, rename={n: f"{group.name}_{n}" for n in names})
        if catalogue is not None and group in (left, right):
            root.export("co", group, ["grip"], rename={"grip": f"{group.name}_grip"})
        outside = [n for n in group.element_names("si") if n not in SHARED_INPUTS
                   and n not in OTHER_HAND and not (group is platform and n == HEAD_PAN)]
        if outside:
            root.export("si", group, outside, rename={n: f"{group.name}_{n}" for n in outside})
    return root
