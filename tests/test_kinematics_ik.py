"""Arm IK by damped least squares: reachable targets within 1 mm, unreachable ones reported,
joint limits never exceeded, human-like posture preference."""

import math

import numpy as np
import pinocchio as pin
import pytest

from mcaframe.groups.armar.model import arm_joints, arm_rest_posture, load_model
from mcaframe.modules.kinematics.dls_ik import DlsIkSolver, IkStatus


@pytest.fixture(scope="module")
def robot():
    return load_model()


@pytest.fixture(scope="module")
def solver(robot):
    return DlsIkSolver(robot, arm_joints("right"), "right_tcp",
                       posture=arm_rest_posture("right"), elbow_frame="right_elbow_link",
                       elbow_low_gain=0.02)


def tcp_of(robot, solver, q, base=None):
    state = robot.new_state()
    if base is not None:
        state.set_base(*base)
    state.q[solver.qi] = q
    state.update()
    placement = state.placement(solver.tip_id)
    return placement.translation.copy(), placement.rotation.copy()


def start_state(robot, solver):
    state = robot.new_state()
    state.q[solver.qi] = solver.posture
    return state


def test_reachable_poses_are_reached_within_1mm(robot, solver):
    rng = np.random.default_rng(11)
    span = solver.upper - solver.lower
    for _ in range(40):
        q_true = solver.lower + span * (0.05 + 0.9 * rng.random(solver.n))
        p, rot = tcp_of(robot, solver, q_true)
        result = solver.solve(start_state(robot, solver), p, rot)
        assert result.status == IkStatus.SOLVED
        p_found, rot_found = tcp_of(robot, solver, result.q)
        assert np.linalg.norm(p_found - p) < 1e-3
        assert np.linalg.norm(pin.log3(rot.T @ rot_found)) < math.radians(0.5)


def test_position_only_targets_in_front_of_the_robot(robot, solver):
    for target in ([0.45, -0.25, 1.0], [0.3, -0.5, 0.9], [0.5, 0.0, 1.2], [0.2, -0.3, 0.6]):
        result = solver.solve(start_state(robot, solver), np.array(target))
        assert result.success, target
        p, _ = tcp_of(robot, solver, result.q)
        assert np.linalg.norm(p - target) < 1e-3


def test_targets_follow_the_platform_pose(robot, solver):
    base = (2.0, -1.0, math.pi / 2)
    local = np.array([0.45, -0.25, 1.0])
    c, s = math.cos(base[2]), math.sin(base[2])
    world = np.array([base[0] + c * local[0] - s * local[1],
                      base[1] + s * local[0] + c * local[1], local[2]])
    state = start_state(robot, solver)
    state.set_base(*base)
    result = solver.solve(state, world)
    assert result.success
    p, _ = tcp_of(robot, solver, result.q, base=base)
    assert np.linalg.norm(p - world) < 1e-3


def test_out_of_reach_target_is_reported_at_once(robot, solver):
    search = solver.search(start_state(robot, solver), np.array([1.5, -0.22, 1.15]))
    result = search.advance(1)
    assert result.status == IkStatus.UNREACHABLE
    assert result.iterations == 0
    assert result.position_error > 0.5


def test_target_inside_the_shoulder_is_unreachable(robot, solver):
    # within the reach sphere, but no elbow flexion within limits folds the arm that far
    target = np.array([0.05, -0.22, 1.15])
    result = solver.solve(start_state(robot, solver), target)
    assert result.status == IkStatus.UNREACHABLE
    assert result.position_error > 0.05
    assert np.all(result.q >= solver.lower) and np.all(result.q <= solver.upper)


def test_impossible_orientation_is_unreachable_not_approximated(robot, solver):
    # a reachable point in front, but the hand would have to point back into the forearm
    p = np.array([0.45, -0.22, 0.85])
    rot = pin.rpy.rpyToMatrix(0.0, math.pi / 2, 0.0)  # TCP z axis along +x: hand points back
    result = solver.solve(start_state(robot, solver), p, rot)
    assert result.status == IkStatus.UNREACHABLE
    assert result.position_error > 1e-3 or result.orientation_error > math.radians(0.5)


def test_joint_limits_hold_over_1000_random_targets(robot, solver):
    rng = np.random.default_rng(5)
    shoulder = np.array([0.0, -0.22, 1.15])
    state = start_state(robot, solver)
    worst_low = worst_high = 0.0
    for k in range(1000):
        target = shoulder + rng.uniform(-0.9, 0.9, 3)
        rot = pin.rpy.rpyToMatrix(*rng.uniform(-math.pi, math.pi, 3)) if k % 2 else None
        search = solver.search(state, target, rot, iterations_per_try=6)
        result = search.advance(6)
        q = result.q
        worst_low = min(worst_low, float(np.min(q - solver.lower)))
        worst_high = min(worst_high, float(np.min(solver.upper - q)))
        state.q[solver.qi] = q  # the next target starts where this one stopped
    assert worst_low >= 0.0
    assert worst_high >= 0.0


def test_null_space_keeps_a_human_like_elbow(robot, solver):
    # the same hand position solved from the rest posture: elbow bent, below the shoulder,
    # upper arm not raised above the horizontal
    target = np.array([0.4, -0.3, 0.95])
    result = solver.solve(start_state(robot, solver), target)
    assert result.success
    state = robot.new_state()
    state.q[solver.qi] = result.q
    state.update()
    elbow = state.placement(robot.frame_id("right_elbow_link")).translation
    shoulder = state.placement(robot.frame_id("right_shoulder_pitch_link")).translation
    assert elbow[2] < shoulder[2] - 0.1
    elbow_angle = result.q[list(solver.joints).index("right_elbow")]
    assert elbow_angle < -0.3
