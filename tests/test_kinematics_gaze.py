"""Head gaze: the camera axis points at the target within 0.5 degrees, within joint limits,
including with the torso turned and the platform moved; out-of-range targets are reported."""

import math

import numpy as np
import pytest

from mcaframe.groups.armar.model import HEAD_JOINTS, load_model
from mcaframe.modules.kinematics.gaze import GazeSolver


@pytest.fixture(scope="module")
def robot():
    return load_model()


@pytest.fixture(scope="module")
def solver(robot):
    return GazeSolver(robot, HEAD_JOINTS, "camera_link")


def camera_axis_error(robot, state, target):
    """Angle between camera_link's x axis and the line of sight, from a fresh FK."""
    check = robot.new_state()
    check.q[:] = state.q
    check.update()
    cam = check.placement(robot.frame_id("camera_link"))
    axis = cam.rotation[:, 0]
    sight = np.asarray(target) - cam.translation
    cos = float(axis @ sight) / float(np.linalg.norm(sight))
    return math.acos(max(-1.0, min(1.0, cos)))


def test_gaze_within_half_a_degree_for_targets_in_range(robot, solver):
    rng = np.random.default_rng(2)
    lower, upper = robot.limits(HEAD_JOINTS)
    checked = 0
    for _ in range(100):
        state = robot.new_state()
        state.set_base(*rng.uniform(-2, 2, 2), rng.uniform(-math.pi, math.pi))
        state.set_joint("torso_yaw", rng.uniform(-1.0, 1.0))
        state.set_joint("torso_pitch", rng.uniform(-0.2, 0.5))
        # a point in front of the head, inside the pan/tilt range
        pan, tilt = rng.uniform(-1.3, 1.3), rng.uniform(-0.5, 0.8)
        state.set_joint("head_pan", pan)
        state.set_joint("head_tilt", tilt)
        state.update()
        cam = state.placement(robot.frame_id("camera_link"))
        target = cam.translation + rng.uniform(0.5, 4.0) * cam.rotation[:, 0]
        state.set_joint("head_pan", 0.0)
        state.set_joint("head_tilt", 0.0)
        result = solver.solve(state, target, max_iterations=20)
        assert result.within_limits
        assert np.all(result.q >= lower) and np.all(result.q <= upper)
        assert camera_axis_error(robot, state, target) < math.radians(0.5)
        checked += 1
    assert checked == 100


def test_target_behind_the_robot_is_out_of_range(robot, solver):
    state = robot.new_state()
    target = np.array([-3.0, 0.2, 1.4])
    result = solver.solve(state, target, max_iterations=20)
    lower, upper = robot.limits(HEAD_JOINTS)
    assert not result.within_limits
    assert np.all(result.q >= lower) and np.all(result.q <= upper)
    assert camera_axis_error(robot, state, target) > math.radians(30)


def test_warm_started_tracking_of_a_moving_point(robot, solver):
    state = robot.new_state()
    errors = []
    for k in range(200):
        t = 0.01 * k
        target = np.array([2.0, math.sin(t), 1.4 + 0.3 * math.cos(t)])
        solver.solve(state, target, max_iterations=2)
        errors.append(camera_axis_error(robot, state, target))
    assert max(errors[20:]) < math.radians(0.5)
