"""Minimum-jerk joint and Cartesian trajectories and the joint servo: boundary conditions,
velocity and acceleration limits, straight-line hand paths, the enable sequence."""

import math

import numpy as np
import pinocchio as pin
import pytest

from mcaframe.modules.motion.cartesian import CartesianSegment
from mcaframe.modules.motion.joint_servo import JointServo
from mcaframe.modules.motion.min_jerk import MinJerkSegment, TrajectoryError, plan_min_jerk


def finite_difference_peaks(segment, n=4001):
    ts = np.linspace(0.0, segment.duration, n)
    q = np.array([segment.sample(t)[0] for t in ts])
    dt = ts[1] - ts[0]
    v = np.diff(q, axis=0) / dt
    a = np.diff(v, axis=0) / dt
    return np.abs(v).max(axis=0), np.abs(a).max(axis=0)


def test_rest_to_rest_boundary_conditions_and_closed_form_peaks():
    seg = MinJerkSegment([0.0, 1.0], [2.0, -1.0], 4.0)
    p, v, a = seg.sample(0.0)
    np.testing.assert_allclose(p, [0.0, 1.0])
    np.testing.assert_allclose(v, 0.0, atol=1e-12)
    np.testing.assert_allclose(a, 0.0, atol=1e-12)
    p, v, a = seg.sample(2.0)  # half way: middle position, peak speed 15/8 * D / T
    np.testing.assert_allclose(p, [1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(v, [1.875 * 2.0 / 4.0, -1.875 * 2.0 / 4.0], atol=1e-12)
    p, v, _ = seg.sample(10.0)
    np.testing.assert_allclose(p, [2.0, -1.0])
    np.testing.assert_allclose(v, 0.0)


def test_planned_duration_respects_both_limits():
    v_max = np.array([1.0, 0.5, 2.0])
    a_max = np.array([2.0, 4.0, 0.5])
    seg = plan_min_jerk([0.0, 0.0, 0.0], [1.5, -1.0, 0.3], v_max, a_max)
    v_peak, a_peak = finite_difference_peaks(seg)
    assert np.all(v_peak <= v_max * 1.001)
    assert np.all(a_peak <= a_max * 1.01)
    # and it is the shortest such: some axis is at a limit
    assert np.any(v_peak > 0.99 * v_max) or np.any(a_peak > 0.97 * a_max)


def test_start_in_motion_blends_without_a_jump():
    seg = plan_min_jerk([0.0], [1.0], 1.0, 2.0, v0=[0.8], a0=[0.5])
    p, v, a = seg.sample(0.0)
    assert v[0] == pytest.approx(0.8) and a[0] == pytest.approx(0.5)
    v_peak, _ = finite_difference_peaks(seg)
    assert v_peak[0] <= 1.0 * 1.01


def test_invalid_limits_are_refused():
    with pytest.raises(TrajectoryError, match="positive"):
        plan_min_jerk([0.0], [1.0], 0.0, 1.0)
    with pytest.raises(TrajectoryError, match="values"):
        MinJerkSegment([0.0, 1.0], [1.0], 1.0)


def test_cartesian_segment_is_a_straight_line_with_one_rotation_axis():
    start = pin.SE3(np.eye(3), np.array([0.3, -0.2, 0.9]))
    goal = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, math.pi / 2), np.array([0.5, -0.4, 1.1]))
    seg = CartesianSegment(start, goal, v_max=0.2, a_max=0.5, w_max=0.5, dw_max=1.0)
    direction = (goal.translation - start.translation) / np.linalg.norm(
        goal.translation - start.translation)
    for t in np.linspace(0.0, seg.duration, 50):
        p, rot, s = seg.sample(t)
        offset = p - start.translation
        assert np.linalg.norm(offset - (offset @ direction) * direction) < 1e-12
        # rotation about z only, by s * 90 degrees
        np.testing.assert_allclose(rot, pin.rpy.rpyToMatrix(0.0, 0.0, s * math.pi / 2),
                                   atol=1e-12)
    p, rot, s = seg.sample(seg.duration)
    np.testing.assert_allclose(p, goal.translation)
    assert s == pytest.approx(1.0)
    # limits: peak speed 15/8 L / T within v_max, turn rate within w_max
    length = np.linalg.norm(goal.translation - start.translation)
    assert 1.875 * length / seg.duration <= 0.2 + 1e-9
    assert 1.875 * (math.pi / 2) / seg.duration <= 0.5 + 1e-9


def run_servo(servo, desired, cycles, dt=0.01, measured=None):
    n = len(servo.joints)
    servo.time.dt = dt
    out = []
    for _ in range(cycles):
        servo.si[:n] = measured if measured is not None else servo.co[:n]
        servo.ci[:n] = desired
        servo.sense()
        servo.control()
        out.append(servo.co[:n].copy())
    return np.array(out)


def test_servo_waits_for_measurements_then_ramps_within_limits():
    servo = JointServo("servo", ["a", "b"], [-1.0, -1.0], [1.0, 0.5], [0.5, 1.0], [2.0, 2.0],
                       margin=0.01)
    servo.si[2:4] = 1.0  # both joints stale: nothing measured yet
    servo.si[:2] = [0.2, -0.3]
    servo.ci[:2] = [5.0, 5.0]
    servo.time.dt = 0.01
    servo.control()
    assert servo.co[2] == 0.0  # boards stay disabled
    servo.si[2:4] = 0.0
    servo.control()
    assert servo.co[2] == 1.0
    np.testing.assert_allclose(servo.co[:2], [0.2, -0.3], atol=0.01)  # starts where it is
    path = run_servo(servo, [5.0, 5.0], 400)
    v = np.diff(path, axis=0) / 0.01
    a = np.diff(v, axis=0) / 0.01
    assert np.all(np.abs(v) <= np.array([0.5, 1.0]) + 1e-9)
    assert np.all(np.abs(a) <= 2.0 + 1e-6)
    np.testing.assert_allclose(path[-1], [0.99, 0.49])  # clamped inside the soft limits


def test_servo_holds_measured_angles_on_a_driver_fault():
    servo = JointServo("servo", ["a"], [-1.0], [1.0], 1.0, 4.0)
    servo.time.dt = 0.01
    servo.control()  # ready (stale flags are 0)
    run_servo(servo, [0.8], 20)
    servo.si[0] = 0.3  # where the joint really is
    servo.si[2] = 1.0  # driver fault
    servo.ci[0] = 0.8
    servo.control()
    assert servo.co[0] == pytest.approx(0.3)
    servo.ci[1] = 1.0  # disable
    servo.control()
    assert servo.co[1] == 0.0
