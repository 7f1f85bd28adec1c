"""The torso subsystem: minimum-jerk waist postures over a CAN joint driver.

    torso
      task    (group; gate this one)  posture: JointTrajectory
      servo   JointServo
      driver  JointDriver (one board, 3 joints)

Task interface:
  ci  target_torso_yaw, target_torso_pitch, target_torso_roll (rad), move (1: go to the
      target, 0: hold), disable
  so  status (0 idle, 2 moving, 3 reached), progress (0..1), q_torso_yaw, q_torso_pitch,
      q_torso_roll, fault, fault_joint
"""

from __future__ import annotations

from mcaframe import Group
from mcaframe.modules.kinematics.robot_model import RobotModel
from mcaframe.modules.motion.joint_servo import JointServo
from mcaframe.modules.motion.joint_trajectory import JointTrajectory
from mcaframe.task.catalogue import Catalogue

from .bus import joint_driver
from .model import TORSO_JOINTS, joint_specs, load_model
from .tasks.torso import TorsoTaskInterface


def build_torso(robot: RobotModel | None = None, *, driver_options: dict | None = None,
                tasks: Catalogue | None = None) -> Group:
    """The torso group; with `tasks` a TorsoTaskInterface in `task` drives the posture."""
    robot = robot or load_model()
    joints = TORSO_JOINTS
    q = [f"q_{j}" for j in joints]
    torso = Group("torso", doc="torso: waist yaw/pitch/roll postures over CAN")
    driver = torso.add(joint_driver("torso", joint_specs(robot, joints), driver_options))
    lower, upper = robot.limits(joints)
    velocity = robot.model.velocityLimit[robot.v_indices(joints)]
    servo = torso.add(JointServo("servo", joints, lower, upper, 0.9 * velocity, 2.0))
    task = torso.add(Group("task", doc="task level of the torso: gate this group"))
    posture = task.add(JointTrajectory("posture", joints, lower, upper, 0.6 * velocity, 1.0))
    for vector in ("si", "so", "co") if tasks is not None else ("si", "so", "ci", "co"):
        task.export(vector, posture)
    targets = [f"target_{j}" for j in joints] + ["move"]
    if tasks is not None:
        interface = task.add(TorsoTaskInterface("interface", tasks))
        task.control_edge(interface, posture, {n: n for n in targets})
        task.sensor_edge(posture, interface, {"status": "posture_status"})
        task.export("si", interface, ["fault"])
        torso.sensor_edge(driver, task, {"fault": "fault"})

    torso.sensor_edge(driver, servo)
    torso.sensor_edge(driver, task, {n: n for n in q})
    torso.control_edge(task, servo)
    torso.control_edge(servo, driver)

    if tasks is None:
        torso.export("ci", task, targets)
    torso.export("ci", servo, ["disable"])
    torso.export("so", task, ["status", "progress"])
    torso.export("so", driver, q + ["fault", "fault_joint"])
    return torso
