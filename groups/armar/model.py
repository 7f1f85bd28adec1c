"""The ARMAR-like robot's description: URDF, joint names per subsystem, CAN joint layout.

23 mechanical DOF, as in the seed paper's Section 2. The paper fixes head (2: pan, tilt) and
arms (2 x 7); it leaves torso and platform to the reader, and describes the platform as "a
differential wheel pair and two passive supporting wheels". We count:

    head       2   head_pan, head_tilt
    left arm   7   shoulder pitch/roll/yaw, elbow, forearm roll, wrist pitch/yaw
    right arm  7   the same, mirrored
    torso      3   torso_yaw, torso_pitch, torso_roll (a waist above the platform column)
    platform   4   left_wheel, right_wheel (driven, CAN boards), front_support_wheel and
                   rear_support_wheel (passive rolling joints, no actuator: their angles
                   follow from odometry)
    total     23

The platform pose (x, y, theta) is not a mechanical DOF: it is a planar root joint of the
kinematic model (`base_x`, `base_y`, `base_theta`), so world-frame kinematics of the hands,
camera and wrists come out of one pinocchio model. 21 joints are actuated over CAN.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from mcaframe.errors import StructureError
from mcaframe.modules.can.spec import JointSpec
from mcaframe.modules.kinematics.robot_model import RobotModel

URDF_PATH = Path(__file__).with_name("armar.urdf")

HEAD_JOINTS = ("head_pan", "head_tilt")
ARM_JOINT_NAMES = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "forearm_roll",
                   "wrist_pitch", "wrist_yaw")
TORSO_JOINTS = ("torso_yaw", "torso_pitch", "torso_roll")
WHEEL_JOINTS = ("left_wheel", "right_wheel")
SUPPORT_WHEEL_JOINTS = ("front_support_wheel", "rear_support_wheel")
SUBSYSTEMS = ("head", "left_arm", "right_arm", "torso", "platform")

WHEEL_RADIUS = 0.1
WHEEL_SEPARATION = 0.5
SUPPORT_WHEEL_RADIUS = 0.05
FOOTPRINT_RADIUS = 0.40  # circle around the 0.6 x 0.5 m platform (half diagonal 0.39 m)

# a relaxed, human-like arm posture (elbow bent, upper arm slightly out): the IK's null-space
# term pulls toward it; per side the shoulder roll sign mirrors
ARM_REST = {"shoulder_pitch": -0.35, "shoulder_roll": 0.25, "shoulder_yaw": 0.0, "elbow": -1.3,
            "forearm_roll": 0.0, "wrist_pitch": 0.0, "wrist_yaw": 0.0}

HARD_STOP_MARGIN = 0.05  # rad: the boards' limits lie this far outside the URDF (soft) limits
WHEEL_ANGLE_LIMIT = 2050.0  # rad: SETPOINT frames carry +-2147 rad; ~205 m of travel


def arm_joints(side: str) -> tuple[str, ...]:
    return tuple(f"{side}_{name}" for name in ARM_JOINT_NAMES)


def arm_rest_posture(side: str) -> list[float]:
    sign = 1.0 if side == "left" else -1.0
    return [ARM_REST[n] * (sign if n == "shoulder_roll" else 1.0) for n in ARM_JOINT_NAMES]


def subsystem_joints(name: str) -> tuple[str, ...]:
    if name == "head":
        return HEAD_JOINTS
    if name in ("left_arm", "right_arm"):
        return arm_joints(name.split("_")[0])
    if name == "torso":
        return TORSO_JOINTS
    if name == "platform":
        return WHEEL_JOINTS + SUPPORT_WHEEL_JOINTS
    raise StructureError(f"no subsystem '{name}' (known: {', '.join(SUBSYSTEMS)})")


def load_model(path: str | Path | None = None, *, planar_base: bool = True) -> RobotModel:
    """The robot model through pinocchio: the shipped ARMAR-like URDF, or any URDF by path."""
    return RobotModel.from_urdf(URDF_PATH if path is None else Path(path), planar_base=planar_base)


def joint_specs(robot: RobotModel, joints: Sequence[str], *, joints_per_board: int = 3,
                **overrides) -> list[JointSpec]:
    """CAN layout for one subsystem bus: boards 1.. of `joints_per_board` joints (slots 0..),
    board (hard) limits a little outside the model's (soft) limits, velocity limits from the
    model. `overrides` are JointSpec fields for every joint."""
    lower, upper = robot.limits(joints)
    velocity = robot.model.velocityLimit[robot.v_indices(joints)]
    effort = robot.model.effortLimit[robot.v_indices(joints)]
    specs = []
    for k, name in enumerate(joints):
        fields = dict(
            name=name, board=1 + k // joints_per_board, slot=k % joints_per_board,
            lower=float(lower[k]) - HARD_STOP_MARGIN, upper=float(upper[k]) + HARD_STOP_MARGIN,
            velocity_limit=float(velocity[k]), torque_limit=float(effort[k]),
        )
        fields.update(overrides)
        specs.append(JointSpec(**fields))
    return specs


def wheel_specs(robot: RobotModel) -> list[JointSpec]:
    """Continuous wheels: the board limit only bounds the setpoint range."""
    velocity = robot.model.velocityLimit[robot.v_indices(WHEEL_JOINTS)]
    return [
        JointSpec(name=name, board=1, slot=k, lower=-WHEEL_ANGLE_LIMIT,
                  upper=WHEEL_ANGLE_LIMIT, velocity_limit=float(velocity[k]) * 0.6,
                  torque_limit=40.0, torque_constant=4.0)
        for k, name in enumerate(WHEEL_JOINTS)
    ]
