"""The world a task file runs in: the fetch-and-place room (a person walks up and offers a
bottle, a table behind two obstacles), ARMAR with its task interfaces, its perception, and a
TaskRunner that runs the verified task net. The fetch-and-place scenario is this world running
the shipped task nets/tasks/fetch_and_place.toml.

The bottle can be taken by either hand (`TwoHandsBottle`); the cameras track the bottle and
the person's head and feed every subsystem that looks or reaches; `PersonNearby` raises
``person_detected``. The robot plans on its own map, an occupancy grid that starts from the
floor plan and is kept up to date from both lasers; the lasers see the world's true shapes,
the person included. An aborted task brakes every subsystem (`AbortBrakes`): the safe state.
"""

from __future__ import annotations

from mcaframe import Group
from mcaframe.groups.armar import build_robot
from mcaframe.groups.armar.tasks import catalogue
from mcaframe.groups.armar.tasks.events import PersonNearby
from mcaframe.groups.armar.tasks.safe_state import AbortBrakes
from mcaframe.groups.scenarios.common.open_inputs import (
    leave_person_following_open,
    leave_wrenches_open,
)
from mcaframe.groups.scenarios.common.perception import PointTracker
from mcaframe.modules.world import (
    MovingShapes,
    ObstacleField,
    Person,
    Step,
    StereoCamera,
    Table,
    TwoHandsBottle,
    WorldShapes,
    fetch_scene,
    scene_map,
)
from mcaframe.modules.world.person_script import BODY_RADIUS
from mcaframe.task import TaskSpec, plan_task
from mcaframe.task.runner import Replanner, TaskRunner
from mcaframe.task.wiring import wire_runner

LOOKERS = ("head", "left_arm", "right_arm")
XYZ = ("x", "y", "z")


def person_script() -> list[Step]:
    """Walk up to the robot, offer the bottle until it is taken, then walk away."""
    return [
        Step(walk_to=(0.9, -0.3), speed=0.8),
        Step(duration=0.5, face=(0.0, -0.3)),
        Step(duration=30.0, face=(0.0, -0.3), hands="offer", until_taken=True),
        Step(duration=0.5, face=(0.0, -0.3)),
        Step(walk_to=(2.2, -2.0), speed=0.8),
        Step(duration=60.0),
    ]


def build(task: TaskSpec, seed: int = 1, *, slips: int = 0,
          replanner: Replanner | None = None, name: str = "task_world",
          runner_name: str = "tasks", driver_options: dict | None = None):
    """The world group with the task planned and verified (TaskRejected if unsound).

    ``name`` and ``runner_name`` name the root group and the runner (a scenario keeps its own
    log topics); ``driver_options`` go to every CAN driver (`build_robot`)."""
    cat = catalogue()
    report = plan_task(task, cat)
    scene = fetch_scene()
    world = WorldShapes(scene, movers={"person": BODY_RADIUS})
    root = Group(name, doc=f"task '{task.name}' in the fetch-and-place room")
    robot = root.add(build_robot(known_map=scene_map(scene), world_map=world.laser_map,
                                 tasks=cat, driver_options=driver_options))
    person = root.add(Person("person", person_script(), start=(2.4, -1.2)))
    movers = root.add(MovingShapes("world", world, movers=("person",)))
    bottle = root.add(TwoHandsBottle("bottle", (scene.table,), start_holder="person",
                                     slips=slips))
    root.add(Table("table", scene.table, scene.place_target))
    field = root.add(ObstacleField("clearance", world, movers=("person",)))
    camera = root.add(StereoCamera("camera", ["person_head", "bottle"], pose="rpy", seed=seed))
    person_track = root.add(PointTracker("person_track"))
    bottle_track = root.add(PointTracker("bottle_track"))
    nearby = root.add(PersonNearby("person_nearby"))
    runner = root.add(TaskRunner(runner_name, report.task_net, replanner=replanner))
    wire_runner(root, runner)
    brakes = root.add(AbortBrakes("safe_state", cat.subsystem_names))
    root.control_edge(runner, brakes, {"state": "state"})
    root.control_edge(brakes, robot, {f"{s}_disable": f"{s}_disable"
                                      for s in cat.subsystem_names})

    root.sensor_edge(person, bottle, {f"right_hand_{a}": f"person_{a}" for a in XYZ})
    root.delay_edge(bottle, "so", person, "si", {"held_by_robot": "bottle_taken"})
    for side in ("left", "right"):
        root.sensor_edge(robot, bottle, {f"{side}_arm_hand_{a}": f"{side}_tcp_{a}"
                                         for a in XYZ})
        root.cross_edge(robot, "co", bottle, "si", {f"{side}_arm_grip": f"{side}_grip"})
        root.sensor_edge(bottle, robot, {f"{side}_mass_held": f"{side}_arm_payload_mass"})
    pose = ("x", "y", "z", "roll", "pitch", "yaw")
    root.sensor_edge(robot, camera, {f"head_camera_{a}": f"cam_{a}" for a in pose})
    root.sensor_edge(person, camera, {f"head_{a}": f"person_head_{a}" for a in XYZ})
    root.sensor_edge(bottle, camera, {a: f"bottle_{a}" for a in XYZ})
    for point, tracker in (("person_head", person_track), ("bottle", bottle_track)):
        root.sensor_edge(camera, tracker, {f"{point}_{e}": e for e in ("seen", *XYZ)})
    for obj, tracker in (("person", person_track), ("bottle", bottle_track)):
        for sub in LOOKERS:
            root.sensor_edge(tracker, robot, {e: f"{sub}_{obj}_{e}" for e in ("visible", *XYZ)})
    root.sensor_edge(person_track, nearby, {e: f"person_{e}" for e in ("visible", "x", "y")})
    root.sensor_edge(robot, nearby, {"platform_base_x": "base_x", "platform_base_y": "base_y"})
    root.sensor_edge(nearby, runner, {"person_detected": "person_detected"})
    root.sensor_edge(robot, field, {"platform_base_x": "base_x", "platform_base_y": "base_y"})
    body = {"x": "person_x", "y": "person_y", "radius": "person_radius"}
    root.sensor_edge(person, field, body)
    root.sensor_edge(person, movers, body)
    leave_wrenches_open(root, robot)
    leave_person_following_open(root, robot, runner)
    _brisk(robot)
    return root, {"scene": scene, "robot": robot, "bottle": bottle, "clearance": field,
                  "runner": runner, "report": report, "catalogue": cat, "task": task,
                  "person": person, "camera": camera, "world": world, "brakes": brakes}


def _brisk(robot: Group) -> None:
    """Tuning through the robot's parameters: a brisker hand than the default (a shorter
    run), the lasers' stop distance set for docking at a table."""
    for side in ("left", "right"):
        hand = robot.find(f"{side}_arm/task/hand")
        hand.set_parameter("v_max", 0.5)
        hand.set_parameter("a_max", 1.0)
    navigator = robot.find("platform/task/navigator")
    navigator.set_parameter("stop_distance", 0.15)
