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

from .bus import joint_driver
from .model import TORSO_JOINTS, joint_specs, load_model


def build_torso(robot: RobotModel | None = None, *, driver_options: dict | None = None) -> Group:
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
    for vector in ("si", "so", "ci", "co"):
        task.export(vector, posture)

    torso.sensor_edge(driver, servo)
    torso.sensor_edge(driver, task, {n: n for n in q})
    torso.control_edge(task, servo)
    torso.control_edge(servo, driver)

    torso.export("ci", task, [f"target_{j}" for j in joints] + ["move"])
    torso.export("ci", servo, ["disable"])
    torso.export("so", task, ["status", "progress"])
    torso.export("so", driver, q + ["fault", "fault_joint"])
    return torso
