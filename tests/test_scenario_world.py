"""The simulated world's modules, one at a time, against values worked out by hand."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mcaframe.modules.world import (
    Bottle,
    Box,
    Circle,
    Dumbbell,
    ObstacleField,
    Person,
    RobotBody,
    Scene,
    Step,
    StereoCamera,
    WorldError,
)

TABLE = Box("table", x=2.0, y=0.0, z=0.375, half_x=0.4, half_y=0.6, half_z=0.375)


def _tick(module, dt: float = 0.01, times: int = 1) -> None:
    module.time.dt = dt
    for _ in range(times):
        module.sense()


def _camera(**params) -> StereoCamera:
    camera = StereoCamera("camera", ["head"], **params)
    camera.si[0:9] = (0, 0, 1.5, 1, 0, 0, 0, 0, 1)  # at 1.5 m height, looking along +x
    return camera


def test_camera_sees_a_point_ahead_and_reports_angles():
    camera = _camera(dropout=0.0, sigma_px=0.0)
    camera.si[9:12] = (2.0, 0.5, 1.5)
    _tick(camera)
    seen, x, y, z, azimuth, elevation = camera.so
    assert seen == 1.0
    assert (x, y, z) == pytest.approx((2.0, 0.5, 1.5))
    assert azimuth == pytest.approx(math.atan2(0.5, 2.0))  # left is positive
    assert elevation == pytest.approx(0.0)


@pytest.mark.parametrize("point", [(-2.0, 0.0, 1.5),   # behind
                                   (1.0, 1.5, 1.5),    # 56 deg to the side > 35 deg half fov
                                   (1.0, 0.0, 3.0),    # 56 deg up > 27.5 deg half fov
                                   (6.0, 0.0, 1.5),    # beyond max range
                                   (0.1, 0.0, 1.5)])   # closer than the stereo minimum
def test_camera_misses_points_outside_its_view(point):
    camera = _camera(dropout=0.0)
    camera.si[9:12] = point
    _tick(camera)
    assert camera.so[0] == 0.0


def test_camera_follows_its_pose():
    camera = _camera(dropout=0.0, sigma_px=0.0)
    camera.si[0:9] = (0, 0, 1.5, 0, 1, 0, 0, 0, 1)  # now looking along +y
    camera.si[9:12] = (0.5, 2.0, 1.5)
    _tick(camera)
    assert camera.so[0] == 1.0
    assert camera.so[4] == pytest.approx(-math.atan2(0.5, 2.0))  # to the right of the axis


def test_camera_noise_grows_with_the_square_of_depth():
    def depth_std(depth: float) -> float:
        camera = _camera(dropout=0.0, sigma_px=2.0, seed=7)
        camera.si[9:12] = (depth, 0.0, 1.5)
        samples = []
        for _ in range(2000):
            _tick(camera)
            samples.append(camera.so[1])
        return float(np.std(samples))

    near, far = depth_std(1.0), depth_std(3.0)
    # sigma_z = z^2 * sigma_px / (f * b) = 1 * 2 / (500 * 0.09) = 0.0444 m at 1 m
    assert near == pytest.approx(2.0 / (500 * 0.09), rel=0.1)
    assert far / near == pytest.approx(9.0, rel=0.15)


def test_camera_dropouts_are_seeded_and_at_the_given_rate():
    def run(seed: int) -> list[float]:
        camera = _camera(dropout=0.2, seed=seed)
        camera.si[9:12] = (2.0, 0.0, 1.5)
        seen = []
        for _ in range(3000):
            _tick(camera)
            seen.append(camera.so[0])
        return seen

    first, again, other = run(3), run(3), run(4)
    assert first == again
    assert first != other
    assert 1.0 - np.mean(first) == pytest.approx(0.2, abs=0.025)


def test_person_walks_at_its_speed_and_faces_the_robot():
    person = Person("person", [Step(walk_to=(2.0, 0.0), speed=0.5, face=None),
                               Step(duration=1.0, face=(0.0, 0.0), speak=True)],
                    start=(0.0, 0.0))
    _tick(person, 0.01, 200)  # 2 s at 0.5 m/s
    assert person.so[person.SO.x] == pytest.approx(1.0, abs=1e-6)
    assert person.so[person.SO.speaking] == 0.0
    _tick(person, 0.01, 201)
    assert person.so[person.SO.x] == pytest.approx(2.0)
    assert person.so[person.SO.yaw] == pytest.approx(math.pi)  # turned to look at the origin
    assert person.so[person.SO.speaking] == 1.0
    assert person.so[person.SO.head_z] == pytest.approx(1.65)


def test_offer_step_holds_the_right_hand_out_until_the_bottle_is_taken():
    person = Person("person", [Step(hands="offer", until_taken=True, duration=100.0),
                               Step(duration=1.0)], start=(1.0, 0.0), yaw=math.pi)
    _tick(person, 0.01, 50)
    assert person.so[person.SO.offering] == 1.0
    # right hand 0.4 m in front (towards -x) and 0.05 m to the person's right (+y here)
    hand = person.so[person.SO.right_hand_x:person.SO.right_hand_z + 1]
    assert hand == pytest.approx((0.6, 0.05, 1.0))
    person.si[0] = 1.0
    _tick(person)
    assert person.so[person.SO.offering] == 0.0


def test_person_script_is_checked():
    with pytest.raises(WorldError, match="hands"):
        Step(duration=1.0, hands="juggle")
    with pytest.raises(WorldError, match="duration"):
        Step()


def _bottle(**params) -> Bottle:
    bottle = Bottle("bottle", (TABLE,), **params)
    bottle.si[0:3] = (1.0, 0.0, 1.0)  # in the person's hand
    return bottle


def test_grasp_succeeds_within_the_capture_radius_and_the_wrist_feels_the_weight():
    bottle = _bottle()
    bottle.si[3:6] = (1.0, 0.03, 1.0)
    _tick(bottle)
    assert bottle.so[bottle.SO.held_by_person] == 1.0
    bottle.si[6] = 1.0  # close the gripper
    _tick(bottle)
    assert bottle.so[bottle.SO.held_by_robot] == 1.0
    assert bottle.so[bottle.SO.wrist_load] == pytest.approx(0.5 * 9.81)
    bottle.si[3:6] = (1.5, 0.03, 1.2)  # carried rigidly with the grasp offset
    _tick(bottle)
    assert tuple(bottle.so[0:3]) == pytest.approx((1.5, 0.0, 1.2))


def test_grasp_fails_when_the_hand_is_too_far_or_the_bottle_slips():
    bottle = _bottle()
    bottle.si[3:6] = (1.0, 0.06, 1.0)  # 6 cm away, capture radius 4 cm
    bottle.si[6] = 1.0
    _tick(bottle)
    assert bottle.so[bottle.SO.held_by_robot] == 0.0
    assert bottle.so[bottle.SO.wrist_load] == 0.0
    assert bottle.so[bottle.SO.failed_attempts] == 1.0

    slippery = _bottle(slips=1)
    slippery.si[3:6] = (1.0, 0.0, 1.0)
    for grip in (1.0, 0.0, 1.0):
        slippery.si[6] = grip
        _tick(slippery)
    assert slippery.so[slippery.SO.attempts] == 2.0
    assert slippery.so[slippery.SO.failed_attempts] == 1.0
    assert slippery.so[slippery.SO.held_by_robot] == 1.0


def test_release_puts_the_bottle_on_the_table_or_drops_it():
    bottle = _bottle()
    bottle.si[0:3] = (2.1, 0.2, 0.87)
    bottle.si[3:7] = (2.1, 0.2, 0.87, 1.0)
    _tick(bottle)
    bottle.si[6] = 0.0  # open 2 cm above the table top (bottle centre 0.1 above its bottom)
    _tick(bottle)
    assert bottle.so[bottle.SO.on_support] == 1.0
    assert tuple(bottle.so[0:3]) == pytest.approx((2.1, 0.2, 0.85))

    dropped = _bottle()
    dropped.si[0:3] = (1.0, 0.0, 1.0)
    dropped.si[3:7] = (1.0, 0.0, 1.0, 1.0)
    _tick(dropped)
    dropped.si[6] = 0.0
    _tick(dropped)
    assert dropped.so[dropped.SO.on_floor] == 1.0
    assert dropped.so[2] == pytest.approx(0.1)


def test_dumbbell_is_lifted_by_both_hands_and_reports_tilt_and_stretch():
    stand = Box("stand", x=0.5, y=0.0, z=0.4, half_x=0.15, half_y=0.3, half_z=0.4)
    bell = Dumbbell("dumbbell", stand, width=0.3)
    left, right = bell.handle("left"), bell.handle("right")
    assert left == pytest.approx([0.5, 0.15, 0.83])
    bell.si[:] = (*left, 1.0, *right, 0.0)
    _tick(bell)
    assert bell.so[bell.SO.held_left] == 1.0
    assert bell.so[bell.SO.lifted] == 0.0
    bell.si[7] = 1.0
    _tick(bell)
    assert bell.so[bell.SO.lifted] == 1.0
    # lift the left hand 1 cm more than the right and pull 2 mm apart
    bell.si[0:3] = (0.5, 0.151, 1.01)
    bell.si[4:7] = (0.5, -0.151, 1.00)
    _tick(bell)
    span = math.hypot(0.302, 0.01)
    assert bell.so[bell.SO.tilt_deg] == pytest.approx(math.degrees(math.atan2(0.01, 0.302)))
    assert bell.so[bell.SO.grasp_width] == pytest.approx(0.3)
    assert bell.so[bell.SO.stretch] == pytest.approx(span - 0.3)
    assert bell.so[bell.SO.mass_per_hand] == pytest.approx(0.5)
    assert bell.so[bell.SO.z] == pytest.approx(1.005)
    bell.si[3] = 0.0  # let go with one hand away from the stand: it falls
    _tick(bell)
    assert bell.so[bell.SO.dropped] == 1.0


def test_clearance_to_obstacles_movers_and_walls():
    scene = Scene(TABLE, (Circle("pillar", 0.0, 1.5, 0.25),), bounds=(-2, -2, 4, 2),
                  place_target=(2.0, 0.0))
    field = ObstacleField("field", scene, movers=("person",), footprint_radius=0.4)
    field.si[:] = (0.0, 0.0, 3.0, 1.0, 0.25)
    _tick(field)
    assert field.so[0] == pytest.approx(1.5 - 0.25 - 0.4)  # the pillar is nearest
    field.si[0:2] = (1.0, 0.0)  # table edge at x = 1.6
    _tick(field)
    assert field.so[0] == pytest.approx(0.6 - 0.4)
    field.si[2:5] = (1.5, -0.5, 0.25)
    _tick(field)
    assert field.so[0] == pytest.approx(math.hypot(0.5, 0.5) - 0.65)
    assert field.names[int(field.so[3])] == "person"
    field.si[0:2] = (1.4, 0.0)
    _tick(field)
    assert field.so[field.SO.collision] == 1.0
    assert field.so[field.SO.min_clearance] == pytest.approx(-0.2)


def test_place_target_must_be_on_the_table():
    with pytest.raises(WorldError, match="not on the table"):
        Scene(TABLE, (), place_target=(0.0, 0.0))


def test_robot_body_gives_world_poses_of_the_camera_and_hands():
    from mcaframe.modules.kinematics.robot_model import RobotModel

    urdf = Path(__file__).resolve().parents[1] / "groups" / "armar" / "armar.urdf"
    robot = RobotModel.from_urdf(urdf)
    body = RobotBody("body", robot, ["head_pan"], ["camera_link", "right_tcp"],
                     axes=["camera_link"])
    body.si[:] = (1.0, 2.0, math.pi / 2, 0.0)
    _tick(body)
    named = body.named("so")
    # camera_link is 0.1 m in front of the head, 1.4 m up; the robot faces +y at (1, 2)
    assert (named["camera_link_x"], named["camera_link_y"], named["camera_link_z"]) == \
        pytest.approx((1.0, 2.1, 1.4))
    assert (named["right_tcp_x"], named["right_tcp_y"]) == pytest.approx((1.22, 2.0))
    assert (named["camera_link_fwd_x"], named["camera_link_fwd_y"]) == pytest.approx((0, 1))
    body.si[3] = math.pi / 2  # pan the head to the left: the camera looks along -x
    _tick(body)
    assert body.named("so")["camera_link_fwd_x"] == pytest.approx(-1.0)


def test_camera_takes_a_roll_pitch_yaw_pose_as_forward_kinematics_gives_it():
    camera = StereoCamera("camera", ["head"], pose="rpy", dropout=0.0, sigma_px=0.0)
    # yawed 90 deg to the left, pitched 30 deg down (positive pitch turns x towards -z)
    camera.si[0:6] = (0.0, 0.0, 1.5, 0.0, math.radians(30.0), math.pi / 2)
    camera.si[6:9] = (0.0, 2.0, 1.5 - 2.0 * math.tan(math.radians(30.0)))
    _tick(camera)
    assert camera.so[0] == 1.0
    assert camera.so[4] == pytest.approx(0.0, abs=1e-9)  # on the optical axis
    assert camera.so[5] == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(WorldError, match="pose"):
        StereoCamera("camera", ["head"], pose="quaternion")


def test_camera_does_not_see_through_occluders():
    wall = Box("divider", x=1.0, y=0.0, z=1.0, half_x=0.05, half_y=0.5, half_z=1.0)
    pillar = Circle("pillar", x=1.0, y=1.0, radius=0.2, height=1.2)
    camera = StereoCamera("camera", ["a", "b", "c"], occluders=(wall, pillar), dropout=0.0,
                          fov_h_deg=120.0, fov_v_deg=120.0)
    camera.si[0:9] = (0, 0, 1.5, 1, 0, 0, 0, 0, 1)
    camera.si[9:18] = (2.0, 0.2, 1.5,    # behind the divider
                       2.0, 2.0, 1.6,    # behind the pillar, but the line passes above it
                       2.0, 0.8, 2.4)    # over the divider's top (2 m)? line at x=1: 1.95
    _tick(camera)
    assert camera.so[0] == 0.0
    assert camera.so[6] == 1.0
    assert camera.so[12] == 0.0  # at x = 1 the line is at 1.95 m: still inside the divider
    camera.si[15:18] = (2.0, 0.8, 2.8)  # line at x = 1 now at 2.15 m: above the divider
    _tick(camera)
    assert camera.so[12] == 1.0
    low = StereoCamera("camera", ["a"], occluders=(pillar,), dropout=0.0, fov_h_deg=120.0)
    low.si[0:9] = (0, 0, 1.0, 1, 1, 0, 0, 0, 1)
    low.si[9:12] = (2.0, 2.0, 1.0)  # straight through the 1.2 m pillar
    _tick(low)
    assert low.so[0] == 0.0


def test_hands_move_to_a_new_pose_continuously():
    from mcaframe.modules.world.person_script import HAND_SPEED

    person = Person("person", [Step(duration=0.5), Step(duration=2.0, hands="reach")],
                    start=(0.0, 0.0))
    _tick(person, 0.01, 50)
    previous = tuple(person.so[person.SO.left_hand_x:person.SO.left_hand_z + 1])
    steps = []
    for _ in range(100):
        _tick(person)
        now = tuple(person.so[person.SO.left_hand_x:person.SO.left_hand_z + 1])
        steps.append(math.dist(now, previous))
        previous = now
    assert max(steps) <= HAND_SPEED * 0.01 + 1e-9
    assert previous == pytest.approx((0.45, 0.2, 1.3))  # arrived at the reach pose
