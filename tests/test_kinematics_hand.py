"""HandController on its own (ideal joints: commands are the measurements): point-to-point
moves that must leave the straight line, streamed targets, explicit unreachable status."""

import math

import numpy as np
import pytest

from mcaframe.groups.armar.model import arm_joints, arm_rest_posture, load_model
from mcaframe.modules.kinematics.hand_controller import HandController, HandStatus
from mcaframe.modules.kinematics.wrist_ft import SurfaceContact, WristForceTorque

JOINTS = arm_joints("right")


@pytest.fixture(scope="module")
def robot():
    return load_model()


def controller(robot):
    hand = HandController("hand", robot, JOINTS, "right_tcp",
                          posture=arm_rest_posture("right"), elbow_frame="right_elbow_link",
                          elbow_low_gain=0.02)
    hand.time.dt = 0.01
    hand.si[[hand.SI[f"q_{j}"] for j in JOINTS]] = arm_rest_posture("right")
    return hand


def run(hand, target, cycles, start=0):
    index = [hand.SI[f"q_{j}"] for j in JOINTS]
    hand.ci[:] = target
    lower, upper = hand.solver.lower, hand.solver.upper
    statuses = []
    for k in range(start, start + cycles):
        hand.time.now = k * 0.01
        hand.sense()
        hand.control()
        assert np.all(hand.co >= lower) and np.all(hand.co <= upper)
        hand.si[index] = hand.co  # ideal joints
        statuses.append(int(hand.so[0]))
        if statuses[-1] == HandStatus.REACHED:
            break
    hand.sense()
    return statuses


def test_a_pose_the_straight_line_cannot_reach_is_finished_in_joint_space(robot):
    # a full pose high in front of the chest, hand turned: tracking the straight Cartesian
    # line from the rest posture runs into joint limits, so the planned IK solution is
    # approached in joint space instead; the hand still ends on the target
    hand = controller(robot)
    target = [0.2327, -0.0248, 1.2211, -0.3918, 0.8999, -1.7714, 1, 1]
    statuses = run(hand, target, 2000)
    assert statuses[-1] == HandStatus.REACHED
    assert HandStatus.PLANNING in statuses and HandStatus.MOVING in statuses
    assert hand._joint_segment is not None  # the joint-space finish was taken
    assert hand.so[hand.SO.position_error] < 1e-3
    assert hand.so[hand.SO.orientation_error] < math.radians(0.5)


def test_point_to_point_reaches_within_a_millimetre(robot):
    hand = controller(robot)
    statuses = run(hand, [0.45, -0.3, 1.0, 0, 0, 0, 0, 1], 1000)
    assert statuses[-1] == HandStatus.REACHED
    assert hand.so[hand.SO.position_error] < 1e-3


def test_out_of_reach_is_unreachable_without_moving(robot):
    hand = controller(robot)
    before = hand.si.copy()
    statuses = run(hand, [0.0, -1.5, 1.15, 0, 0, 0, 0, 1], 20)
    assert statuses[-1] == HandStatus.UNREACHABLE
    np.testing.assert_array_equal(hand.si, before)
    statuses = run(hand, [0.0, -1.5, 1.15, 0, 0, 0, 0, 2], 5)  # streamed: the same verdict
    assert statuses[-1] == HandStatus.UNREACHABLE


def test_hold_keeps_the_posture(robot):
    hand = controller(robot)
    run(hand, [0.45, -0.3, 1.0, 0, 0, 0, 0, 1], 1000)
    held = hand.co.copy()
    run(hand, [0.1, 0.1, 0.1, 0, 0, 0, 0, 0], 50, start=2000)
    np.testing.assert_array_equal(hand.co, held)
    assert hand.so[0] == HandStatus.IDLE


def test_platform_frame_targets_ignore_the_base_pose(robot):
    hand = controller(robot)
    hand.set_parameter("world_frame", False)
    hand.si[hand.SI.base_x], hand.si[hand.SI.base_y] = 3.0, -2.0
    hand.si[hand.SI.base_theta] = 1.0
    statuses = run(hand, [0.45, -0.3, 1.0, 0, 0, 0, 0, 1], 1000)
    assert statuses[-1] == HandStatus.REACHED
    np.testing.assert_allclose(hand.so[hand.SO.hand_x:hand.SO.hand_z + 1], [0.45, -0.3, 1.0],
                               atol=1e-3)


def test_wrist_sensor_feels_a_table_top(robot):
    # arm hanging straight down: the TCP is at z = 0.45; a table top 1 cm higher pushes up
    table = SurfaceContact(height=0.46, x_range=(-0.5, 0.5), y_range=(-0.5, 0.0),
                           stiffness=5000.0, damping=0.0)
    ft = WristForceTorque("ft", robot, "right_ft_sensor", "right_tcp", contacts=[table])
    ft.time.dt = 0.01
    ft.sense()
    assert ft.so[ft.SO.fz] == pytest.approx(5000.0 * 0.01)
    assert ft.so[ft.SO.fx] == pytest.approx(0.0, abs=1e-9)
    assert ft.so[ft.SO.force] == pytest.approx(50.0)
    ft.si[ft.SI.base_y] = 1.0  # platform moved: the hand is off the table
    ft.sense()
    assert ft.so[ft.SO.force] == pytest.approx(0.0, abs=1e-9)


def test_a_non_finite_target_holds_the_arm(robot):
    hand = controller(robot)
    run(hand, [0.45, -0.3, 1.0, 0, 0, 0, 0, 1], 1000)
    held = hand.co.copy()
    run(hand, [math.nan, -0.3, 1.0, 0, 0, 0, 0, 2], 20, start=2000)
    np.testing.assert_array_equal(hand.co, held)
    assert hand.so[0] == HandStatus.IDLE


def test_wrist_sensor_reads_zero_unloaded_and_again_when_loaded(robot):
    ft = WristForceTorque("ft", robot, "right_ft_sensor", "right_tcp")
    ft.time.dt = 0.01
    for mass in (1.0, 0.0, 1.0):
        ft.si[ft.SI.payload_mass] = mass
        ft.sense()
        assert ft.so[ft.SO.fz] == pytest.approx(-9.81 * mass)
