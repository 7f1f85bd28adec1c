"""The person-tracking world (`[task] world = "person-tracking"`): the room with its divider,
the person walking their script, ARMAR with its task interfaces, the cameras, the microphones
and the fusion of the scenario, ARMAR's person perception (`PersonBearing`, `PersonEvents`),
a TaskRunner running the planned task, and the scenario's referees.

Run the shipped nets/tasks/person_tracking.toml in it with `mcaframe run armar --scenario
person-tracking` or `mcaframe run armar --task nets/tasks/person_tracking.toml --sim`."""

from __future__ import annotations

from mcaframe import Group
from mcaframe.groups.armar import build_robot
from mcaframe.groups.armar.tasks import catalogue
from mcaframe.groups.armar.tasks.catalogue import HANDS
from mcaframe.groups.armar.tasks.person import PersonBearing, PersonEvents
from mcaframe.groups.scenarios.common.open_inputs import (
    leave_disables_open,
    leave_wrenches_open,
)
from mcaframe.groups.scenarios.common.perception import PointTracker
from mcaframe.groups.scenarios.person_tracking.bearing import BearingMonitor
from mcaframe.groups.scenarios.person_tracking.hearing import add_hearing
from mcaframe.groups.scenarios.person_tracking.monitor import SIDES, TrackingMonitor
from mcaframe.groups.scenarios.person_tracking.phase import PHASES, TrackingPhase
from mcaframe.groups.scenarios.person_tracking.script import START, person_script
from mcaframe.modules.world import Person, StereoCamera, open_scene, scene_map
from mcaframe.task import TaskSpec, plan_task
from mcaframe.task.runner import Replanner, TaskRunner
from mcaframe.task.wiring import wire_runner

XYZ = ("x", "y", "z")
POSE = ("x", "y", "z", "roll", "pitch", "yaw")
POINTS = ("person_head", "left_hand", "right_hand")
ARMS = ("left_arm", "right_arm")


def build(task: TaskSpec, seed: int = 1, *, slips: int = 0,
          replanner: Replanner | None = None, driver_options: dict | None = None):
    """The world group with the task planned and verified (TaskRejected if unsound); `slips`
    is accepted for the common signature (nobody grasps anything here)."""
    del slips
    cat = catalogue()
    report = plan_task(task, cat)
    scene = open_scene()
    root = Group("person_tracking", doc=f"task '{task.name}': follow a person with head, "
                                        "arms and platform")
    world_map = scene_map(scene)
    robot = root.add(build_robot(known_map=world_map, world_map=world_map,
                                 driver_options=driver_options, tasks=cat))
    person = root.add(Person("person", person_script(), start=START))
    camera = root.add(StereoCamera("camera", POINTS, pose="rpy", occluders=scene.obstacles,
                                   seed=seed))
    # the hands' stereo depth noise at 2 m is ~4 cm per frame: smooth them harder than the head
    trackers = {p: root.add(PointTracker(f"{p}_track", smoothing=0.2 if p == "person_head"
                                         else 0.12)) for p in POINTS}
    runner = root.add(TaskRunner("tasks", report.task_net, replanner=replanner))
    wire_runner(root, runner)
    root.sensor_edge(robot, camera, {f"head_camera_{a}": f"cam_{a}" for a in POSE})
    root.sensor_edge(person, camera, {f"{p if p != 'person_head' else 'head'}_{a}": f"{p}_{a}"
                                      for p in POINTS for a in XYZ})
    for p, tracker in trackers.items():
        root.sensor_edge(camera, tracker, {f"{p}_{e}": e for e in ("seen", *XYZ)})
    mics, hearing, resolver, fusion = add_hearing(root, robot, person, camera, seed)
    seen = ("visible", *XYZ)

    perception = root.add(PersonBearing("person_bearing"))
    root.sensor_edge(trackers["person_head"], perception, {e: f"person_{e}" for e in seen})
    root.sensor_edge(fusion, perception, {e: f"fused_{e}" for e in ("valid", "bearing", "sigma",
                                                                   "x", "y")})
    root.sensor_edge(resolver, perception, {e: f"voice_{e}" for e in ("valid", "resolved",
                                                                     "azimuth", "heading")})
    root.sensor_edge(robot, perception, {"platform_base_x": "base_x", "platform_base_y": "base_y",
                                         "head_q_head_pan": "head_pan"})
    # the head follows the fused bearing; the arms mirror the seen hands about the seen head
    root.sensor_edge(perception, robot, {f"gaze_{e}": f"head_person_{e}" for e in seen})
    for arm in ARMS:
        root.sensor_edge(trackers["person_head"], robot, {e: f"{arm}_person_{e}" for e in seen})
        for hand in HANDS:
            root.sensor_edge(trackers[hand], robot, {e: f"{arm}_{hand}_{e}" for e in seen})
    root.sensor_edge(perception, robot, {e: f"platform_{e}" for e in (
        "person_visible", "person_valid", "person_bearing", "search_valid", "search_heading")})
    events = root.add(PersonEvents("person_events"))
    root.sensor_edge(trackers["person_head"], events, {"visible": "person_visible"})
    root.sensor_edge(resolver, events, {"valid": "voice_valid"})
    root.sensor_edge(events, runner, {e: e for e in ("person_seen", "voice_heard")})

    phase = root.add(TrackingPhase("phase"))
    root.cross_edge(runner, "co", phase, "si", {e: e for e in ("head_active",
                                                               "platform_active")})
    root.sensor_edge(robot, phase, {"platform_turning": "platform_turning"})
    monitor = root.add(TrackingMonitor("monitor"))
    root.sensor_edge(robot, monitor, {f"head_camera_{a}": f"cam_{a}" for a in POSE})
    root.sensor_edge(person, monitor, {f"{p}_{a}": f"true_{p}_{a}"
                                       for p in ("head", "left_hand", "right_hand")
                                       for a in XYZ} | {"speaking": "speaking", "yaw": "true_yaw"})
    root.sensor_edge(robot, monitor, {f"{s}_arm_hand_{a}": f"{s}_arm_hand_{a}"
                                      for s in SIDES for a in XYZ}
                     | {f"platform_base_{a}": f"base_{a}" for a in ("x", "y", "theta")})
    root.sensor_edge(trackers["person_head"], monitor, {"visible": "visible"})
    root.sensor_edge(phase, monitor, {f"m_{p}": f"m_{p}" for p in PHASES})

    referee = root.add(BearingMonitor("bearing_monitor"))
    root.sensor_edge(resolver, referee, {"centre_x": "origin_x", "centre_y": "origin_y",
                                         "valid": "acoustic_valid",
                                         "bearing": "acoustic_bearing",
                                         "resolved": "acoustic_resolved"})
    root.sensor_edge(person, referee, {"head_x": "true_x", "head_y": "true_y"})
    root.sensor_edge(camera, referee, {f"person_head_{e}": f"vision_{e}"
                                       for e in ("seen", "x", "y")})
    root.sensor_edge(fusion, referee, {"valid": "fused_valid", "bearing": "fused_bearing"})
    _leave_unused_open(root, robot, person, runner)
    _tune(robot)
    return root, {"robot": robot, "person": person, "runner": runner, "report": report,
                  "catalogue": cat, "task": task, "monitor": monitor, "phase": phase,
                  "camera": camera, "microphones": mics, "localiser": hearing,
                  "front_back": resolver, "bearing": fusion, "bearing_monitor": referee,
                  "perception": perception, "events": events,
                  "done": lambda: "the person's script ended" if person.motion.finished
                  else False}


def _leave_unused_open(root: Group, robot: Group, person: Person, runner: TaskRunner) -> None:
    """What tracking does not use: the hands carry nothing, the world has no contact wrench,
    there is no bottle to look at or take."""
    leave_disables_open(root, robot, ("head", "left_arm", "right_arm", "torso", "platform"))
    root.leave_open("si", robot, ["left_arm_payload_mass", "right_arm_payload_mass"],
                    why="the hands carry nothing while they mimic the person's")
    leave_wrenches_open(root, robot)
    root.leave_open("si", robot, [f"{sub}_bottle_{e}" for sub in ("head", *ARMS)
                                  for e in ("visible", *XYZ)],
                    why="there is no bottle in this scenario")
    root.leave_open("si", person, ["bottle_taken"],
                    why="there is no bottle in this scenario: nobody takes one from the person")
    root.leave_open("si", runner, ["person_detected"],
                    why="nobody offers anything to hand over in this scenario")


def _tune(robot: Group) -> None:
    """The arms track a moving target with more IK steps per cycle and a higher joint speed
    cap than the defaults."""
    for side in SIDES:
        hand = robot.find(f"{side}_arm/task/hand")
        hand.set_parameter("track_iterations", 5)
        hand.set_parameter("joint_speed", 3.0)
