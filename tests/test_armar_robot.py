"""The whole robot: one group of five subsystems with world-frame task interfaces, wired for a
coordination net; found by `mcaframe run/graph`; faults surface as elements."""

import math

import numpy as np
import pytest

import mcaframe.groups.armar as armar
from mcaframe import Group
from mcaframe.cli import main
from mcaframe.groups.armar import TARGETS, build_robot
from mcaframe.groups.armar.model import SUBSYSTEMS, load_model, subsystem_joints
from mcaframe.groups.armar.sim import SimulatedRun
from mcaframe.modules.kinematics.gaze_controller import GazeStatus
from mcaframe.modules.kinematics.hand_controller import HandStatus
from mcaframe.targets import resolve_target

PERIOD = 0.01


@pytest.fixture(scope="module")
def structure():
    return build_robot().compile().structure()


def test_five_subsystems_23_joints(structure):
    paths = {m.path for m in structure.modules}
    for name in SUBSYSTEMS:
        assert f"armar/{name}" in paths
        assert f"armar/{name}/task" in paths  # what a coordination net gates
        assert f"armar/{name}/driver" in paths
    joints = [j for name in SUBSYSTEMS for j in subsystem_joints(name)]
    assert len(joints) == len(set(joints)) == 23
    assert set(joints) == set(load_model().joint_names)
    robot_so = structure.module("armar").vectors.so
    for joint in joints:  # every joint angle is visible at the robot level
        owner = next(n for n in SUBSYSTEMS if joint in subsystem_joints(n))
        assert f"{owner}_q_{joint}" in robot_so


def test_task_interfaces_at_the_robot_level(structure):
    root = structure.root_module
    ci, so = root.vectors.ci, root.vectors.so
    for side in ("left_arm", "right_arm"):
        for e in ("target_x", "target_y", "target_z", "target_roll", "target_pitch",
                  "target_yaw", "target_orient", "target_mode"):
            assert f"{side}_{e}" in ci
        for e in ("status", "reached", "hand_x", "ft_fz", "fault"):
            assert f"{side}_{e}" in so
    for e in ("head_gaze_x", "head_gaze_y", "head_gaze_z", "head_gaze_mode",
              "platform_goal_x", "platform_goal_y", "platform_goal_theta", "platform_goal_mode",
              "torso_move"):
        assert e in ci
    for e in ("head_gaze_status", "head_camera_x", "platform_base_x", "platform_nav_status",
              "platform_clearance", "torso_status"):
        assert e in so


def test_platform_pose_and_torso_feed_head_and_arms(structure):
    edges = [e for e in structure.edges if e.owner == "armar" and not e.export]
    pairs = {(e.src, e.dst): set(e.pairs) for e in edges}
    for dst in ("armar/head", "armar/left_arm", "armar/right_arm"):
        base = pairs[("armar/platform", dst)]
        assert {(n, n) for n in ("base_x", "base_y", "base_theta")} == base
        torso = pairs[("armar/torso", dst)]
        assert ("q_torso_yaw", "q_torso_yaw") in torso


def test_registered_for_the_command_line():
    assert TARGETS == {"armar": build_robot}
    group = resolve_target("mcaframe.groups.armar:build_robot")
    assert isinstance(group, Group) and group.name == "armar"
    assert armar.TASK_GROUPS["right_arm"] == "right_arm/task"


def test_graph_command_draws_the_robot(tmp_path):
    out = tmp_path / "armar.dot"
    assert main(["graph", "mcaframe.groups.armar:build_robot", "-o", str(out)]) == 0
    dot = out.read_text()
    for name in SUBSYSTEMS:
        assert name in dot


def test_world_frame_targets_with_the_platform_away_from_the_origin():
    start = (1.0, -0.5, math.pi / 2)
    with SimulatedRun(build_robot(start=start), PERIOD) as run:
        run.step(5)
        assert run.get("platform_base_x") == pytest.approx(1.0)
        # a point 2 m ahead of the robot (ahead is +y in the world now), at head height
        gaze = (1.0, 1.5, 1.3)
        # the right hand 0.45 m ahead and 0.3 m to the right of the robot
        c, s = math.cos(start[2]), math.sin(start[2])
        local = (0.45, -0.3, 1.0)
        hand = (start[0] + c * local[0] - s * local[1], start[1] + s * local[0] + c * local[1],
                local[2])
        run.set(dict(head_gaze_x=gaze[0], head_gaze_y=gaze[1], head_gaze_z=gaze[2],
                     head_gaze_mode=1, right_arm_target_x=hand[0], right_arm_target_y=hand[1],
                     right_arm_target_z=hand[2], right_arm_target_mode=1))
        assert run.run_until(lambda: run.get("right_arm_status") == HandStatus.REACHED, 15.0)
        assert run.get("head_gaze_status") == GazeStatus.ON_TARGET
        measured = run.outputs(["right_arm_hand_x", "right_arm_hand_y", "right_arm_hand_z"])
        assert np.linalg.norm(measured - hand) < 0.01
        # the torso turns: head and hand compensate (both targets are world points)
        run.set(dict(torso_target_torso_yaw=0.3, torso_move=1))
        assert run.run_until(lambda: run.get("torso_status") == 3, 10.0)
        run.step(100)
        assert run.get("head_gaze_status") == GazeStatus.ON_TARGET
        measured = run.outputs(["right_arm_hand_x", "right_arm_hand_y", "right_arm_hand_z"])
        assert np.linalg.norm(measured - hand) < 0.01
        for name in SUBSYSTEMS:
            assert run.get(f"{name}_fault") == 0.0


def test_a_silent_board_becomes_a_fault_element_and_the_arm_holds():
    with SimulatedRun(build_robot(), PERIOD) as run:
        run.step(5)
        driver = run.plan.find("armar/right_arm/driver")
        run.set(dict(right_arm_target_x=0.45, right_arm_target_y=-0.3, right_arm_target_z=1.0,
                     right_arm_target_mode=1))
        run.step(40)
        driver.boards.silence_board(2)  # the elbow's board stops answering mid-move
        assert run.run_until(lambda: run.get("right_arm_fault") == 1.0, 1.0)
        assert run.get("right_arm_fault_joint") >= 3  # a joint of board 2 (slots 3..5)
        held = run.get("right_arm_q_right_shoulder_pitch")
        run.step(50)
        # the servo holds the measured angle: the joint only brakes to a stop
        assert run.get("right_arm_q_right_shoulder_pitch") == pytest.approx(held, abs=0.01)
        assert run.get("left_arm_fault") == 0.0  # other subsystems are on their own buses
        # the board comes back; a disable pulse acknowledges the fault and re-arms
        driver.boards.silence_board(2, False)
        run.set(dict(right_arm_disable=1))
        run.step(3)
        run.set(dict(right_arm_disable=0))
        assert run.run_until(lambda: run.get("right_arm_fault") == 0.0, 1.0)
        assert run.run_until(lambda: run.get("right_arm_status") == HandStatus.REACHED, 15.0)
