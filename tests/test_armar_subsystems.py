"""Each subsystem group runs closed loop through its CAN JointDriver and simulated boards."""

import math

import numpy as np
import pinocchio as pin
import pytest

from mcaframe.groups.armar import build_arm, build_head, build_platform, build_torso
from mcaframe.groups.armar.model import HEAD_JOINTS, TORSO_JOINTS, arm_joints, load_model
from mcaframe.groups.armar.sim import SimulatedRun
from mcaframe.modules.kinematics.gaze_controller import GazeStatus
from mcaframe.modules.kinematics.hand_controller import HandStatus
from mcaframe.modules.platform.navigator import NavStatus
from mcaframe.modules.platform.obstacle_map import ObstacleMap

PERIOD = 0.01


@pytest.fixture(scope="module")
def robot():
    return load_model()


def joint_values(run, joints):
    return np.array([run.get(f"q_{j}") for j in joints])


def test_right_arm_moves_the_hand_to_a_target_and_holds_it(robot):
    joints = arm_joints("right")
    lower, upper = robot.limits(joints)
    with SimulatedRun(build_arm("right", robot), PERIOD) as run:
        run.step(5)
        assert run.get("fault") == 0.0
        target = (0.45, -0.30, 1.00)
        run.set(dict(target_x=target[0], target_y=target[1], target_z=target[2],
                     target_orient=0, target_mode=1))
        seen = set()
        reached = False
        for _ in range(1000):
            run.step()
            seen.add(int(run.get("status")))
            q = joint_values(run, joints)
            assert np.all(q >= lower - 1e-3) and np.all(q <= upper + 1e-3)
            if run.get("status") == HandStatus.REACHED:
                reached = True
                break
        assert reached
        assert {HandStatus.PLANNING, HandStatus.MOVING} <= seen
        hand = run.outputs(["hand_x", "hand_y", "hand_z"])
        assert np.linalg.norm(hand - target) < 0.01
        run.step(100)  # settles further and holds
        hand = run.outputs(["hand_x", "hand_y", "hand_z"])
        assert np.linalg.norm(hand - target) < 0.003
        assert run.get("reached") == 1.0
        assert run.get("fault") == 0.0


def test_unreachable_target_is_reported_and_the_arm_stays(robot):
    with SimulatedRun(build_arm("right", robot), PERIOD) as run:
        run.step(20)
        before = joint_values(run, arm_joints("right"))
        run.set(dict(target_x=1.4, target_y=-0.22, target_z=1.15, target_mode=1))
        run.step(50)
        assert run.get("status") == HandStatus.UNREACHABLE
        assert run.get("reached") == 0.0
        after = joint_values(run, arm_joints("right"))
        assert np.max(np.abs(after - before)) < 1e-3


def test_full_pose_target_with_orientation(robot):
    with SimulatedRun(build_arm("left", robot), PERIOD) as run:
        run.step(5)
        rpy = (0.0, -math.pi / 2, 0.0)  # TCP z axis along -x: the hand points forward
        run.set(dict(target_x=0.45, target_y=0.25, target_z=0.95, target_roll=rpy[0],
                     target_pitch=rpy[1], target_yaw=rpy[2], target_orient=1, target_mode=1))
        assert run.run_until(lambda: run.get("status") == HandStatus.REACHED, 15.0)
        run.step(100)
        measured = pin.rpy.rpyToMatrix(*run.outputs(["hand_roll", "hand_pitch", "hand_yaw"]))
        angle = np.linalg.norm(pin.log3(pin.rpy.rpyToMatrix(*rpy).T @ measured))
        assert angle < math.radians(2.0)
        assert run.get("orientation_error") < math.radians(2.0)


def test_arm_tracks_a_streamed_target(robot):
    with SimulatedRun(build_arm("right", robot), PERIOD) as run:
        run.step(5)
        errors = []
        for k in range(600):
            t = k * PERIOD
            target = (0.45, -0.3 + 0.1 * math.sin(t), 1.0 + 0.1 * math.cos(t))
            run.set(dict(target_x=target[0], target_y=target[1], target_z=target[2],
                         target_mode=2))
            run.step()
            if k > 300:
                errors.append(np.linalg.norm(run.outputs(["hand_x", "hand_y", "hand_z"])
                                             - target))
        assert run.get("status") == HandStatus.TRACKING
        assert max(errors) < 0.02  # 0.1 m/s target; the lag of servo and boards


def test_wrist_sensor_measures_payload_and_contact_in_its_frame(robot):
    with SimulatedRun(build_arm("right", robot), PERIOD) as run:
        run.step(3)
        run.set_sensor({"payload_mass": 1.0})
        run.step(2)
        # arm hanging (about) straight down: sensor frame = world frame, weight along -z
        assert run.get("ft_fz") == pytest.approx(-9.81, abs=0.05)
        assert abs(run.get("ft_tx")) < 0.01 and abs(run.get("ft_ty")) < 0.01
        run.set_sensor({"payload_mass": 0.0, "ext_fx": 10.0})
        run.step(2)
        # 10 N along x at the TCP, 0.09 m below the sensor: torque (0, 0, -0.09) x (10, 0, 0)
        assert run.get("ft_fx") == pytest.approx(10.0, abs=0.05)
        assert run.get("ft_ty") == pytest.approx(-0.9, abs=0.01)
        assert run.get("ft_force") == pytest.approx(10.0, abs=0.05)


def test_head_looks_at_a_point(robot):
    lower, upper = robot.limits(HEAD_JOINTS)
    with SimulatedRun(build_head(robot), PERIOD) as run:
        run.step(5)
        target = np.array([2.0, 0.8, 0.9])
        run.set(dict(gaze_x=target[0], gaze_y=target[1], gaze_z=target[2], gaze_mode=1))
        assert run.run_until(lambda: run.get("gaze_status") == GazeStatus.ON_TARGET, 3.0)
        run.step(50)
        cam = run.outputs(["camera_x", "camera_y", "camera_z"])
        rot = pin.rpy.rpyToMatrix(*run.outputs(["camera_roll", "camera_pitch", "camera_yaw"]))
        sight = (target - cam) / np.linalg.norm(target - cam)
        assert math.acos(min(1.0, float(rot[:, 0] @ sight))) < math.radians(0.5)
        q = joint_values(run, HEAD_JOINTS)
        assert np.all(q >= lower) and np.all(q <= upper)
        assert run.get("fault") == 0.0


def test_head_reports_a_target_out_of_range(robot):
    with SimulatedRun(build_head(robot), PERIOD) as run:
        run.step(5)
        run.set(dict(gaze_x=-3.0, gaze_y=0.0, gaze_z=1.4, gaze_mode=1))
        run.step(150)
        assert run.get("gaze_status") == GazeStatus.OUT_OF_RANGE
        assert run.get("fault") == 0.0  # held at the limit, not driven into the hard stop


def test_torso_moves_to_a_posture(robot):
    with SimulatedRun(build_torso(robot), PERIOD) as run:
        run.step(5)
        goal = np.array([0.4, 0.2, -0.1])
        run.set({f"target_{j}": v for j, v in zip(TORSO_JOINTS, goal, strict=True)} | {"move": 1})
        assert run.run_until(lambda: run.get("status") == 3, 10.0)
        assert np.max(np.abs(joint_values(run, TORSO_JOINTS) - goal)) < 0.01


def box_distance(x, y, cx, cy, hx, hy):
    return math.hypot(max(abs(x - cx) - hx, 0.0), max(abs(y - cy) - hy, 0.0))


def test_platform_drives_round_obstacles_without_touching_them(robot):
    # a wall across the direct line and a pillar; goal behind them, facing +y
    world = (ObstacleMap((-4.0, -3.0, 4.0, 3.0)).add_walls(0.1)
             .add_box(0.0, -0.4, 0.4, 3.6).add_circle(2.0, 1.2, 0.3))

    def clearance(x, y):  # footprint circle (0.40 m) to the obstacles, by hand
        d = min(box_distance(x, y, 0.0, -0.4, 0.2, 1.8), math.hypot(x - 2.0, y - 1.2) - 0.3,
                x + 3.9, 3.9 - x, y + 2.9, 2.9 - y)
        return d - 0.40

    start, goal = (-2.5, -1.0, 0.0), (2.5, -1.5, math.pi / 2)
    with SimulatedRun(build_platform(robot, known_map=world, start=start), PERIOD) as run:
        boards = run.plan.find("platform/driver").boards
        run.step(3)
        run.set(dict(goal_x=goal[0], goal_y=goal[1], goal_theta=goal[2], goal_mode=1))
        # ground truth from the simulated boards' wheel angles (not from the robot's odometry)
        x, y, th = start
        last = (boards.joint("left_wheel").position, boards.joint("right_wheel").position)
        worst = math.inf
        arrived = False
        for _ in range(6000):
            run.step()
            now = (boards.joint("left_wheel").position, boards.joint("right_wheel").position)
            ds = 0.1 * 0.5 * ((now[0] - last[0]) + (now[1] - last[1]))
            dth = 0.1 * ((now[1] - last[1]) - (now[0] - last[0])) / 0.5
            x += ds * math.cos(th + 0.5 * dth)
            y += ds * math.sin(th + 0.5 * dth)
            th += dth
            last = now
            worst = min(worst, clearance(x, y))
            if run.get("nav_status") == NavStatus.ARRIVED:
                arrived = True
                break
        assert arrived
        assert worst > 0.0
        assert math.hypot(x - goal[0], y - goal[1]) < 0.05
        assert abs(math.remainder(th - goal[2], 2 * math.pi)) < math.radians(3)
        # odometry agrees with the truth
        assert math.hypot(run.get("base_x") - x, run.get("base_y") - y) < 0.02
        assert run.get("path_length") > math.hypot(goal[0] - start[0], goal[1] - start[1])
        assert run.get("fault") == 0.0


def test_platform_reports_an_unreachable_goal(robot):
    world = ObstacleMap((-3.0, -3.0, 3.0, 3.0)).add_walls(0.1).add_circle(2.0, 0.0, 0.5)
    with SimulatedRun(build_platform(robot, known_map=world), PERIOD) as run:
        run.step(3)
        run.set(dict(goal_x=2.0, goal_y=0.1, goal_theta=0.0, goal_mode=1))
        run.step(20)
        assert run.get("nav_status") == NavStatus.NO_PATH
        assert abs(run.get("base_v")) < 1e-6


def test_platform_laser_stops_for_an_unknown_obstacle(robot):
    known = ObstacleMap((-4.0, -3.0, 4.0, 3.0)).add_walls(0.1)
    world = known.copy().add_circle(1.5, 0.0, 0.3)  # not on the planner's map
    with SimulatedRun(build_platform(robot, known_map=known, world_map=world), PERIOD) as run:
        # the lasers alone: with mapping on, the grid takes the obstacle in and the navigator
        # drives round it (tests/test_platform_mapping.py)
        run.plan.find("platform/map").set_parameter("mapping", False)
        run.step(3)
        run.set(dict(goal_x=3.0, goal_y=0.0, goal_theta=0.0, goal_mode=1))
        assert run.run_until(lambda: run.get("nav_status") == NavStatus.BLOCKED, 10.0)
        run.step(100)
        assert run.get("nav_status") == NavStatus.BLOCKED
        assert run.get("base_x") + 0.3 < 1.5 - 0.3  # scanner in front of the obstacle
        assert run.get("front_min") < 0.5
