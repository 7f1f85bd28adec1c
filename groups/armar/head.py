"""The head subsystem: pan/tilt gaze control over a CAN joint driver, camera pose as output.

    head
      task    (group; gate this one)  gaze: GazeController (3D point -> pan/tilt commands)
      servo   JointServo
      driver  JointDriver (one board, 2 joints)
      camera  ForwardKinematics of camera_link, left/right microphones

Task interface:
  ci  gaze_x, gaze_y, gaze_z (world frame), gaze_mode (0 hold, 1 look), disable
  si  q_torso_yaw, q_torso_pitch, q_torso_roll, base_x, base_y, base_theta
  so  gaze_status (2 on target, 1 turning, 0 idle, -1 out of range), gaze_error (rad),
      camera_x ... camera_yaw (camera_link: x is the viewing axis), left_mic_x/_y/_z,
      right_mic_x/_y/_z, q_head_pan, q_head_tilt, fault, fault_joint
"""

from __future__ import annotations

from mcaframe import Group
from mcaframe.modules.kinematics.forward_kinematics import ForwardKinematics
from mcaframe.modules.kinematics.gaze_controller import GAZE_TARGET, GazeController
from mcaframe.modules.kinematics.robot_model import BASE_COORDINATES, RobotModel
from mcaframe.modules.motion.joint_servo import JointServo
from mcaframe.task.catalogue import Catalogue

from .bus import joint_driver
from .model import HEAD_JOINTS, TORSO_JOINTS, joint_specs, load_model
from .tasks.head import HeadTaskInterface
from .tasks.tracked import tracked_inputs

CONTEXT = tuple(f"q_{j}" for j in TORSO_JOINTS) + BASE_COORDINATES


def build_head(robot: RobotModel | None = None, *, driver_options: dict | None = None,
               tasks: Catalogue | None = None) -> Group:
    """The head group; with `tasks` a HeadTaskInterface in `task` drives the gaze."""
    robot = robot or load_model()
    joints = HEAD_JOINTS
    q = [f"q_{j}" for j in joints]
    head = Group("head", doc="head: pan/tilt gaze control over CAN, stereo camera, microphones")
    driver = head.add(joint_driver("head", joint_specs(robot, joints), driver_options))
    lower, upper = robot.limits(joints)
    velocity = robot.model.velocityLimit[robot.v_indices(joints)]
    servo = head.add(JointServo("servo", joints, lower, upper, 0.8 * velocity, 12.0))
    task = head.add(Group("task", doc="task level of the head: gate this group"))
    gaze = task.add(GazeController("gaze", robot, joints, "camera_link"))
    for vector in ("si", "so", "co") if tasks is not None else ("si", "so", "ci", "co"):
        task.export(vector, gaze)
    if tasks is not None:
        interface = task.add(HeadTaskInterface("interface", tasks))
        task.control_edge(interface, gaze, {n: n for n in GAZE_TARGET})
        task.sensor_edge(gaze, interface, {"gaze_status": "gaze_status"})
        task.export("si", interface, [*tracked_inputs(), "fault"])
        head.sensor_edge(driver, task, {"fault": "fault"})
    camera = head.add(ForwardKinematics(
        "camera", robot, ["camera_link", "left_microphone", "right_microphone"],
        prefixes={"camera_link": "camera", "left_microphone": "left_mic",
                  "right_microphone": "right_mic"},
    ))

    head.sensor_edge(driver, servo)
    head.sensor_edge(driver, task, {n: n for n in q})
    head.sensor_edge(driver, camera, {n: n for n in q})
    head.control_edge(task, servo)
    head.control_edge(servo, driver)

    head.export("si", task, list(CONTEXT))
    head.export("si", camera, list(CONTEXT))
    if tasks is None:
        head.export("ci", task, list(GAZE_TARGET))
    else:
        head.export("si", task, list(tracked_inputs()))
    head.export("ci", servo, ["disable"])
    head.export("so", task, ["gaze_status", "gaze_error"])
    mics = [f"{m}_{a}" for m in ("left_mic", "right_mic") for a in "xyz"]
    head.export("so", camera, [f"camera_{f}" for f in ("x", "y", "z", "roll", "pitch", "yaw")]
                + mics)
    head.export("so", driver, q + ["fault", "fault_joint"])
    return head
