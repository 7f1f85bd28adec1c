"""The dual-arm task world (`[task] world = "dual-arm"`): a dumbbell on a low stand in front of
ARMAR, the robot with its task interfaces, the lift's referee and a TaskRunner for the planned
task (nets/tasks/dual_arm.toml: each arm's share of approach, grasp, lift and raise, started
together at sync points).

The arms are not alike: the right arm is the slower one (`right_speed`, by default half the
left arm's hand speed, acceleration and joint-speed limits, as for an arm with slower drives
or a heavy tool on its wrist), so its free moves take longer and the left arm waits for it at
the synchronisation points. Head, torso and platform hold still: the task does not use them.
"""

from __future__ import annotations

from mcaframe import Group
from mcaframe.errors import ParameterError, TargetError
from mcaframe.groups.armar import build_robot
from mcaframe.groups.armar.tasks import ARMS, TRACKED, catalogue
from mcaframe.groups.scenarios.common.open_inputs import (
    leave_disables_open,
    leave_wrenches_open,
)
from mcaframe.groups.scenarios.dual_arm.verdict import SCENARIO, LiftMonitor
from mcaframe.modules.world import Dumbbell, dumbbell_scene, scene_map
from mcaframe.task import TaskSpec, plan_task
from mcaframe.task.runner import Replanner, TaskRunner
from mcaframe.task.wiring import wire_runner

# the left arm's hand limits; the right arm's are these times `right_speed`
HAND_LIMITS = {"v_max": 0.4, "a_max": 0.5, "joint_speed": 1.5}
RIGHT_SPEED = 0.5
RIGHT_SPEED_RANGE = (0.05, 2.0)
LOOKERS = ("head", *ARMS)


def build(task: TaskSpec, seed: int = 1, *, slips: int = 0,
          replanner: Replanner | None = None, right_speed: float = RIGHT_SPEED):
    """The world group with the task planned and verified (TaskRejected if unsound).
    `right_speed` scales the right hand's speed, acceleration and joint-speed limits against
    the left's. The world has no gripper that slips (`slips` must be 0)."""
    if slips:
        raise TargetError(f"world '{SCENARIO}': the dumbbell's grippers do not slip "
                          f"(--slips {slips} is for the fetch-and-place world)")
    low, high = RIGHT_SPEED_RANGE
    if not low <= right_speed <= high:
        raise ParameterError(f"world '{SCENARIO}': right_speed must lie in [{low}, {high}] "
                             f"(a fraction of the left arm's hand limits), got {right_speed}")
    cat = catalogue()
    report = plan_task(task, cat)
    scene = dumbbell_scene()
    root = Group("dual_arm", doc=f"task '{task.name}': lift a dumbbell with both arms")
    world_map = scene_map(scene)
    robot = root.add(build_robot(known_map=world_map, world_map=world_map, tasks=cat))
    dumbbell = root.add(Dumbbell("dumbbell", scene.table))
    monitor = root.add(LiftMonitor("monitor"))
    runner = root.add(TaskRunner("tasks", report.task_net, replanner=replanner))
    wire_runner(root, runner)
    for arm in ARMS:
        side = arm.split("_")[0]
        root.sensor_edge(robot, dumbbell, {f"{arm}_hand_{a}": f"{side}_tcp_{a}" for a in "xyz"})
        root.cross_edge(robot, "co", dumbbell, "si", {f"{arm}_grip": f"{side}_grip"})
        root.sensor_edge(dumbbell, robot, {"mass_per_hand": f"{arm}_payload_mass"})
        hand = robot.find(f"{arm}/task/hand")
        scale = right_speed if side == "right" else 1.0
        for name, value in HAND_LIMITS.items():
            hand.set_parameter(name, value * scale)
        hand.set_parameter("track_iterations", 2)
    root.sensor_edge(dumbbell, monitor, {e: e for e in LiftMonitor.sensor_inputs})
    root.leave_open("si", robot, [f"{sub}_{o}_{e}" for sub in LOOKERS for o in TRACKED
                                  for e in ("visible", "x", "y", "z")],
                    why="no camera tracks anything in this world: the bar's pose is the "
                        "catalogue's (global model)")
    events = [e for e in cat.event_names]
    if events:
        root.leave_open("si", runner, events, why="the dual-arm lift waits for no event")
    leave_wrenches_open(root, robot)
    leave_disables_open(root, robot, cat.subsystem_names)
    return root, {"scene": scene, "robot": robot, "dumbbell": dumbbell, "monitor": monitor,
                  "runner": runner, "report": report, "catalogue": cat, "task": task}
