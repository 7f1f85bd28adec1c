"""Forward kinematics of the shipped ARMAR-like model against poses computed by hand from the
URDF's geometry: torso joints 0.75 m above the floor, shoulders at (0, +-0.22, 0.40) above
them, upper arm 0.30 m, forearm 0.28 m, wrist to TCP 0.12 m, pan axis 0.55 m above the torso
joints, tilt 0.10 m above that, camera 0.10 m in front of the tilt axis."""

import math

import numpy as np
import pytest

from mcaframe.groups.armar.model import load_model
from mcaframe.modules.kinematics.robot_model import KinematicsError, RobotModel

TORSO_Z = 0.75
SHOULDER = (0.0, 0.22, 0.40)
ARM = 0.30 + 0.28 + 0.12


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@pytest.fixture(scope="module")
def robot():
    return load_model()


def pose(robot, frame, joints=None, base=(0.0, 0.0, 0.0)):
    state = robot.new_state()
    state.set_base(*base)
    for name, value in (joints or {}).items():
        state.set_joint(name, value)
    state.update()
    placement = state.placement(robot.frame_id(frame))
    return placement.translation.copy(), placement.rotation.copy()


def test_model_has_23_mechanical_dof_and_a_planar_base(robot):
    assert robot.dof == 23
    assert len(robot.joint_names) == 23
    assert robot.model.nv == 26  # + base x, y, theta
    fixed = load_model(planar_base=False)
    assert fixed.model.nv == 23


def test_zero_posture_hands_hang_straight_down(robot):
    for side, sign in (("left", 1.0), ("right", -1.0)):
        p, rot = pose(robot, f"{side}_tcp")
        np.testing.assert_allclose(p, [0.0, sign * 0.22, TORSO_Z + 0.40 - ARM], atol=1e-12)
        np.testing.assert_allclose(rot, np.eye(3), atol=1e-12)


def test_elbow_bent_ninety_degrees_points_the_forearm_forward(robot):
    p, rot = pose(robot, "right_tcp", {"right_elbow": -math.pi / 2})
    np.testing.assert_allclose(p, [0.28 + 0.12, -0.22, TORSO_Z + 0.40 - 0.30], atol=1e-12)
    np.testing.assert_allclose(rot, rot_y(-math.pi / 2), atol=1e-12)


def test_arm_raised_forward_by_the_shoulder(robot):
    p, _ = pose(robot, "right_tcp", {"right_shoulder_pitch": -math.pi / 2})
    np.testing.assert_allclose(p, [ARM, -0.22, TORSO_Z + 0.40], atol=1e-12)


def test_left_arm_abducted_sideways(robot):
    p, rot = pose(robot, "left_tcp", {"left_shoulder_roll": math.pi / 2})
    np.testing.assert_allclose(p, [0.0, 0.22 + ARM, TORSO_Z + 0.40], atol=1e-12)
    np.testing.assert_allclose(rot, rot_x(math.pi / 2), atol=1e-12)


def test_torso_yaw_carries_the_shoulders(robot):
    q = {"torso_yaw": math.pi / 2, "right_shoulder_pitch": -math.pi / 2}
    p, _ = pose(robot, "right_tcp", q)
    # shoulder: Rz(90) (0, -0.22, 0.40) = (0.22, 0, 0.40); arm along the rotated x axis (= +y)
    np.testing.assert_allclose(p, [0.22, ARM, TORSO_Z + 0.40], atol=1e-12)


def test_platform_pose_moves_everything(robot):
    p, rot = pose(robot, "right_tcp", base=(1.0, 2.0, math.pi / 2))
    np.testing.assert_allclose(p, [1.0 + 0.22, 2.0, TORSO_Z + 0.40 - ARM], atol=1e-12)
    np.testing.assert_allclose(rot, rot_z(math.pi / 2), atol=1e-12)


def test_wrist_sensor_and_tcp_on_the_hand_axis(robot):
    q = {"right_shoulder_yaw": 0.7, "right_forearm_roll": -0.4}
    ft, _ = pose(robot, "right_ft_sensor", q)
    tcp, _ = pose(robot, "right_tcp", q)
    np.testing.assert_allclose(ft, [0.0, -0.22, TORSO_Z + 0.40 - 0.58 - 0.03], atol=1e-12)
    np.testing.assert_allclose(tcp, [0.0, -0.22, TORSO_Z + 0.40 - 0.70], atol=1e-12)


def test_camera_pose_for_pan_and_tilt(robot):
    p, rot = pose(robot, "camera_link")
    np.testing.assert_allclose(p, [0.10, 0.0, TORSO_Z + 0.65], atol=1e-12)
    np.testing.assert_allclose(rot, np.eye(3), atol=1e-12)
    p, rot = pose(robot, "camera_link", {"head_pan": math.pi / 2, "head_tilt": math.pi / 4})
    down = 0.10 / math.sqrt(2.0)
    np.testing.assert_allclose(p, [0.0, down, TORSO_Z + 0.65 - down], atol=1e-12)
    np.testing.assert_allclose(rot, rot_z(math.pi / 2) @ rot_y(math.pi / 4), atol=1e-12)


def test_torso_pitch_bends_the_head_forward(robot):
    a = 0.5
    p, _ = pose(robot, "camera_link", {"torso_pitch": a})
    expected = np.array([0.0, 0.0, TORSO_Z]) + rot_y(a) @ np.array([0.10, 0.0, 0.65])
    np.testing.assert_allclose(p, expected, atol=1e-12)


def test_optical_frame_looks_along_the_camera_axis(robot):
    _, rot = pose(robot, "camera_optical", {"head_pan": 0.3})
    _, body = pose(robot, "camera_link", {"head_pan": 0.3})
    np.testing.assert_allclose(rot[:, 2], body[:, 0], atol=1e-9)  # optical z = viewing axis


def test_frame_jacobian_matches_finite_differences(robot):
    state = robot.new_state()
    fid = robot.frame_id("right_tcp")
    rng = np.random.default_rng(3)
    joints = [f"right_{n}" for n in ("shoulder_pitch", "shoulder_roll", "elbow")]
    for name in joints:
        state.set_joint(name, float(rng.uniform(-0.5, 0.0)))
    jac = state.frame_jacobian(fid)
    p0 = state.placement(fid).translation.copy()
    for name, col in zip(joints, robot.v_indices(joints), strict=True):
        moved = robot.new_state()
        moved.q[:] = state.q
        moved.q[robot.q_indices([name])[0]] += 1e-7
        moved.update()
        numeric = (moved.placement(fid).translation - p0) / 1e-7
        np.testing.assert_allclose(jac[:3, col], numeric, atol=1e-5)


def test_joint_limits_from_the_urdf(robot):
    lower, upper = robot.limits(["right_elbow", "head_tilt", "torso_roll"])
    np.testing.assert_allclose(lower, [-2.4, -0.6, -0.3])
    np.testing.assert_allclose(upper, [0.0, 0.9, 0.3])


def test_any_urdf_by_path_and_clear_errors(tmp_path):
    urdf = tmp_path / "two_link.urdf"
    urdf.write_text("""<robot name="two_link">
  <link name="base"/><link name="l1"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="fixed"><parent link="l1"/><child link="tip"/>
    <origin xyz="0.5 0 0"/></joint>
</robot>""")
    other = load_model(urdf, planar_base=False)
    assert other.joint_names == ("j1",)
    state = other.new_state()
    state.set_joint("j1", math.pi / 2)
    state.update()
    np.testing.assert_allclose(state.placement(other.frame_id("tip")).translation,
                               [0.0, 0.5, 0.0], atol=1e-12)
    with pytest.raises(KinematicsError, match="not found"):
        load_model(tmp_path / "missing.urdf")
    with pytest.raises(KinematicsError, match="frame 'nope'"):
        other.frame_id("nope")
    with pytest.raises(KinematicsError, match="joint 'nope'"):
        other.joint_id("nope")
    assert isinstance(other, RobotModel)
