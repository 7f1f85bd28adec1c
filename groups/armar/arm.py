"""An arm subsystem: Cartesian hand control over a CAN joint driver, with a wrist F/T sensor.

    <side>_arm
      task    (group; gate this one)  hand: HandController (target -> joint commands)
      servo   JointServo: limits, ramps and the enable sequence
      driver  JointDriver over simulated boards (3 joints per board)
      ft      WristForceTorque at <side>_ft_sensor

Task interface (the group's own elements):
  ci  target_x, target_y, target_z, target_roll, target_pitch, target_yaw (world frame, URDF
      RPY), target_orient (1: full pose, 0: position only), target_mode (0 hold, 1 move,
      2 track), disable (1 brakes the boards; a 1 -> 0 edge acknowledges a driver fault)
  si  q_torso_yaw, q_torso_pitch, q_torso_roll, base_x, base_y, base_theta (from torso and
      platform), ext_fx ... ext_tz (contact wrench at the TCP, world frame), payload_mass (kg)
  so  status (HandStatus: 0 idle, 1 planning, 2 moving, 3 reached, 4 tracking,
      -1 unreachable), reached, position_error, orientation_error, hand_x ... hand_yaw,
      ft_fx ... ft_tz, ft_force, q_<joint> (7), fault, fault_joint
"""

from __future__ import annotations

from mcaframe import Group
from mcaframe.errors import StructureError
from mcaframe.modules.kinematics.forward_kinematics import pose_elements
from mcaframe.modules.kinematics.hand_controller import (
    STATUS_ELEMENTS,
    TARGET_ELEMENTS,
    HandController,
)
from mcaframe.modules.kinematics.robot_model import BASE_COORDINATES, RobotModel
from mcaframe.modules.kinematics.wrist_ft import (
    EXTERNAL_WRENCH,
    FT_ELEMENTS,
    SurfaceContact,
    WristForceTorque,
)
from mcaframe.modules.motion.joint_servo import JointServo
from mcaframe.task.catalogue import Catalogue

from .bus import joint_driver
from .model import TORSO_JOINTS, arm_joints, arm_rest_posture, joint_specs, load_model
from .tasks.arm import ARM_OBJECTS, ArmTaskInterface
from .tasks.bar import OTHER_HAND
from .tasks.tracked import tracked_inputs

CONTEXT = tuple(f"q_{j}" for j in TORSO_JOINTS) + BASE_COORDINATES


def build_arm(
    side: str,
    robot: RobotModel | None = None,
    *,
    contacts: tuple[SurfaceContact, ...] = (),
    driver_options: dict | None = None,
    tasks: Catalogue | None = None,
) -> Group:
    """The arm group. With `tasks` (the robot's task catalogue) an ArmTaskInterface in the
    `task` group drives the hand (the target inputs are then the interface's, not the arm's)
    and the gripper command `grip` is a controller output of the arm."""
    if side not in ("left", "right"):
        raise StructureError(f"arm side must be 'left' or 'right', got {side!r}")
    robot = robot or load_model()
    joints = arm_joints(side)
    q = [f"q_{j}" for j in joints]
    arm = Group(f"{side}_arm", doc=f"{side} arm: Cartesian hand control over CAN, wrist F/T")
    driver = arm.add(joint_driver(f"{side}_arm", joint_specs(robot, joints), driver_options))
    lower, upper = robot.limits(joints)
    velocity = robot.model.velocityLimit[robot.v_indices(joints)]
    servo = arm.add(JointServo("servo", joints, lower, upper, 0.8 * velocity, 4.0))
    task = arm.add(Group("task", doc="task level of the arm: gate this group"))
    hand = task.add(HandController(
        "hand", robot, joints, f"{side}_tcp", posture=arm_rest_posture(side),
        elbow_frame=f"{side}_elbow_link", elbow_low_gain=0.02,
    ))
    for vector in ("si", "so", "co") if tasks is not None else ("si", "so", "ci", "co"):
        task.export(vector, hand)
    if tasks is not None:
        interface = task.add(ArmTaskInterface("interface", tasks, f"{side}_arm"))
        task.control_edge(interface, hand, {n: n for n in TARGET_ELEMENTS})
        task.sensor_edge(hand, interface, {"status": "hand_status", "hand_x": "hand_x",
                                           "hand_y": "hand_y", "hand_z": "hand_z"})
        task.export("si", interface, ["ft_force", "base_x", "base_y", "base_theta",
                                      *tracked_inputs(ARM_OBJECTS), "fault", *OTHER_HAND])
        task.export("co", interface, ["grip"])
    ft = arm.add(WristForceTorque("ft", robot, f"{side}_ft_sensor", f"{side}_tcp",
                                  contacts=contacts))

    arm.sensor_edge(driver, servo)
    arm.sensor_edge(driver, task, {n: n for n in q})
    arm.sensor_edge(driver, ft, {n: n for n in q})
    arm.control_edge(task, servo)
    arm.control_edge(servo, driver)

    arm.export("si", task, list(CONTEXT))
    arm.export("si", ft, list(CONTEXT) + list(EXTERNAL_WRENCH) + ["payload_mass"])
    if tasks is None:
        arm.export("ci", task, list(TARGET_ELEMENTS))
    else:
        arm.sensor_edge(ft, task, {"force": "ft_force"})
        arm.sensor_edge(driver, task, {"fault": "fault"})
        arm.export("si", task, list(tracked_inputs(ARM_OBJECTS)) + list(OTHER_HAND))
        arm.export("co", task, ["grip"])
    arm.export("ci", servo, ["disable"])
    arm.export("so", task, list(STATUS_ELEMENTS) + pose_elements("hand"))
    arm.export("so", ft, list(FT_ELEMENTS), rename={n: f"ft_{n}" for n in FT_ELEMENTS})
    arm.export("so", driver, q + ["fault", "fault_joint"])
    return arm
